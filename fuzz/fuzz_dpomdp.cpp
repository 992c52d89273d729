// libFuzzer harness of the .dpomdp reader: any input is a model or a ParseError, and a model
// writes back to text that reads to the same model (the same text again).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <decpomdp/model/parser.hpp>
#include <decpomdp/model/writer.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  decpomdp::model::ParseOptions options;
  options.max_entries = std::size_t{1} << 16U;  // small models keep every input fast
  try {
    const decpomdp::model::DecPomdp model = decpomdp::model::parse_dpomdp(text, "fuzz", options);
    const std::string written = decpomdp::model::to_dpomdp(model);
    const std::string again = decpomdp::model::to_dpomdp(decpomdp::model::parse_dpomdp(written, "written", options));
    if (again != written) std::abort();  // the writer and the reader disagree
  } catch (const decpomdp::model::ParseError&) {
  }
  return 0;
}
