/// @file writer.hpp
/// @brief Writes a DecPomdp as a `.dpomdp` file that parse_dpomdp reads back to an equal model.
#pragma once

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "decpomdp/atomic_file.hpp"
#include "decpomdp/model/dec_pomdp.hpp"

namespace decpomdp::model {

namespace detail {

// The shortest text that reads back to exactly the same double.
inline std::string exact_number(double x) {
  char buffer[40];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, x);
  if (error != std::errc{}) throw std::logic_error("exact_number: buffer too small");
  return std::string(buffer, end);
}

inline void write_count_or_names(std::ostream& out, const std::vector<std::string>& names) {
  if (names.front().empty()) {
    out << names.size();
    return;
  }
  for (std::size_t k = 0; k < names.size(); ++k) out << (k ? " " : "") << names[k];
}

}  // namespace detail

/// @brief Writes a model in the `.dpomdp` format.
///
/// The header keeps the model's names (or counts when unnamed), discount and value kind.
/// Probabilities are written with the shortest decimal text that reads back to the same
/// double, so parsing the output gives an equal model. Rows of T and O with more than a
/// third of their entries non-zero are written as rows, sparser ones entry by entry;
/// rewards are written as `R: <a> : <s> : * : * : <r>` for every non-zero R(s, a) (costs,
/// negated, for a `values: cost` model). Rewards that depended on the next state or the
/// observation in the source are written as their expectation R(s, a), which is what the
/// model holds.
/// @param model The model.
/// @param out Where to write.
/// @param comment Optional text for a `#` comment at the top (one line per line of text).
inline void write_dpomdp(const DecPomdp& model, std::ostream& out, const std::string& comment = "") {
  using detail::exact_number;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out << "# " << line << '\n';
  const std::size_t ns = model.num_states();
  const std::size_t n = model.num_agents();
  out << "agents: ";
  detail::write_count_or_names(out, model.agent_names());
  out << "\ndiscount: " << exact_number(model.discount()) << '\n';
  out << "values: " << (model.values() == ValueKind::cost ? "cost" : "reward") << '\n';
  out << "states: ";
  detail::write_count_or_names(out, model.state_names());
  out << "\nstart:\n";
  for (std::size_t s = 0; s < ns; ++s) {
    out << (s ? " " : "") << exact_number(model.initial_belief()(static_cast<Eigen::Index>(s)));
  }
  out << "\nactions:\n";
  for (std::size_t i = 0; i < n; ++i) {
    detail::write_count_or_names(out, model.action_names(i));
    out << '\n';
  }
  out << "observations:\n";
  for (std::size_t i = 0; i < n; ++i) {
    detail::write_count_or_names(out, model.observation_names(i));
    out << '\n';
  }

  const auto write_rows = [&](char letter, const DecPomdp::SparseMatrix& m, std::size_t a) {
    const std::string ja = model.joint_action_label(a);
    const auto columns = static_cast<std::size_t>(m.cols());
    for (Eigen::Index row = 0; row < m.rows(); ++row) {
      const std::string from = model.state_label(static_cast<std::size_t>(row));
      std::size_t nonzero = 0;
      for (DecPomdp::SparseMatrix::InnerIterator it(m, row); it; ++it) ++nonzero;
      if (nonzero * 3 > columns) {
        out << letter << ": " << ja << " : " << from << " :\n";
        Eigen::RowVectorXd dense = Eigen::RowVectorXd::Zero(m.cols());
        for (DecPomdp::SparseMatrix::InnerIterator it(m, row); it; ++it) dense(it.col()) = it.value();
        for (Eigen::Index k = 0; k < dense.size(); ++k) out << (k ? " " : "") << exact_number(dense(k));
        out << '\n';
        continue;
      }
      for (DecPomdp::SparseMatrix::InnerIterator it(m, row); it; ++it) {
        const auto col = static_cast<std::size_t>(it.col());
        out << letter << ": " << ja << " : " << from << " : "
            << (letter == 'T' ? model.state_label(col) : model.joint_observation_label(col)) << " : "
            << exact_number(it.value()) << '\n';
      }
    }
  };
  out << "# T: <joint action> : <state> : <next state> : P(next | state, action)\n";
  for (std::size_t a = 0; a < model.num_joint_actions(); ++a) write_rows('T', model.transition(a), a);
  out << "# O: <joint action> : <next state> : <joint observation> : P(observation | action, next)\n";
  for (std::size_t a = 0; a < model.num_joint_actions(); ++a) write_rows('O', model.observation(a), a);
  out << "# R: <joint action> : <state> : * : * : " << (model.values() == ValueKind::cost ? "cost" : "reward") << '\n';
  const double sign = model.values() == ValueKind::cost ? -1.0 : 1.0;
  for (std::size_t a = 0; a < model.num_joint_actions(); ++a) {
    for (std::size_t s = 0; s < ns; ++s) {
      const double r = model.reward(s, a);
      if (r == 0.0) continue;
      out << "R: " << model.joint_action_label(a) << " : " << model.state_label(s) << " : * : * : "
          << exact_number(sign * r) << '\n';
    }
  }
}

/// @brief A model as `.dpomdp` text.
/// @param model The model.
/// @param comment Optional text for a comment at the top.
/// @return The text.
[[nodiscard]] inline std::string to_dpomdp(const DecPomdp& model, const std::string& comment = "") {
  std::ostringstream out;
  write_dpomdp(model, out, comment);
  return out.str();
}

/// @brief Writes a model to a `.dpomdp` file, atomically (io::write_text_atomically).
/// @param model The model.
/// @param file The file (created or replaced; its folder must exist).
/// @param comment Optional text for a comment at the top.
/// @throws std::runtime_error with the system's reason if the file cannot be written.
inline void save_dpomdp(const DecPomdp& model, const std::filesystem::path& file, const std::string& comment = "") {
  io::write_text_atomically(file, to_dpomdp(model, comment));
}

}  // namespace decpomdp::model
