/// @file reflect.hpp
/// @brief Parameter structs reflected with Boost.Hana: one definition gives the JSON dump,
/// the JSON loader, command-line text parsing and the documentation table.
///
/// A reflected struct is adapted with `BOOST_HANA_ADAPT_STRUCT` (its members keep their
/// default initialisers and their Doxygen comments) and carries a
/// `static constexpr std::array<reflect::Help, N> help` with one line per field, in field
/// order; `reflect::help_matches<T>()` checks the two agree at compile time.
///
/// @code
/// struct Settings {
///   std::size_t workers = 4;   ///< parallel workers
///   double rate = 0.1;         ///< learning rate
///   static constexpr std::array<decpomdp::reflect::Help, 2> help{{
///       {"workers", "parallel workers"}, {"rate", "learning rate"}}};
/// };
/// BOOST_HANA_ADAPT_STRUCT(Settings, workers, rate);
/// static_assert(decpomdp::reflect::help_matches<Settings>());
///
/// Settings s;
/// decpomdp::reflect::set_field(s, "rate", "0.5");       // from a command-line flag
/// nlohmann::json j = decpomdp::reflect::to_json(s);     // {"rate": 0.5, "workers": 4}
/// @endcode
#pragma once

#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include <boost/hana/accessors.hpp>
#include <boost/hana/adapt_struct.hpp>
#include <boost/hana/first.hpp>
#include <boost/hana/for_each.hpp>
#include <boost/hana/length.hpp>
#include <boost/hana/second.hpp>
#include <boost/hana/string.hpp>
#include <boost/hana/concept/struct.hpp>
#include <nlohmann/json.hpp>

namespace decpomdp::reflect {

/// @brief One field's help line.
struct Help {
  std::string_view field;  ///< the field's name, as reflected
  std::string_view text;   ///< what it means (one line, shown by `--help` and in the docs)
};

/// @brief A struct adapted with `BOOST_HANA_ADAPT_STRUCT` that documents its fields in a
/// `static constexpr std::array<Help, N> help`.
/// @tparam T Candidate type.
template <class T>
concept Reflected = boost::hana::Struct<T>::value && requires {
  { T::help.size() } -> std::convertible_to<std::size_t>;
};

/// @brief Number of reflected fields.
/// @tparam T A reflected struct.
/// @return The field count.
template <Reflected T>
[[nodiscard]] constexpr std::size_t field_count() {
  return decltype(boost::hana::length(boost::hana::accessors<T>()))::value;
}

/// @brief Whether the help table names every field once, in field order.
/// @tparam T A reflected struct.
/// @return true when the table and the reflected fields agree.
template <Reflected T>
[[nodiscard]] constexpr bool help_matches() {
  if (T::help.size() != field_count<T>()) return false;
  bool ok = true;
  std::size_t i = 0;
  boost::hana::for_each(boost::hana::accessors<T>(), [&](auto pair) {
    constexpr auto name = boost::hana::first(pair);
    ok = ok && std::string_view{boost::hana::to<const char*>(name)} == T::help[i].field;
    ++i;
  });
  return ok;
}

/// @brief Calls `f(name, value)` for every field, in order.
/// @tparam T A reflected struct (const or not).
/// @tparam F Callable as `f(std::string_view, auto& value)`.
/// @param object The struct.
/// @param f The visitor.
template <class T, class F>
  requires Reflected<std::remove_const_t<T>>
void for_each_field(T& object, F&& f) {
  boost::hana::for_each(boost::hana::accessors<std::remove_const_t<T>>(), [&](auto pair) {
    const std::string_view name = boost::hana::to<const char*>(boost::hana::first(pair));
    f(name, boost::hana::second(pair)(object));
  });
}

/// @brief The help line of a field.
/// @tparam T A reflected struct.
/// @param field The field's name.
/// @return Its help text (empty if there is no such field).
template <Reflected T>
[[nodiscard]] constexpr std::string_view help_of(std::string_view field) {
  for (const Help& h : T::help) {
    if (h.field == field) return h.text;
  }
  return {};
}

namespace detail {

template <class V>
struct is_vector : std::false_type {};
template <class V>
struct is_vector<std::vector<V>> : std::true_type {};

template <class V>
concept Enumeration = std::is_enum_v<V> && requires(V v, std::string_view text) {
  { to_string(v) } -> std::convertible_to<std::string_view>;
  { from_string(text, v) } -> std::same_as<bool>;
};

[[noreturn]] inline void bad_value(std::string_view field, std::string_view expected, std::string_view got) {
  throw std::invalid_argument("field '" + std::string(field) + "': expected " + std::string(expected) + ", got '" +
                              std::string(got) + "'");
}

template <class V>
void parse_scalar(std::string_view field, std::string_view text, V& out) {
  if constexpr (std::is_same_v<V, bool>) {
    if (text == "true" || text == "1" || text == "yes" || text == "on") {
      out = true;
    } else if (text == "false" || text == "0" || text == "no" || text == "off") {
      out = false;
    } else {
      bad_value(field, "true or false", text);
    }
  } else if constexpr (std::is_integral_v<V>) {
    V value{};
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || end != text.data() + text.size() || text.empty()) {
      bad_value(field, std::is_signed_v<V> ? "an integer" : "a non-negative integer", text);
    }
    out = value;
  } else if constexpr (std::is_floating_point_v<V>) {
    V value{};
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || end != text.data() + text.size() || text.empty()) bad_value(field, "a number", text);
    out = value;
  } else if constexpr (std::is_same_v<V, std::string>) {
    out = std::string(text);
  } else if constexpr (Enumeration<V>) {
    if (!from_string(text, out)) bad_value(field, "one of the documented names", text);
  } else {
    static_assert(sizeof(V) == 0, "reflect: unsupported field type");
  }
}

template <class V>
std::string scalar_text(const V& value) {
  if constexpr (std::is_same_v<V, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_arithmetic_v<V>) {
    std::array<char, 64> buffer{};
    const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    (void)ec;  // 64 characters hold any arithmetic value
    return std::string(buffer.data(), end);
  } else if constexpr (std::is_same_v<V, std::string>) {
    return value;
  } else {
    return std::string(to_string(value));
  }
}

template <class V>
nlohmann::json scalar_json(const V& value) {
  if constexpr (Enumeration<V>) {
    return std::string(to_string(value));
  } else {
    return value;
  }
}

template <class V>
void scalar_from_json(std::string_view field, const nlohmann::json& j, V& out) {
  if constexpr (std::is_same_v<V, bool>) {
    if (!j.is_boolean()) bad_value(field, "true or false", j.dump());
    out = j.get<bool>();
  } else if constexpr (std::is_integral_v<V>) {
    if (!j.is_number_integer()) bad_value(field, "an integer", j.dump());
    if constexpr (std::is_unsigned_v<V>) {
      // JSON parsers store positive literals as unsigned, code-built values may be signed.
      if (!j.is_number_unsigned() && j.get<std::int64_t>() < 0) bad_value(field, "a non-negative integer", j.dump());
      const auto v = j.get<std::uint64_t>();
      if (v > std::numeric_limits<V>::max()) bad_value(field, "a smaller integer", j.dump());
      out = static_cast<V>(v);
    } else {
      out = static_cast<V>(j.get<std::int64_t>());
    }
  } else if constexpr (std::is_floating_point_v<V>) {
    if (!j.is_number()) bad_value(field, "a number", j.dump());
    out = j.get<V>();
  } else if constexpr (std::is_same_v<V, std::string>) {
    if (!j.is_string()) bad_value(field, "a string", j.dump());
    out = j.get<std::string>();
  } else if constexpr (Enumeration<V>) {
    if (!j.is_string()) bad_value(field, "a name", j.dump());
    parse_scalar(field, j.get<std::string>(), out);
  } else {
    static_assert(sizeof(V) == 0, "reflect: unsupported field type");
  }
}

}  // namespace detail

/// @brief A field's value as command-line text (lists are comma-separated).
/// @tparam V The field type.
/// @param value The value.
/// @return Its text; parse_value() reads it back.
template <class V>
[[nodiscard]] std::string value_text(const V& value) {
  if constexpr (detail::is_vector<V>::value) {
    std::string out;
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (i > 0) out += ',';
      out += detail::scalar_text(value[i]);
    }
    return out;
  } else {
    return detail::scalar_text(value);
  }
}

/// @brief Parses command-line text into a field of type @p V.
/// @tparam V The field type (bool, integer, floating point, std::string, a documented
/// enumeration, or a std::vector of those).
/// @param field The field's name (for the error message).
/// @param text The text; lists are comma-separated.
/// @param out Receives the value.
/// @throws std::invalid_argument naming the field when the text does not parse.
template <class V>
void parse_value(std::string_view field, std::string_view text, V& out) {
  if constexpr (detail::is_vector<V>::value) {
    V values;
    std::size_t start = 0;
    while (start <= text.size() && !text.empty()) {
      const std::size_t comma = std::min(text.find(',', start), text.size());
      typename V::value_type item{};
      detail::parse_scalar(field, text.substr(start, comma - start), item);
      values.push_back(item);
      start = comma + 1;
    }
    out = std::move(values);
  } else {
    detail::parse_scalar(field, text, out);
  }
}

/// @brief Sets one field from text (a command-line flag).
/// @tparam T A reflected struct.
/// @param object The struct.
/// @param field The field's name.
/// @param text The value as text.
/// @throws std::invalid_argument for an unknown field or a value that does not parse.
template <Reflected T>
void set_field(T& object, std::string_view field, std::string_view text) {
  bool found = false;
  for_each_field(object, [&](std::string_view name, auto& value) {
    if (name == field) {
      parse_value(name, text, value);
      found = true;
    }
  });
  if (!found) throw std::invalid_argument("unknown field '" + std::string(field) + "'");
}

/// @brief Sets one field from a `FIELD=VALUE` setting (the form of a `--set` flag).
/// @tparam T A reflected struct.
/// @param object The struct.
/// @param setting The field's name, '=', the value as text.
/// @throws std::invalid_argument starting with the setting: for a missing '=', an unknown
/// field or a value that does not parse.
template <Reflected T>
void apply_setting(T& object, std::string_view setting) {
  const std::size_t eq = setting.find('=');
  if (eq == std::string_view::npos) throw std::invalid_argument(std::string(setting) + ": expected FIELD=VALUE");
  try {
    set_field(object, setting.substr(0, eq), setting.substr(eq + 1));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(setting) + ": " + e.what());
  }
}

/// @brief All fields as a JSON object.
/// @tparam T A reflected struct.
/// @param object The struct.
/// @return `{"field": value, ...}` (enumerations by name, lists as arrays).
template <Reflected T>
[[nodiscard]] nlohmann::json to_json(const T& object) {
  nlohmann::json out = nlohmann::json::object();
  for_each_field(object, [&](std::string_view name, const auto& value) {
    using V = std::remove_cvref_t<decltype(value)>;
    if constexpr (detail::is_vector<V>::value) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& item : value) list.push_back(detail::scalar_json(item));
      out[std::string(name)] = std::move(list);
    } else {
      out[std::string(name)] = detail::scalar_json(value);
    }
  });
  return out;
}

/// @brief Sets the fields present in a JSON object; absent fields keep their values.
/// @tparam T A reflected struct.
/// @param j A JSON object.
/// @param object Receives the values.
/// @param where Names the source in error messages (a file name).
/// @throws std::invalid_argument for a non-object, an unknown field or a value of the wrong type.
template <Reflected T>
void from_json(const nlohmann::json& j, T& object, std::string_view where = "json") {
  const std::string prefix = std::string(where) + ": ";
  if (!j.is_object()) throw std::invalid_argument(prefix + "expected a JSON object");
  for (const auto& item : j.items()) {
    bool known = false;
    for_each_field(object, [&](std::string_view name, auto&) { known = known || name == item.key(); });
    if (!known) {
      std::string names;
      for_each_field(object, [&](std::string_view name, auto&) {
        names += names.empty() ? "" : ", ";
        names += name;
      });
      throw std::invalid_argument(prefix + "unknown field '" + item.key() + "' (known fields: " + names + ")");
    }
  }
  try {
    for_each_field(object, [&](std::string_view name, auto& value) {
      const auto it = j.find(std::string(name));
      if (it == j.end()) return;
      using V = std::remove_cvref_t<decltype(value)>;
      if constexpr (detail::is_vector<V>::value) {
        if (!it->is_array()) detail::bad_value(name, "a list", it->dump());
        V values;
        for (const auto& element : *it) {
          typename V::value_type v{};
          detail::scalar_from_json(name, element, v);
          values.push_back(v);
        }
        value = std::move(values);
      } else {
        detail::scalar_from_json(name, *it, value);
      }
    });
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(prefix + e.what());
  }
}

/// @brief The fields whose values differ, as "name: a vs b" lines.
/// @tparam T A reflected struct.
/// @param a One struct.
/// @param b The other.
/// @return One line per differing field (empty when all fields are equal).
template <Reflected T>
[[nodiscard]] std::vector<std::string> differences(const T& a, const T& b) {
  std::vector<std::string> out;
  const nlohmann::json ja = to_json(a);
  const nlohmann::json jb = to_json(b);
  for_each_field(a, [&](std::string_view name, const auto&) {
    const std::string key(name);
    if (ja[key] != jb[key]) out.push_back(key + ": " + ja[key].dump() + " vs " + jb[key].dump());
  });
  return out;
}

/// @brief A Markdown table of the fields: name, default (the values of @p defaults) and help.
/// @tparam T A reflected struct.
/// @param defaults The values to list.
/// @return The table, one row per field, ending with a newline.
template <Reflected T>
[[nodiscard]] std::string markdown_table(const T& defaults) {
  std::string out = "| field | default | meaning |\n|---|---|---|\n";
  for_each_field(defaults, [&](std::string_view name, const auto& value) {
    out += "| `" + std::string(name) + "` | `" + value_text(value) + "` | " + std::string(help_of<T>(name)) + " |\n";
  });
  return out;
}

}  // namespace decpomdp::reflect
