/// @file algorithm_names.hpp
/// @brief The names of the algorithms the library ships, without their code: what a
/// program's command line accepts (algorithms.hpp checks them against the algorithms).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace decpomdp {

/// @brief The names with_any_algorithm() (algorithms.hpp) knows, in the order programs list them.
inline constexpr std::array<std::string_view, 4> algorithm_names{"mappo", "ippo", "vdn", "qmix"};

/// @brief The names as strings, for a command-line parser's list of allowed values.
/// @return mappo, ippo, vdn, qmix.
[[nodiscard]] inline std::vector<std::string> algorithm_name_list() {
  return {algorithm_names.begin(), algorithm_names.end()};
}

/// @brief The names as one line.
/// @return "mappo, ippo, vdn, qmix".
[[nodiscard]] inline std::string known_algorithms() {
  std::string out;
  for (std::string_view name : algorithm_names) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

}  // namespace decpomdp
