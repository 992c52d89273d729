/// @file curves.hpp
/// @brief Learning curves: columns of a run's progress.csv, and SVG line charts of them,
/// with optional confidence bands (for curves aggregated over seeds).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "decpomdp/atomic_file.hpp"

namespace decpomdp::train {

/// @brief Points of a curve; `low`/`high` (empty, or as long as `x`) bound a band around `y`.
struct Curve {
  std::string label;         ///< legend entry (empty: no legend)
  std::vector<double> x;     ///< abscissae, increasing
  std::vector<double> y;     ///< ordinates
  std::vector<double> low;   ///< lower edge of the band
  std::vector<double> high;  ///< upper edge of the band
};

/// @brief One chart: a title, an x-axis label and its curves.
struct Chart {
  std::string title;                ///< above the chart
  std::string x_label = "timesteps";  ///< below the x axis
  std::vector<Curve> curves;        ///< drawn in order, each in its own colour
};

/// @brief A column of a progress.csv against its `timesteps` column; rows where the
/// column is empty (no episode ended in that iteration, no evaluation ran) are skipped.
/// @param csv The file.
/// @param column The column's name.
/// @return The curve (label = column).
/// @throws std::runtime_error if the file cannot be read, lacks either column, or holds a
/// cell that is not a number (the message gives the line).
[[nodiscard]] inline Curve progress_column(const std::filesystem::path& csv, const std::string& column) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot read");
  const auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream s(text);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!text.empty() && text.back() == ',') cells.emplace_back();
    return cells;
  };
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(csv.string() + ": empty file");
  const std::vector<std::string> header = split(line);
  const auto index = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(csv.string() + ":1: no column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t tx = index("timesteps");
  const std::size_t ty = index(column);
  Curve curve;
  curve.label = column;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    const std::vector<std::string> cells = split(line);
    if (tx >= cells.size() || ty >= cells.size() || cells[ty].empty()) continue;
    try {
      std::size_t used_x = 0, used_y = 0;
      const double x = std::stod(cells[tx], &used_x);
      const double y = std::stod(cells[ty], &used_y);
      if (used_x != cells[tx].size() || used_y != cells[ty].size()) throw std::invalid_argument("trailing text");
      curve.x.push_back(x);
      curve.y.push_back(y);
    } catch (const std::logic_error&) {
      throw std::runtime_error(csv.string() + ":" + std::to_string(number) + ": column '" + column +
                               "' or 'timesteps' is not a number");
    }
  }
  return curve;
}

namespace detail {

// Short tick labels: 3M, 41k, 99.5.
inline std::string axis_label(double v) {
  char text[32];
  const double a = v < 0 ? -v : v;
  if (a >= 1e6) std::snprintf(text, sizeof text, "%.3gM", v / 1e6);
  else if (a >= 1e4) std::snprintf(text, sizeof text, "%.3gk", v / 1e3);
  else std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

// One chart drawn at (x0, 0) in a width x height box.
inline void draw_chart(std::ostream& out, double x0, double width, double height, const Chart& chart) {
  static constexpr const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  const double left = 60, right = 25, top = 30, bottom = 40;
  out << "<g transform=\"translate(" << x0 << ",0)\">\n"
      << "<text x=\"" << width / 2 << "\" y=\"18\" text-anchor=\"middle\" font-size=\"14\">" << chart.title
      << "</text>\n<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << width - left - right << "\" height=\""
      << height - top - bottom << "\" fill=\"none\" stroke=\"#888\"/>\n";
  bool any = false;
  double xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  const auto extend = [&](double x, double y) {
    if (!any) {
      xmin = xmax = x;
      ymin = ymax = y;
      any = true;
    }
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  };
  for (const Curve& c : chart.curves) {
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      extend(c.x[i], c.y[i]);
      if (!c.low.empty()) extend(c.x[i], c.low[i]);
      if (!c.high.empty()) extend(c.x[i], c.high[i]);
    }
  }
  if (xmax == xmin) xmax = xmin + 1;
  if (ymax == ymin) ymax = ymin + 1;
  const auto px = [&](double x) { return left + (x - xmin) / (xmax - xmin) * (width - left - right); };
  const auto py = [&](double y) { return height - bottom - (y - ymin) / (ymax - ymin) * (height - top - bottom); };
  for (std::size_t k = 0; k < chart.curves.size(); ++k) {
    const Curve& c = chart.curves[k];
    const char* colour = colours[k % std::size(colours)];
    if (!c.low.empty() && !c.high.empty() && !c.x.empty()) {
      out << "<polygon fill=\"" << colour << "\" fill-opacity=\"0.2\" stroke=\"none\" points=\"";
      for (std::size_t i = 0; i < c.x.size(); ++i) out << px(c.x[i]) << ',' << py(c.high[i]) << ' ';
      for (std::size_t i = c.x.size(); i-- > 0;) out << px(c.x[i]) << ',' << py(c.low[i]) << ' ';
      out << "\"/>\n";
    }
    out << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.5\" points=\"";
    for (std::size_t i = 0; i < c.x.size(); ++i) out << px(c.x[i]) << ',' << py(c.y[i]) << ' ';
    out << "\"/>\n";
    if (!c.label.empty() && chart.curves.size() > 1) {
      // Lower right: learning curves rise, so that corner is usually empty.
      const double ly = height - bottom - 8 - 14 * static_cast<double>(chart.curves.size() - 1 - k);
      const double lx = width - right - 90;
      out << "<line x1=\"" << lx << "\" y1=\"" << ly - 4 << "\" x2=\"" << lx + 16 << "\" y2=\"" << ly - 4
          << "\" stroke=\"" << colour << "\" stroke-width=\"2\"/>\n<text x=\"" << lx + 20 << "\" y=\"" << ly
          << "\" font-size=\"11\">" << c.label << "</text>\n";
    }
  }
  if (any) {
    for (const double v : {ymin, ymax}) {
      out << "<text x=\"" << left - 4 << "\" y=\"" << py(v) + 4 << "\" text-anchor=\"end\" font-size=\"11\">"
          << axis_label(v) << "</text>\n";
    }
    for (const double v : {xmin, xmax}) {
      out << "<text x=\"" << px(v) << "\" y=\"" << height - bottom + 15 << "\" text-anchor=\"middle\" font-size=\"11\">"
          << axis_label(v) << "</text>\n";
    }
  }
  out << "<text x=\"" << (left + width - right) / 2 << "\" y=\"" << height - 8
      << "\" text-anchor=\"middle\" font-size=\"12\">" << chart.x_label << "</text>\n</g>\n";
}

}  // namespace detail

/// @brief Writes charts side by side (400 x 300 each) as one SVG file.
/// @param path The file.
/// @param charts The charts, left to right.
/// @throws std::runtime_error if the file cannot be written.
inline void write_charts_svg(const std::filesystem::path& path, const std::vector<Chart>& charts) {
  const double width = 400, height = 300;
  std::ostringstream out;
  const double total = width * static_cast<double>(std::max<std::size_t>(charts.size(), 1));
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << total << "\" height=\"" << height
      << "\" font-family=\"sans-serif\">\n<rect width=\"" << total << "\" height=\"" << height << "\" fill=\"white\"/>\n";
  for (std::size_t k = 0; k < charts.size(); ++k) detail::draw_chart(out, width * static_cast<double>(k), width, height, charts[k]);
  out << "</svg>\n";
  io::write_text_atomically(path, out.str());
}

}  // namespace decpomdp::train
