/// @file log.hpp
/// @brief The run's CSV files: exact, locale-independent number formatting, rows written
/// and flushed one at a time, and trimming a file back to a checkpoint's iteration.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "decpomdp/atomic_file.hpp"

namespace decpomdp::train {

/// @brief A number as CSV text: the shortest text that reads back to the same double
/// (so equal values give equal text), "nan" or "inf" for non-finite values.
/// @param x The value.
/// @return Its text.
[[nodiscard]] inline std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), x);
  (void)ec;  // 32 characters hold any double's shortest form
  return std::string(buffer.data(), end);
}

/// @brief An integer as CSV text.
/// @param x The value.
/// @return Its decimal text.
[[nodiscard]] inline std::string format_number(std::uint64_t x) { return std::to_string(x); }

/// @brief A CSV file written one row at a time; every row is flushed, so a crash loses at
/// most the row being written.
class CsvLog {
 public:
  CsvLog() = default;
  /// @brief Opens a log.
  /// @param path The file.
  /// @param header Column names.
  /// @param append Continue an existing file (its header must match) instead of starting one.
  /// @throws std::runtime_error if the file cannot be opened or its header differs.
  CsvLog(const std::filesystem::path& path, const std::vector<std::string>& header, bool append)
      : columns_(header.size()) {
    const std::string line = join(header);
    if (append && std::filesystem::exists(path)) {
      std::ifstream in(path);
      std::string first;
      std::getline(in, first);
      if (first != line) {
        throw std::runtime_error(path.string() + ": its columns differ from this run's (" + first + " vs " + line +
                                 ")");
      }
      out_.open(path, std::ios::app);
    } else {
      out_.open(path, std::ios::trunc);
      out_ << line << '\n';
    }
    if (!out_) throw std::runtime_error(path.string() + ": cannot open for writing");
    out_.flush();
    path_ = path;
    io::notify_write(path_, io::WriteStage::completed);
  }

  /// @brief Whether the log is open.
  /// @return true once constructed with a path.
  [[nodiscard]] bool is_open() const { return out_.is_open(); }

  /// @brief Appends one row.
  /// @param cells One cell per column (empty cells allowed).
  /// @throws std::invalid_argument if the count is wrong; std::runtime_error on a write error.
  void write(const std::vector<std::string>& cells) {
    if (cells.size() != columns_) {
      throw std::invalid_argument("CsvLog: " + std::to_string(cells.size()) + " cells for " +
                                  std::to_string(columns_) + " columns");
    }
    out_ << join(cells) << '\n';
    out_.flush();
    if (!out_) throw std::runtime_error(path_.string() + ": write error");
    io::notify_write(path_, io::WriteStage::completed);
  }

 private:
  static std::string join(const std::vector<std::string>& cells) {
    std::string line;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i > 0) line += ',';
      line += cells[i];
    }
    return line;
  }
  std::size_t columns_ = 0;
  std::filesystem::path path_;
  std::ofstream out_;
};

/// @brief Copies a CSV file's header and the rows whose first column (an iteration number)
/// is at most @p iteration; used when a run resumes from a checkpoint, so the file holds
/// exactly the rows an uninterrupted run would have at that point. Incomplete last lines
/// (from a crash) are dropped; the file is replaced atomically, so a crash here loses no row.
/// @param from The source file (if it does not exist, nothing is written).
/// @param to The target (may be the same file).
/// @param iteration The checkpoint's iteration.
/// @return Whether a file was written.
inline bool keep_rows_until(const std::filesystem::path& from, const std::filesystem::path& to,
                            std::uint64_t iteration) {
  if (!std::filesystem::exists(from)) return false;
  std::vector<std::string> kept;
  {
    std::ifstream in(from, std::ios::binary);
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t start = 0;
    bool header = true;
    while (start < content.size()) {
      const std::size_t end = content.find('\n', start);
      if (end == std::string::npos) break;  // an incomplete last line
      const std::string line = content.substr(start, end - start);
      start = end + 1;
      if (header) {
        kept.push_back(line);
        header = false;
        continue;
      }
      std::uint64_t row = 0;
      const auto [ptr, ec] = std::from_chars(line.data(), line.data() + line.size(), row);
      if (ec != std::errc{} || (ptr != line.data() + line.size() && *ptr != ',')) continue;
      if (row <= iteration) kept.push_back(line);
    }
  }
  if (kept.empty()) return false;
  std::string text;
  for (const std::string& line : kept) text += line + '\n';
  io::write_text_atomically(to, text);
  return true;
}

}  // namespace decpomdp::train
