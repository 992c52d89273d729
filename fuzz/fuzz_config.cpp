// libFuzzer harness of the run-configuration readers: a run's config.json (its "config" and
// "options" sections, as a checkpoint's metadata is read on resume) and `--set FIELD=VALUE`
// lines. Any input is read or refused with std::invalid_argument; what is read, and passes
// ppo::validate, writes back as JSON that reads to the same values, and every field's
// command-line text reads back to the same value.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include <decpomdp/ppo/config.hpp>
#include <decpomdp/train/options.hpp>

namespace reflect = decpomdp::reflect;

namespace {

template <class T>
void check_round_trips(const T& object) {
  const nlohmann::json written = reflect::to_json(object);
  T again;
  reflect::from_json(written, again, "written");
  if (reflect::to_json(again) != written) std::abort();
  T texts;
  reflect::for_each_field(object, [&](std::string_view name, const auto& value) {
    reflect::set_field(texts, name, reflect::value_text(value));
  });
  if (reflect::to_json(texts) != written) std::abort();
}

// FIELD=VALUE lines, each set on the config or, if it has no such field, on the options.
void read_settings(std::string_view text, decpomdp::ppo::Config& config, decpomdp::train::Options& options) {
  while (!text.empty()) {
    const std::size_t end = std::min(text.find('\n'), text.size());
    const std::string_view line = text.substr(0, end);
    text.remove_prefix(std::min(end + 1, text.size()));
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) throw std::invalid_argument("expected FIELD=VALUE");
    const std::string_view field = line.substr(0, eq), value = line.substr(eq + 1);
    bool on_config = false;
    reflect::for_each_field(config, [&](std::string_view name, const auto&) { on_config = on_config || name == field; });
    if (on_config) {
      reflect::set_field(config, field, value);
    } else {
      reflect::set_field(options, field, value);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  decpomdp::ppo::Config config;
  decpomdp::train::Options options;
  try {
    if (!text.empty() && text.front() == '{') {
      const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
      if (j.is_discarded() || !j.is_object()) return 0;
      if (const auto c = j.find("config"); c != j.end()) reflect::from_json(*c, config, "config.json config");
      if (const auto o = j.find("options"); o != j.end()) reflect::from_json(*o, options, "config.json options");
    } else {
      read_settings(text, config, options);
    }
    decpomdp::ppo::validate(config);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  check_round_trips(config);
  check_round_trips(options);
  return 0;
}
