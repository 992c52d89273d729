/// @file grid.hpp
/// @brief The static map of the Smorphi world: a grid of free and blocked cells, read from
/// and written to MovingAI `.map` files (the format of grid path-planning benchmarks).
///
/// A cell is `(x, y)`: `x` the column (0 = left), `y` the row (0 = top row of the file).
/// Everything outside the grid counts as a static obstacle.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "decpomdp/atomic_file.hpp"

namespace decpomdp::smorphi {

/// @brief A cell, or an offset between cells, in grid coordinates (`x` right, `y` down).
struct Cell {
  int x = 0;  ///< column
  int y = 0;  ///< row
  /// @brief Cells compare by both coordinates.
  friend constexpr bool operator==(const Cell&, const Cell&) noexcept = default;
  /// @brief Component-wise sum (a cell plus an offset).
  /// @param a The cell.
  /// @param b The offset.
  /// @return `(a.x + b.x, a.y + b.y)`.
  friend constexpr Cell operator+(Cell a, Cell b) noexcept { return {a.x + b.x, a.y + b.y}; }
  /// @brief Component-wise difference (the offset from @p b to @p a).
  /// @param a A cell.
  /// @param b Another cell.
  /// @return `(a.x - b.x, a.y - b.y)`.
  friend constexpr Cell operator-(Cell a, Cell b) noexcept { return {a.x - b.x, a.y - b.y}; }
};

/// @brief A malformed map file or map text; the message names the source, line and column.
class MapError : public std::runtime_error {
 public:
  /// @brief An error at a position of a source.
  /// @param source File name (or another label of the text).
  /// @param line 1-based line; 0 when the error concerns the whole source.
  /// @param column 1-based column; 0 when the error concerns a whole line.
  /// @param what What is wrong.
  MapError(const std::string& source, std::size_t line, std::size_t column, const std::string& what)
      : std::runtime_error(format(source, line, column, what)), line_(line), column_(column) {}

  /// @brief The 1-based line of the error (0: the whole source).
  /// @return The line.
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  /// @brief The 1-based column of the error (0: the whole line).
  /// @return The column.
  [[nodiscard]] std::size_t column() const noexcept { return column_; }

 private:
  static std::string format(const std::string& source, std::size_t line, std::size_t column,
                            const std::string& what) {
    std::string out = source;
    if (line > 0) out += ":" + std::to_string(line);
    if (line > 0 && column > 0) out += ":" + std::to_string(column);
    return out + ": " + what;
  }
  std::size_t line_;
  std::size_t column_;
};

/// @brief A rectangular grid of free and blocked cells.
class Grid {
 public:
  /// @brief Largest width or height a map may have.
  static constexpr int max_side = 4096;

  /// @brief An empty 0 x 0 grid.
  Grid() = default;

  /// @brief A grid of the given size, all cells free.
  /// @param width Columns, in [1, max_side].
  /// @param height Rows, in [1, max_side].
  Grid(int width, int height) : width_(width), height_(height) {
    if (width < 1 || height < 1 || width > max_side || height > max_side) {
      throw std::invalid_argument("Grid: size " + std::to_string(width) + "x" + std::to_string(height) +
                                  " is outside 1.." + std::to_string(max_side));
    }
    blocked_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  }

  /// @brief A grid from rows of `.` (free) and `@` (blocked), top row first.
  /// @param rows Equally long rows.
  /// @return The grid.
  static Grid from_rows(const std::vector<std::string>& rows) {
    if (rows.empty() || rows.front().empty()) throw std::invalid_argument("Grid::from_rows: no cells");
    Grid g(static_cast<int>(rows.front().size()), static_cast<int>(rows.size()));
    for (int y = 0; y < g.height_; ++y) {
      const std::string& row = rows[static_cast<std::size_t>(y)];
      if (row.size() != rows.front().size()) {
        throw std::invalid_argument("Grid::from_rows: row " + std::to_string(y) + " has " +
                                    std::to_string(row.size()) + " cells, expected " +
                                    std::to_string(rows.front().size()));
      }
      for (int x = 0; x < g.width_; ++x) {
        const char c = row[static_cast<std::size_t>(x)];
        if (c != '.' && c != '@') {
          throw std::invalid_argument(std::string("Grid::from_rows: unknown cell '") + c + "' in row " +
                                      std::to_string(y));
        }
        g.set_blocked({x, y}, c == '@');
      }
    }
    return g;
  }

  /// @brief Number of columns.
  /// @return The width.
  [[nodiscard]] int width() const noexcept { return width_; }
  /// @brief Number of rows.
  /// @return The height.
  [[nodiscard]] int height() const noexcept { return height_; }
  /// @brief Number of cells.
  /// @return `width() * height()`.
  [[nodiscard]] std::size_t size() const noexcept { return blocked_.size(); }

  /// @brief Whether a cell lies on the grid.
  /// @param c The cell.
  /// @return true inside the grid.
  [[nodiscard]] bool in_bounds(Cell c) const noexcept {
    return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_;
  }
  /// @brief The row-major index of a cell on the grid.
  /// @param c A cell inside the grid.
  /// @return `c.y * width() + c.x`.
  [[nodiscard]] std::size_t index(Cell c) const noexcept {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(c.x);
  }
  /// @brief The cell of a row-major index.
  /// @param i An index below size().
  /// @return The cell.
  [[nodiscard]] Cell cell(std::size_t i) const noexcept {
    return {static_cast<int>(i % static_cast<std::size_t>(width_)), static_cast<int>(i / static_cast<std::size_t>(width_))};
  }
  /// @brief Whether a cell is free (on the grid and not a static obstacle).
  /// @param c Any cell.
  /// @return true if a robot module may stand there.
  [[nodiscard]] bool free(Cell c) const noexcept { return in_bounds(c) && blocked_[index(c)] == 0; }
  /// @brief Whether the cell of an index is a static obstacle.
  /// @param i An index below size().
  /// @return true if blocked.
  [[nodiscard]] bool blocked(std::size_t i) const noexcept { return blocked_[i] != 0; }
  /// @brief Marks a cell blocked or free.
  /// @param c A cell inside the grid.
  /// @param blocked The new state.
  void set_blocked(Cell c, bool blocked) { blocked_.at(index(c)) = blocked ? 1 : 0; }
  /// @brief Number of free cells.
  /// @return The count.
  [[nodiscard]] std::size_t free_count() const noexcept {
    std::size_t n = 0;
    for (std::uint8_t b : blocked_) n += b == 0 ? 1 : 0;
    return n;
  }
  /// @brief The rows as text, `.` free and `@` blocked, top row first.
  /// @return One string per row.
  [[nodiscard]] std::vector<std::string> rows() const {
    std::vector<std::string> out(static_cast<std::size_t>(height_), std::string(static_cast<std::size_t>(width_), '.'));
    for (std::size_t i = 0; i < blocked_.size(); ++i) {
      if (blocked_[i] != 0) {
        const Cell c = cell(i);
        out[static_cast<std::size_t>(c.y)][static_cast<std::size_t>(c.x)] = '@';
      }
    }
    return out;
  }

  /// @brief Grids compare cell by cell.
  friend bool operator==(const Grid&, const Grid&) = default;

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<std::uint8_t> blocked_;
};

namespace detail {

// One line of the source with its 1-based number; `\r` before the newline is dropped.
struct Line {
  std::string_view text;
  std::size_t number;
};

inline std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0;
  std::size_t number = 1;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, number++});
    start = end + 1;
  }
  return lines;
}

inline bool is_passable(char c) noexcept { return c == '.' || c == 'G' || c == 'S'; }
inline bool is_blocking(char c) noexcept { return c == '@' || c == 'O' || c == 'T' || c == 'W' || c == '#'; }

inline std::string describe(char c) {
  if (c == '\t') return "'\\t'";
  if (c == ' ') return "' ' (space)";
  if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) {
    static constexpr char digits[] = "0123456789abcdef";
    const auto u = static_cast<unsigned char>(c);
    return std::string("byte 0x") + digits[u >> 4U] + digits[u & 15U];
  }
  return std::string("'") + c + "'";
}

// Parses "<keyword> <number>" of the header; returns the number.
inline int header_number(const std::string& source, const Line& line, std::string_view keyword) {
  const std::string_view text = line.text;
  if (text.substr(0, keyword.size()) != keyword || text.size() <= keyword.size() || text[keyword.size()] != ' ') {
    throw MapError(source, line.number, 1, "expected '" + std::string(keyword) + " <number>'");
  }
  std::size_t pos = keyword.size();
  while (pos < text.size() && text[pos] == ' ') ++pos;
  long long value = 0;
  const char* first = text.data() + pos;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range || (ec == std::errc{} && value > Grid::max_side)) {
    throw MapError(source, line.number, pos + 1,
                   std::string(keyword) + " is too large (at most " + std::to_string(Grid::max_side) + ")");
  }
  if (ec != std::errc{} || ptr == first) {
    throw MapError(source, line.number, pos + 1, std::string(keyword) + " must be a positive integer");
  }
  if (ptr != last) {
    throw MapError(source, line.number, static_cast<std::size_t>(ptr - text.data()) + 1,
                   "unexpected " + describe(*ptr) + " after the " + std::string(keyword));
  }
  if (value < 1) throw MapError(source, line.number, pos + 1, std::string(keyword) + " must be at least 1");
  return static_cast<int>(value);
}

inline Grid parse_rows(const std::string& source, const std::vector<Line>& lines, std::size_t first, int width,
                       int height) {
  Grid grid(width, height);
  for (int y = 0; y < height; ++y) {
    const Line& line = lines[first + static_cast<std::size_t>(y)];
    for (std::size_t x = 0; x < line.text.size() && x < static_cast<std::size_t>(width); ++x) {
      const char c = line.text[x];
      if (is_passable(c)) continue;
      if (!is_blocking(c)) {
        throw MapError(source, line.number, x + 1,
                       "unknown map character " + describe(c) + " (free: . G S; blocked: @ O T W #)");
      }
      grid.set_blocked({static_cast<int>(x), y}, true);
    }
    if (line.text.size() != static_cast<std::size_t>(width)) {
      throw MapError(source, line.number, std::min(line.text.size(), static_cast<std::size_t>(width)) + 1,
                     "row " + std::to_string(y) + " has " + std::to_string(line.text.size()) +
                         " cells, expected " + std::to_string(width));
    }
  }
  return grid;
}

}  // namespace detail

/// @brief Parses map text: the MovingAI format (`type`, `height H`, `width W`, `map`, then
/// H rows of W characters; free `.` `G` `S`, blocked `@` `O` `T` `W`), or a plain grid of
/// equally long rows of `.` and `@`/`#` without a header. Trailing empty lines are ignored.
/// @param text The map text.
/// @param source What to call the text in error messages (usually the file name).
/// @return The grid.
/// @throws MapError naming the source, line and column of the first problem.
inline Grid parse_map(std::string_view text, const std::string& source = "<map>") {
  std::vector<detail::Line> lines = detail::split_lines(text);
  while (!lines.empty() && lines.back().text.empty()) lines.pop_back();
  if (lines.empty()) throw MapError(source, 0, 0, "empty map file");

  const bool has_header = lines.front().text.substr(0, 4) == "type";
  if (!has_header) {
    // A plain grid: every line is a row.
    const char first = lines.front().text.empty() ? '\0' : lines.front().text.front();
    if (!detail::is_passable(first) && !detail::is_blocking(first)) {
      throw MapError(source, 1, 1, "expected the MovingAI header 'type octile' or a row of map cells, found " +
                                       (first == '\0' ? std::string("an empty line") : detail::describe(first)));
    }
    const std::size_t width = lines.front().text.size();
    if (width > static_cast<std::size_t>(Grid::max_side) || lines.size() > static_cast<std::size_t>(Grid::max_side)) {
      throw MapError(source, 1, 0, "map is too large (at most " + std::to_string(Grid::max_side) + " per side)");
    }
    return detail::parse_rows(source, lines, 0, static_cast<int>(width), static_cast<int>(lines.size()));
  }

  const detail::Line& type = lines[0];
  if (type.text.size() < 6 || type.text[4] != ' ' || type.text.find_first_not_of(' ', 5) == std::string_view::npos) {
    throw MapError(source, type.number, 1, "expected 'type <name>' (for example 'type octile')");
  }
  int width = 0;
  int height = 0;
  std::size_t k = 1;
  for (; k < lines.size() && k < 3; ++k) {
    const detail::Line& line = lines[k];
    if (line.text.substr(0, 6) == "height") {
      if (height != 0) throw MapError(source, line.number, 1, "height given twice");
      height = detail::header_number(source, line, "height");
    } else if (line.text.substr(0, 5) == "width") {
      if (width != 0) throw MapError(source, line.number, 1, "width given twice");
      width = detail::header_number(source, line, "width");
    } else {
      throw MapError(source, line.number, 1, std::string("expected '") + (height == 0 ? "height" : "width") +
                                                 " <number>' in the header");
    }
  }
  if (width == 0 || height == 0) {
    throw MapError(source, lines.size() < 3 ? lines.back().number + 1 : lines[k].number, 1,
                   std::string("missing '") + (height == 0 ? "height" : "width") + " <number>' in the header");
  }
  if (k >= lines.size() || lines[k].text != "map") {
    throw MapError(source, k < lines.size() ? lines[k].number : lines.back().number + 1, 1,
                   "expected 'map' after the header");
  }
  const std::size_t first = k + 1;
  const std::size_t rows = lines.size() - first;
  if (rows < static_cast<std::size_t>(height)) {
    throw MapError(source, lines.back().number + 1, 1,
                   "map has " + std::to_string(rows) + " rows, expected " + std::to_string(height));
  }
  if (rows > static_cast<std::size_t>(height)) {
    throw MapError(source, lines[first + static_cast<std::size_t>(height)].number, 1,
                   "map has more than the " + std::to_string(height) + " rows its header declares");
  }
  return detail::parse_rows(source, lines, first, width, height);
}

/// @brief Reads a map file (see parse_map).
/// @param path The file.
/// @return The grid.
/// @throws MapError if the file cannot be read or is malformed.
inline Grid load_map(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw MapError(path.string(), 0, 0, "cannot read the map file: " + ec.message());
  // A map of max_side^2 cells with line breaks, plus a header.
  const auto limit = static_cast<std::uintmax_t>(Grid::max_side) * (Grid::max_side + 2) + 4096;
  if (size > limit) throw MapError(path.string(), 0, 0, "map file is too large (" + std::to_string(size) + " bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapError(path.string(), 0, 0, "cannot open the map file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_map(text.str(), path.string());
}

/// @brief The MovingAI text of a grid (`type octile`, `.` free, `@` blocked).
/// @param grid The grid.
/// @return The file contents.
inline std::string format_map(const Grid& grid) {
  std::string out = "type octile\nheight " + std::to_string(grid.height()) + "\nwidth " +
                    std::to_string(grid.width()) + "\nmap\n";
  for (const std::string& row : grid.rows()) out += row + "\n";
  return out;
}

/// @brief Writes a grid as a MovingAI map file, atomically (io::write_text_atomically).
/// @param grid The grid.
/// @param path The file (replaced; its folder must exist).
/// @throws std::runtime_error with the system's reason if the file cannot be written.
inline void save_map(const Grid& grid, const std::filesystem::path& path) { io::write_text_atomically(path, format_map(grid)); }

}  // namespace decpomdp::smorphi
