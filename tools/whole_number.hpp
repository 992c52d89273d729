// Command-line validators shared by this project's programs (smorphi, dpomdp).
#pragma once

#include <algorithm>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

namespace decpomdp_tools {

/// Accepts only digits of a value that fits 64 bits (CLI11 would wrap "-1" around for
/// unsigned options and saturate what overflows); with `positive`, not zero either.
inline CLI::Validator whole_number(bool positive) {
  return CLI::Validator(
      [positive](std::string& s) -> std::string {
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) {
          return "must be a whole number, got '" + s + "'";
        }
        const std::size_t first = std::min(s.find_first_not_of('0'), s.size());
        const std::string_view digits = std::string_view(s).substr(first);
        if (positive && digits.empty()) return "must be at least 1";
        constexpr std::string_view largest = "18446744073709551615";  // 2^64 - 1
        if (digits.size() > largest.size() || (digits.size() == largest.size() && digits > largest)) {
          return "must be at most " + std::string(largest) + ", got '" + s + "'";
        }
        return {};
      },
      positive ? "POSITIVE" : "UINT");
}

}  // namespace decpomdp_tools
