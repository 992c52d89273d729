/// @file parser.hpp
/// @brief Reads the `.dpomdp` format of the MADP Toolbox into a DecPomdp, with errors that
/// name the file, line and column and say what was expected.
///
/// The format is documented line by line in MADP's `problems/example.dpomdp`; docs/dpomdp.md
/// lists what this reader accepts, including its few deliberate extensions.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "decpomdp/model/dec_pomdp.hpp"
#include "decpomdp/model/joint_space.hpp"

namespace decpomdp::model {

/// @brief A `.dpomdp` text that cannot be read: what() is `source:line:column: message`.
class ParseError : public std::runtime_error {
 public:
  /// @brief An error at a position.
  /// @param source The file name (or another label of the text).
  /// @param line 1-based line number; 0 for the file as a whole (one that cannot be opened),
  /// which the message then names without a position.
  /// @param column 1-based column (byte) number.
  /// @param message What is wrong and what was expected.
  ParseError(std::string source, std::size_t line, std::size_t column, std::string message)
      : std::runtime_error(source + (line == 0 ? "" : ":" + std::to_string(line) + ":" + std::to_string(column)) +
                           ": " + message),
        source_(std::move(source)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}

  /// @brief The file name given to the parser.
  /// @return The source label.
  [[nodiscard]] const std::string& source() const noexcept { return source_; }
  /// @brief Where the error is.
  /// @return The 1-based line.
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  /// @brief Where on the line the error is.
  /// @return The 1-based column.
  [[nodiscard]] std::size_t column() const noexcept { return column_; }
  /// @brief The message without the position.
  /// @return The message.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string source_;
  std::size_t line_;
  std::size_t column_;
  std::string message_;
};

/// @brief Settings of the reader.
struct ParseOptions {
  /// How far a row of T or O, or the start distribution, may sum from 1.
  double tolerance = DecPomdp::default_tolerance;
  /// Largest number of dense entries (|S|^2 |A| + |S| |JO| |A|) the reader will allocate;
  /// larger models are refused with an error instead of exhausting memory.
  std::size_t max_entries = std::size_t{1} << 27U;
};

/// @brief The header of a `.dpomdp` file: everything before the first `T:`, `O:` or `R:`
/// line (names are empty strings where the file gives a count).
struct DpomdpHeader {
  std::vector<std::string> agents;                     ///< one entry per agent
  double discount = 1.0;                               ///< the declared discount
  ValueKind values = ValueKind::reward;                ///< rewards or costs
  std::vector<std::string> states;                     ///< one entry per state
  Eigen::VectorXd initial_belief;                      ///< the start distribution
  std::vector<std::vector<std::string>> actions;       ///< per agent, one entry per action
  std::vector<std::vector<std::string>> observations;  ///< per agent, one entry per observation
};

namespace detail {

struct Token {
  enum class Kind { identifier, number, colon, star };
  Kind kind = Kind::identifier;
  std::string_view text;
  std::size_t column = 0;  // 1-based
  double value = 0.0;      // numbers only
  bool is_index = false;   // an unsigned integer literal (digits only)
};

struct SourceLine {
  std::size_t number = 0;  // 1-based
  std::string_view text;
  std::vector<Token> tokens;
  [[nodiscard]] std::size_t end_column() const { return text.size() + 1; }
};

// One sequence of joint indices (joint actions or joint observations) or of states, as a
// `T:`, `O:` or `R:` line names them (wildcards expanded).
using IndexList = std::vector<std::size_t>;

// The reward lines, kept so that R(s, a, s', o) forms and later overwrites are honoured;
// R(s, a) = sum_{s', o} T(s'|s,a) O(o|a,s') R(s,a,s',o) is taken once T and O are final.
class RewardTable {
 public:
  RewardTable(std::size_t states, std::size_t joint_actions, std::size_t joint_observations)
      : states_(states),
        joint_observations_(joint_observations),
        base_(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(states), static_cast<Eigen::Index>(joint_actions))),
        detail_(states * joint_actions),
        kind_(states * joint_actions, Kind::state_action) {}

  static constexpr std::size_t any = std::numeric_limits<std::size_t>::max();

  // Sets R(s, a, s', o) = value for s' = next (or all when any) and o = obs (or all).
  void set(std::size_t s, std::size_t a, std::size_t next, std::size_t obs, double value) {
    const std::size_t pair = a * states_ + s;
    std::vector<double>& d = detail_[pair];
    if (next == any && obs == any) {
      base_(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(a)) = value;
      kind_[pair] = Kind::state_action;
      d.clear();
      d.shrink_to_fit();
      return;
    }
    if (obs == any) {
      ensure(pair, s, a, Kind::next_state);
      if (kind_[pair] == Kind::next_state) {
        d[next] = value;
      } else {
        std::fill_n(d.begin() + static_cast<std::ptrdiff_t>(next * joint_observations_), joint_observations_, value);
      }
      return;
    }
    ensure(pair, s, a, Kind::next_state_observation);
    if (next == any) {
      for (std::size_t n = 0; n < states_; ++n) d[n * joint_observations_ + obs] = value;
    } else {
      d[next * joint_observations_ + obs] = value;
    }
  }

  // Entries the detailed rules hold now (to refuse a table that would not fit in memory).
  [[nodiscard]] std::size_t detail_entries() const { return detail_entries_; }

  [[nodiscard]] Eigen::MatrixXd expected(const std::vector<Eigen::MatrixXd>& t,
                                         const std::vector<Eigen::MatrixXd>& o) const {
    Eigen::MatrixXd r = base_;
    for (std::size_t a = 0; a < t.size(); ++a) {
      for (std::size_t s = 0; s < states_; ++s) {
        const std::size_t pair = a * states_ + s;
        if (kind_[pair] == Kind::state_action) continue;
        const std::vector<double>& d = detail_[pair];
        double sum = 0.0;
        for (std::size_t n = 0; n < states_; ++n) {
          const double p = t[a](static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(n));
          if (p == 0.0) continue;
          if (kind_[pair] == Kind::next_state) {
            sum += p * d[n];
          } else {
            double inner = 0.0;
            for (std::size_t k = 0; k < joint_observations_; ++k) {
              inner += o[a](static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k)) * d[n * joint_observations_ + k];
            }
            sum += p * inner;
          }
        }
        r(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(a)) = sum;
      }
    }
    return r;
  }

 private:
  enum class Kind : unsigned char { state_action, next_state, next_state_observation };

  // Makes the pair's table at least as detailed as `wanted`, spreading the values it had.
  void ensure(std::size_t pair, std::size_t s, std::size_t a, Kind wanted) {
    std::vector<double>& d = detail_[pair];
    const double base = base_(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(a));
    if (kind_[pair] == Kind::state_action) {
      if (wanted == Kind::next_state) {
        d.assign(states_, base);
      } else {
        d.assign(states_ * joint_observations_, base);
      }
      detail_entries_ += d.size();
      kind_[pair] = wanted;
    } else if (kind_[pair] == Kind::next_state && wanted == Kind::next_state_observation) {
      std::vector<double> wide(states_ * joint_observations_);
      for (std::size_t n = 0; n < states_; ++n) {
        std::fill_n(wide.begin() + static_cast<std::ptrdiff_t>(n * joint_observations_), joint_observations_, d[n]);
      }
      detail_entries_ += wide.size() - d.size();
      d = std::move(wide);
      kind_[pair] = wanted;
    }
  }

  std::size_t states_;
  std::size_t joint_observations_;
  Eigen::MatrixXd base_;
  std::vector<std::vector<double>> detail_;
  std::vector<Kind> kind_;
  std::size_t detail_entries_ = 0;
};

class DpomdpParser {
 public:
  DpomdpParser(std::string_view text, std::string_view source, const ParseOptions& options)
      : source_(source), options_(options) {
    std::size_t start = 0;
    while (start <= text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      std::string_view line = text.substr(start, end - start);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      lines_.push_back(line);
      start = end + 1;
    }
  }

  DecPomdp run() {
    read_header();
    allocate();
    read_body();
    return finish();
  }

  DpomdpHeader run_header() {
    read_header();
    check_start();
    return {agents_, discount_, values_, states_, belief_, actions_, observations_};
  }

 private:
  // ------------------------------------------------------------------ errors
  [[noreturn]] void fail(std::size_t line, std::size_t column, const std::string& message) const {
    throw ParseError(std::string(source_), line, column, message);
  }
  [[noreturn]] void fail(const SourceLine& line, const Token& token, const std::string& message) const {
    fail(line.number, token.column, message);
  }
  [[noreturn]] void fail_at_end(const SourceLine& line, const std::string& message) const {
    fail(line.number, line.end_column(), message);
  }
  [[noreturn]] void fail_eof(const std::string& expected) const {
    fail(last_line_, last_column_, "unexpected end of file: expected " + expected);
  }

  static std::string quoted(std::string_view text) { return "'" + std::string(text) + "'"; }

  static std::string describe(const Token& token) {
    switch (token.kind) {
      case Token::Kind::colon: return "':'";
      case Token::Kind::star: return "'*'";
      default: return quoted(token.text);
    }
  }

  // ------------------------------------------------------------------ lines and tokens
  void tokenize(SourceLine& line) const {
    const std::string_view text = line.text;
    std::size_t i = 0;
    while (i < text.size()) {
      const char c = text[i];
      if (c == ' ' || c == '\t' || c == '\v' || c == '\f') {
        ++i;
        continue;
      }
      if (c == '#') break;  // a comment runs to the end of the line
      Token token;
      token.column = i + 1;
      if (c == ':' || c == '*') {
        token.kind = c == ':' ? Token::Kind::colon : Token::Kind::star;
        token.text = text.substr(i, 1);
        ++i;
      } else if (is_letter(c)) {
        std::size_t j = i + 1;
        while (j < text.size() && (is_letter(text[j]) || is_digit(text[j]) || text[j] == '-' || text[j] == '_')) ++j;
        token.kind = Token::Kind::identifier;
        token.text = text.substr(i, j - i);
        i = j;
      } else if (is_digit(c) || c == '.' || c == '+' || c == '-') {
        std::size_t j = i;
        while (j < text.size() && !is_delimiter(text[j])) ++j;
        token.kind = Token::Kind::number;
        token.text = text.substr(i, j - i);
        if (!parse_number(token)) fail(line.number, token.column, "bad number " + quoted(token.text));
        i = j;
      } else {
        fail(line.number, i + 1,
             "unexpected character " + quoted(text.substr(i, 1)) +
                 " (expected a name, a number, ':', '*' or a '#' comment)");
      }
      line.tokens.push_back(token);
    }
  }

  static bool is_letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
  static bool is_digit(char c) { return c >= '0' && c <= '9'; }
  static bool is_delimiter(char c) {
    return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == ':' || c == '#' || c == '*';
  }

  // [+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?
  static bool parse_number(Token& token) {
    std::string_view t = token.text;
    std::size_t i = 0;
    bool negative = false;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) {
      negative = t[i] == '-';
      ++i;
    }
    const std::size_t mantissa = i;
    std::size_t digits = 0;
    while (i < t.size() && is_digit(t[i])) ++i, ++digits;
    bool fraction = false;
    if (i < t.size() && t[i] == '.') {
      fraction = true;
      ++i;
      while (i < t.size() && is_digit(t[i])) ++i, ++digits;
    }
    if (digits == 0) return false;
    bool exponent = false;
    if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
      exponent = true;
      ++i;
      if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
      const std::size_t first = i;
      while (i < t.size() && is_digit(t[i])) ++i;
      if (i == first) return false;
    }
    if (i != t.size()) return false;
    double value = 0.0;
    const char* begin = t.data() + mantissa;
    const auto [end, error] = std::from_chars(begin, t.data() + t.size(), value);
    if (error != std::errc{} || end != t.data() + t.size()) return false;
    token.value = negative ? -value : value;
    token.is_index = i == mantissa + digits && !fraction && !exponent && mantissa == 0;
    return std::isfinite(token.value);
  }

  // The next line that holds tokens, or nullptr at the end of the text.
  const SourceLine* take() {
    if (!peek()) return nullptr;
    const SourceLine* line = &pending_;
    has_pending_ = false;
    last_line_ = line->number;
    last_column_ = line->end_column();
    current_ = *line;
    return &current_;
  }

  const SourceLine* peek() {
    if (has_pending_) return &pending_;
    while (next_ < lines_.size()) {
      SourceLine line;
      line.number = next_ + 1;
      line.text = lines_[next_];
      ++next_;
      tokenize(line);
      if (!line.tokens.empty()) {
        pending_ = std::move(line);
        has_pending_ = true;
        return &pending_;
      }
    }
    return nullptr;
  }

  // ------------------------------------------------------------------ header
  static constexpr const char* header_order =
      "the header is: agents, discount, values, states, start, actions, observations, each once and in this order";

  // Takes the line `keyword: ...` (or `start include: ...`) and returns what follows the colon.
  std::vector<Token> header_line(std::string_view keyword, std::string_view* qualifier = nullptr) {
    const SourceLine* line = take();
    if (!line) fail_eof(quoted(std::string(keyword) + ":") + " (" + header_order + ")");
    const std::vector<Token>& t = line->tokens;
    if (t[0].kind != Token::Kind::identifier || t[0].text != keyword) {
      fail(*line, t[0], "expected " + quoted(std::string(keyword) + ":") + ", found " + describe(t[0]) + " (" +
                            header_order + ")");
    }
    std::size_t k = 1;
    if (qualifier && k < t.size() && t[k].kind == Token::Kind::identifier &&
        (t[k].text == "include" || t[k].text == "exclude")) {
      *qualifier = t[k].text;
      ++k;
    }
    if (k >= t.size() || t[k].kind != Token::Kind::colon) {
      if (k < t.size()) fail(*line, t[k], "expected ':' after " + quoted(keyword) + ", found " + describe(t[k]));
      fail_at_end(*line, "expected ':' after " + quoted(keyword));
    }
    header_line_ = *line;
    return {t.begin() + static_cast<std::ptrdiff_t>(k + 1), t.end()};
  }

  // A count or a list of names (states, or one agent's actions or observations). A count
  // above @p limit is refused before anything is allocated; @p why says what it bounds.
  std::vector<std::string> count_or_names(const SourceLine& line, const std::vector<Token>& tokens,
                                          const std::string& noun, const std::string& owner, double limit,
                                          const std::string& why) {
    if (tokens.empty()) fail_at_end(line, "expected the number of " + noun + "s" + owner + " or a list of their names");
    if (tokens[0].kind == Token::Kind::number) {
      if (!tokens[0].is_index || tokens[0].value < 1.0) {
        fail(line, tokens[0], "expected a positive whole number of " + noun + "s" + owner + ", found " +
                                  describe(tokens[0]));
      }
      if (tokens.size() > 1) {
        fail(line, tokens[1], "expected only the number of " + noun + "s" + owner + ", found " + describe(tokens[1]) +
                                  " after it (give either a count or names)");
      }
      if (tokens[0].value > std::floor(limit)) {
        fail(line, tokens[0], "too many " + noun + "s" + owner + " (" + std::string(tokens[0].text) + "): " + why);
      }
      return std::vector<std::string>(static_cast<std::size_t>(tokens[0].value));
    }
    std::vector<std::string> names;
    for (const Token& token : tokens) {
      if (token.kind != Token::Kind::identifier) {
        fail(line, token, "expected a " + noun + " name" + owner + ", found " + describe(token) +
                              " (give either a count or names)");
      }
      if (is_reserved_word(token.text)) {
        fail(line, token, quoted(token.text) + " is a reserved word and cannot name a " + noun);
      }
      if (std::find(names.begin(), names.end(), token.text) != names.end()) {
        fail(line, token, "duplicate " + noun + " name " + quoted(token.text) + owner);
      }
      names.emplace_back(token.text);
    }
    return names;
  }

  void read_header() {
    {
      const std::vector<Token> rest = header_line("agents");
      const SourceLine line = header_line_;
      // Each agent needs a line of actions and one of observations.
      const std::size_t lines = lines_.size() - (lines_.back().empty() ? 1 : 0);  // after a final newline
      agents_ = count_or_names(line, rest, "agent", "", static_cast<double>(lines),
                               "the file has " + std::to_string(lines) + " lines, each agent needs two");
    }
    {
      const std::vector<Token> rest = header_line("discount");
      if (rest.empty()) fail_at_end(header_line_, "expected the discount factor (a number in [0, 1])");
      if (rest[0].kind != Token::Kind::number) {
        fail(header_line_, rest[0], "expected the discount factor (a number in [0, 1]), found " + describe(rest[0]));
      }
      if (rest.size() > 1) fail(header_line_, rest[1], "expected one number, found " + describe(rest[1]) + " after it");
      if (rest[0].value < 0.0 || rest[0].value > 1.0) {
        fail(header_line_, rest[0], "the discount factor must be in [0, 1], found " + describe(rest[0]));
      }
      discount_ = rest[0].value;
    }
    {
      const std::vector<Token> rest = header_line("values");
      if (rest.empty()) fail_at_end(header_line_, "expected 'reward' or 'cost'");
      if (rest[0].kind != Token::Kind::identifier || (rest[0].text != "reward" && rest[0].text != "cost")) {
        fail(header_line_, rest[0], "expected 'reward' or 'cost', found " + describe(rest[0]));
      }
      if (rest.size() > 1) fail(header_line_, rest[1], "expected nothing after " + quoted(rest[0].text));
      values_ = rest[0].text == "cost" ? ValueKind::cost : ValueKind::reward;
    }
    {
      const std::vector<Token> rest = header_line("states");
      const SourceLine line = header_line_;
      states_ = count_or_names(line, rest, "state", "", std::sqrt(static_cast<double>(options_.max_entries)),
                               "the transition probabilities alone would be more than " + entries_limit());
    }
    read_start();
    read_agent_lists("actions", "action", actions_);
    read_agent_lists("observations", "observation", observations_);
  }

  [[nodiscard]] std::string entries_limit() const {
    return "ParseOptions::max_entries = " + std::to_string(options_.max_entries) + " entries";
  }

  // The most entries that the next count of actions or observations may multiply: the
  // transitions (|S|^2 per joint action) for actions, the observations (|S| per joint action
  // and joint observation) for observations, with the counts read so far.
  [[nodiscard]] double count_limit(const std::vector<std::vector<std::string>>& read, bool actions) const {
    double per_unit = static_cast<double>(states_.size()) * (actions ? static_cast<double>(states_.size()) : 1.0);
    for (const auto& a : actions ? read : actions_) per_unit *= static_cast<double>(a.size());
    if (!actions) {
      for (const auto& o : read) per_unit *= static_cast<double>(o.size());
    }
    return static_cast<double>(options_.max_entries) / per_unit;
  }

  void read_start() {
    std::string_view qualifier;
    const std::vector<Token> rest = header_line("start", &qualifier);
    const SourceLine line = header_line_;
    const std::size_t ns = states_.size();
    belief_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(ns));
    if (!qualifier.empty()) {
      if (rest.empty()) fail_at_end(line, "expected the states to " + std::string(qualifier) + " (names or indices)");
      std::vector<bool> listed(ns, false);
      for (const Token& token : rest) {
        const std::size_t s = state(line, token, false);
        if (listed[s]) fail(line, token, "state " + quoted(token.text) + " is listed twice");
        listed[s] = true;
      }
      const bool include = qualifier == "include";
      const auto chosen = static_cast<std::size_t>(std::count(listed.begin(), listed.end(), include));
      if (chosen == 0) fail(line, rest[0], "'start exclude:' leaves no state to start in");
      for (std::size_t s = 0; s < ns; ++s) {
        if (listed[s] == include) belief_(static_cast<Eigen::Index>(s)) = 1.0 / static_cast<double>(chosen);
      }
      start_line_ = line.number;
      return;
    }
    if (rest.empty()) {  // the distribution is on the next line
      const SourceLine* next = take();
      if (!next) fail_eof("the start distribution ('uniform' or " + std::to_string(ns) + " probabilities)");
      start_line_ = next->number;
      if (is_keyword(next->tokens[0], "uniform")) {
        expect_alone(*next, "'uniform'");
        belief_.setConstant(1.0 / static_cast<double>(ns));
      } else {
        belief_ = probability_row(*next, ns, "the start distribution (one probability per state)");
      }
      return;
    }
    start_line_ = line.number;
    if (rest.size() == 1 && is_keyword(rest[0], "uniform")) {
      belief_.setConstant(1.0 / static_cast<double>(ns));
    } else if (rest.size() == 1 && (rest[0].kind == Token::Kind::identifier || rest[0].is_index)) {
      belief_(static_cast<Eigen::Index>(state(line, rest[0], false))) = 1.0;
    } else {
      SourceLine same = line;
      same.tokens = rest;
      belief_ = probability_row(same, ns, "the start distribution (one probability per state)");
    }
  }

  void read_agent_lists(std::string_view keyword, const std::string& noun, std::vector<std::vector<std::string>>& out) {
    const std::vector<Token> rest = header_line(keyword);
    const std::size_t n = agents_.size();
    const std::string too_large = "the model would hold more than " + entries_limit();
    out.clear();
    if (!rest.empty()) {  // the first agent's list on the same line
      SourceLine line = header_line_;
      out.push_back(count_or_names(line, rest, noun, " of agent 0", count_limit(out, noun == "action"), too_large));
    }
    while (out.size() < n) {
      const std::string owner = " of agent " + std::to_string(out.size());
      const SourceLine* line = take();
      if (!line) fail_eof("the " + noun + "s" + owner + " (one line per agent: a count or names)");
      for (const Token& token : line->tokens) {
        if (token.kind == Token::Kind::colon) {
          fail(*line, line->tokens[0], "expected the " + noun + "s" + owner + " (one line per agent: a count or names), found " +
                                           describe(line->tokens[0]) + " (" + std::to_string(n) + " agents need " +
                                           std::to_string(n) + " lines)");
        }
      }
      out.push_back(count_or_names(*line, line->tokens, noun, owner, count_limit(out, noun == "action"), too_large));
    }
  }

  void allocate() {
    std::vector<std::size_t> action_counts;
    std::vector<std::size_t> observation_counts;
    for (const auto& a : actions_) action_counts.push_back(a.size());
    for (const auto& o : observations_) observation_counts.push_back(o.size());
    const auto too_large = [&](const std::string& what) {
      fail(header_line_.number, 1, "the model is too large to hold explicitly (" + what + ")");
    };
    try {
      joint_actions_ = JointSpace(action_counts);
      joint_observations_ = JointSpace(observation_counts);
    } catch (const std::invalid_argument&) {
      too_large("the joint action or observation count overflows");
    }
    const double ns = static_cast<double>(states_.size());
    const double entries = ns * ns * static_cast<double>(joint_actions_.size()) +
                           ns * static_cast<double>(joint_observations_.size()) * static_cast<double>(joint_actions_.size());
    if (entries > static_cast<double>(options_.max_entries)) {
      too_large(format_number(entries) + " probabilities, more than ParseOptions::max_entries = " +
                std::to_string(options_.max_entries));
    }
    const auto s = static_cast<Eigen::Index>(states_.size());
    transitions_.assign(joint_actions_.size(), Eigen::MatrixXd::Zero(s, s));
    observations_p_.assign(joint_actions_.size(),
                           Eigen::MatrixXd::Zero(s, static_cast<Eigen::Index>(joint_observations_.size())));
    transition_line_.assign(joint_actions_.size() * states_.size(), 0);
    observation_line_.assign(joint_actions_.size() * states_.size(), 0);
    rewards_.emplace(states_.size(), joint_actions_.size(), joint_observations_.size());
  }

  // ------------------------------------------------------------------ references
  static bool is_keyword(const Token& token, std::string_view word) {
    return token.kind == Token::Kind::identifier && token.text == word;
  }

  void expect_alone(const SourceLine& line, const std::string& what) const {
    if (line.tokens.size() > 1) fail(line, line.tokens[1], "expected nothing after " + what + ", found " + describe(line.tokens[1]));
  }

  static std::string choices(const std::vector<std::string>& names) {
    if (names.front().empty()) return "indices 0.." + std::to_string(names.size() - 1);
    if (names.size() > 12) return std::to_string(names.size()) + " names or indices 0.." + std::to_string(names.size() - 1);
    std::string text = "one of";
    for (const std::string& n : names) text += " " + n;
    return text + ", or an index";
  }

  // An individual item: an index or a name from `names` (or '*' when allowed: returns npos).
  std::size_t item(const SourceLine& line, const Token& token, const std::vector<std::string>& names,
                   const std::string& noun, const std::string& owner, bool allow_star) const {
    if (token.kind == Token::Kind::star) {
      if (allow_star) return std::string_view::npos;
      fail(line, token, "expected a " + noun + owner + " (a name or an index), found '*'");
    }
    if (token.kind == Token::Kind::number) {
      if (!token.is_index) fail(line, token, "expected a " + noun + " index" + owner + ", found " + describe(token));
      if (token.value >= static_cast<double>(names.size())) {
        fail(line, token, noun + " index " + std::string(token.text) + owner + " is out of range (" +
                              std::to_string(names.size()) + " " + noun + "s: 0.." + std::to_string(names.size() - 1) + ")");
      }
      return static_cast<std::size_t>(token.value);
    }
    if (token.kind == Token::Kind::identifier) {
      const auto it = std::find(names.begin(), names.end(), token.text);
      if (it == names.end()) {
        fail(line, token, "unknown " + noun + " " + quoted(token.text) + owner + " (expected " + choices(names) + ")");
      }
      return static_cast<std::size_t>(it - names.begin());
    }
    fail(line, token, "expected a " + noun + owner + ", found " + describe(token));
  }

  std::size_t state(const SourceLine& line, const Token& token, bool allow_star) const {
    return item(line, token, states_, "state", "", allow_star);
  }

  // The states a segment names: one state or '*'.
  IndexList states_of(const SourceLine& line, const std::vector<Token>& segment, std::size_t colon_column,
                      const std::string& role) const {
    if (segment.empty()) fail(line.number, colon_column, "expected the " + role + " (a state name, an index or '*')");
    if (segment.size() > 1) {
      fail(line, segment[1], "expected one " + role + " (a state name, an index or '*'), found " + describe(segment[1]) +
                                 " after it");
    }
    const std::size_t s = state(line, segment[0], true);
    if (s != std::string_view::npos) return {s};
    IndexList all(states_.size());
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
    return all;
  }

  // The joint indices a segment names: '*', a joint index, or one item per agent (each
  // an index, a name or '*').
  IndexList joint_of(const SourceLine& line, const std::vector<Token>& segment, std::size_t colon_column,
                     const JointSpace& space, const std::vector<std::vector<std::string>>& names,
                     const std::string& noun) const {
    const std::size_t n = space.num_components();
    const std::string form = "'*', a joint " + noun + " index, or " + std::to_string(n) + " individual " + noun +
                             "s (one per agent)";
    if (segment.empty()) fail(line.number, colon_column, "expected a joint " + noun + ": " + form);
    if (segment.size() == 1 && n != 1) {
      const Token& token = segment[0];
      if (token.kind == Token::Kind::star) return all(space.size());
      if (token.kind == Token::Kind::number) {
        if (!token.is_index) fail(line, token, "expected a joint " + noun + " index, found " + describe(token));
        if (token.value >= static_cast<double>(space.size())) {
          fail(line, token, "joint " + noun + " index " + std::string(token.text) + " is out of range (" +
                                std::to_string(space.size()) + " joint " + noun + "s: 0.." +
                                std::to_string(space.size() - 1) + ")");
        }
        return {static_cast<std::size_t>(token.value)};
      }
      fail(line, token, "expected a joint " + noun + ": " + form + "; found only " + describe(token));
    }
    if (segment.size() != n) {
      const Token& at = segment.size() > n ? segment[n] : segment.back();
      fail(line, at, "expected a joint " + noun + ": " + form + "; found " + std::to_string(segment.size()) + " items");
    }
    std::vector<std::size_t> chosen(n);
    for (std::size_t i = 0; i < n; ++i) {
      chosen[i] = item(line, segment[i], names[i], noun, " of agent " + std::to_string(i), true);
    }
    IndexList result;
    for (std::size_t joint = 0; joint < space.size(); ++joint) {
      bool match = true;
      for (std::size_t i = 0; i < n && match; ++i) {
        match = chosen[i] == std::string_view::npos || static_cast<std::size_t>(space.component(joint, i)) == chosen[i];
      }
      if (match) result.push_back(joint);
    }
    return result;
  }

  static IndexList all(std::size_t count) {
    IndexList list(count);
    for (std::size_t k = 0; k < count; ++k) list[k] = k;
    return list;
  }

  // ------------------------------------------------------------------ numbers
  double number(const SourceLine& line, const Token& token, const std::string& what) const {
    if (token.kind != Token::Kind::number) fail(line, token, "expected " + what + ", found " + describe(token));
    return token.value;
  }

  double probability(const SourceLine& line, const Token& token) const {
    const double p = number(line, token, "a probability");
    if (p < 0.0 || p > 1.0) fail(line, token, "probability " + std::string(token.text) + " is outside [0, 1]");
    return p;
  }

  Eigen::VectorXd probability_row(const SourceLine& line, std::size_t count, const std::string& what) const {
    return row(line, count, what, true);
  }

  Eigen::VectorXd row(const SourceLine& line, std::size_t count, const std::string& what, bool probabilities) const {
    const std::vector<Token>& t = line.tokens;
    Eigen::VectorXd values(static_cast<Eigen::Index>(count));
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (k >= count) {
        fail(line, t[k], "expected " + std::to_string(count) + (probabilities ? " probabilities" : " numbers") +
                             " for " + what + ", found " + std::to_string(t.size()));
      }
      values(static_cast<Eigen::Index>(k)) =
          probabilities ? probability(line, t[k]) : number(line, t[k], "a number (a reward)");
    }
    if (t.size() < count) {
      fail_at_end(line, "expected " + std::to_string(count) + (probabilities ? " probabilities" : " numbers") + " for " +
                            what + ", found " + std::to_string(t.size()));
    }
    return values;
  }

  // The next line, which must hold a row (of `count` numbers, or 'uniform' when allowed).
  const SourceLine& row_line(const SourceLine& spec, std::size_t count, const std::string& what) {
    const SourceLine* line = take();
    if (!line) {
      fail_eof("a row of " + std::to_string(count) + " numbers for " + what + " (the line after line " +
               std::to_string(spec.number) + ")");
    }
    return *line;
  }

  // ------------------------------------------------------------------ body
  void read_body() {
    while (const SourceLine* taken = take()) {
      const SourceLine line = *taken;
      const Token& head = line.tokens[0];
      const bool known = head.kind == Token::Kind::identifier && (head.text == "T" || head.text == "O" || head.text == "R");
      if (!known) fail(line, head, "expected a 'T:', 'O:' or 'R:' line, found " + describe(head));
      if (line.tokens.size() < 2 || line.tokens[1].kind != Token::Kind::colon) {
        if (line.tokens.size() < 2) fail_at_end(line, "expected ':' after " + quoted(head.text));
        fail(line, line.tokens[1], "expected ':' after " + quoted(head.text) + ", found " + describe(line.tokens[1]));
      }
      // The segments between colons, and where each colon is (for errors about empty segments).
      std::vector<std::vector<Token>> segments(1);
      std::vector<std::size_t> colon_columns{line.tokens[1].column};
      for (std::size_t k = 2; k < line.tokens.size(); ++k) {
        if (line.tokens[k].kind == Token::Kind::colon) {
          segments.emplace_back();
          colon_columns.push_back(line.tokens[k].column);
        } else {
          segments.back().push_back(line.tokens[k]);
        }
      }
      if (head.text == "T") {
        transition_line(line, segments, colon_columns);
      } else if (head.text == "O") {
        observation_line(line, segments, colon_columns);
      } else {
        reward_line(line, segments, colon_columns);
      }
    }
  }

  IndexList actions_of(const SourceLine& line, const std::vector<Token>& segment, std::size_t colon) const {
    return joint_of(line, segment, colon, joint_actions_, actions_, "action");
  }
  IndexList observations_of(const SourceLine& line, const std::vector<Token>& segment, std::size_t colon) const {
    return joint_of(line, segment, colon, joint_observations_, observations_, "observation");
  }

  // Columns for messages: where segment k starts (just after its colon).
  static std::size_t after(const std::vector<std::size_t>& colons, std::size_t k) { return colons[k] + 1; }

  void transition_line(const SourceLine& line, const std::vector<std::vector<Token>>& seg,
                       const std::vector<std::size_t>& colons) {
    const std::string forms =
        "'T: <joint action> : <state> : <next state> : <probability>', 'T: <joint action> : <state> :' and a row, or "
        "'T: <joint action> :' and a matrix";
    const std::size_t ns = states_.size();
    // segment 0 is the joint action; its colon ends it (or the line does, in the matrix form).
    if (seg.size() == 1 || (seg.size() == 2 && seg[1].empty())) {  // matrix
      const IndexList actions = actions_of(line, seg[0], seg.size() == 2 ? colons[1] : line.end_column());
      const std::string what = "T of joint action " + quoted(joint_text(seg[0]));
      const SourceLine& first = row_line(line, ns, what);
      if (is_keyword(first.tokens[0], "uniform") || is_keyword(first.tokens[0], "identity")) {
        expect_alone(first, quoted(first.tokens[0].text));
        const bool uniform = first.tokens[0].text == "uniform";
        for (std::size_t a : actions) {
          if (uniform) {
            transitions_[a].setConstant(1.0 / static_cast<double>(ns));
          } else {
            transitions_[a].setIdentity();
          }
          mark_rows(transition_line_, a, line.number);
        }
        return;
      }
      Eigen::MatrixXd m(static_cast<Eigen::Index>(ns), static_cast<Eigen::Index>(ns));
      for (std::size_t s = 0; s < ns; ++s) {
        const SourceLine& r = s == 0 ? first : row_line(line, ns, what + ", row " + std::to_string(s + 1));
        m.row(static_cast<Eigen::Index>(s)) =
            probability_row(r, ns, "row " + std::to_string(s + 1) + " of " + std::to_string(ns) + " of " + what +
                                       " (one probability per next state)")
                .transpose();
      }
      for (std::size_t a : actions) {
        transitions_[a] = m;
        mark_rows(transition_line_, a, line.number);
      }
      return;
    }
    const IndexList actions = actions_of(line, seg[0], colons[1]);
    if (seg.size() == 3 && seg[2].empty()) {  // row
      const IndexList from = states_of(line, seg[1], colons[2], "state");
      const std::string what = "T of joint action " + quoted(joint_text(seg[0])) + " from state " + quoted(joint_text(seg[1]));
      const SourceLine& r = row_line(line, ns, what);
      Eigen::VectorXd values;
      if (is_keyword(r.tokens[0], "uniform")) {
        expect_alone(r, "'uniform'");
        values = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(ns), 1.0 / static_cast<double>(ns));
      } else {
        values = probability_row(r, ns, what + " (one probability per next state)");
      }
      for (std::size_t a : actions) {
        for (std::size_t s : from) {
          transitions_[a].row(static_cast<Eigen::Index>(s)) = values.transpose();
          transition_line_[a * ns + s] = line.number;
        }
      }
      return;
    }
    if (seg.size() == 4) {  // one entry
      const IndexList from = states_of(line, seg[1], colons[2], "state");
      const IndexList to = states_of(line, seg[2], colons[3], "next state");
      const double p = single_value(line, seg[3], colons[3], true);
      for (std::size_t a : actions) {
        for (std::size_t s : from) {
          for (std::size_t n : to) transitions_[a](static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(n)) = p;
          transition_line_[a * ns + s] = line.number;
        }
      }
      return;
    }
    bad_form(line, seg, colons, forms, 3, 2);
  }

  void observation_line(const SourceLine& line, const std::vector<std::vector<Token>>& seg,
                        const std::vector<std::size_t>& colons) {
    const std::string forms =
        "'O: <joint action> : <next state> : <joint observation> : <probability>', 'O: <joint action> : <next state> :' "
        "and a row, or 'O: <joint action> :' and a matrix";
    const std::size_t ns = states_.size();
    const std::size_t njo = joint_observations_.size();
    if (seg.size() == 1 || (seg.size() == 2 && seg[1].empty())) {  // matrix
      const IndexList actions = actions_of(line, seg[0], seg.size() == 2 ? colons[1] : line.end_column());
      const std::string what = "O of joint action " + quoted(joint_text(seg[0]));
      const SourceLine& first = row_line(line, njo, what);
      if (is_keyword(first.tokens[0], "uniform")) {
        expect_alone(first, "'uniform'");
        for (std::size_t a : actions) {
          observations_p_[a].setConstant(1.0 / static_cast<double>(njo));
          mark_rows(observation_line_, a, line.number);
        }
        return;
      }
      if (is_keyword(first.tokens[0], "identity")) {
        fail(first, first.tokens[0], "'identity' is only defined for T (an |S| x |S| matrix); O takes 'uniform' or a matrix");
      }
      Eigen::MatrixXd m(static_cast<Eigen::Index>(ns), static_cast<Eigen::Index>(njo));
      for (std::size_t s = 0; s < ns; ++s) {
        const SourceLine& r = s == 0 ? first : row_line(line, njo, what + ", row " + std::to_string(s + 1));
        m.row(static_cast<Eigen::Index>(s)) =
            probability_row(r, njo, "row " + std::to_string(s + 1) + " of " + std::to_string(ns) + " of " + what +
                                        " (one probability per joint observation)")
                .transpose();
      }
      for (std::size_t a : actions) {
        observations_p_[a] = m;
        mark_rows(observation_line_, a, line.number);
      }
      return;
    }
    const IndexList actions = actions_of(line, seg[0], colons[1]);
    if (seg.size() == 3 && seg[2].empty()) {  // row
      const IndexList to = states_of(line, seg[1], colons[2], "next state");
      const std::string what =
          "O of joint action " + quoted(joint_text(seg[0])) + " in next state " + quoted(joint_text(seg[1]));
      const SourceLine& r = row_line(line, njo, what);
      Eigen::VectorXd values;
      if (is_keyword(r.tokens[0], "uniform")) {
        expect_alone(r, "'uniform'");
        values = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(njo), 1.0 / static_cast<double>(njo));
      } else {
        values = probability_row(r, njo, what + " (one probability per joint observation)");
      }
      for (std::size_t a : actions) {
        for (std::size_t n : to) {
          observations_p_[a].row(static_cast<Eigen::Index>(n)) = values.transpose();
          observation_line_[a * ns + n] = line.number;
        }
      }
      return;
    }
    if (seg.size() == 4) {  // one entry
      const IndexList to = states_of(line, seg[1], colons[2], "next state");
      const IndexList obs = observations_of(line, seg[2], colons[3]);
      const double p = single_value(line, seg[3], colons[3], true);
      for (std::size_t a : actions) {
        for (std::size_t n : to) {
          for (std::size_t o : obs) observations_p_[a](static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(o)) = p;
          observation_line_[a * ns + n] = line.number;
        }
      }
      return;
    }
    bad_form(line, seg, colons, forms, 3, 2);
  }

  void reward_line(const SourceLine& line, const std::vector<std::vector<Token>>& seg,
                   const std::vector<std::size_t>& colons) {
    const std::string forms =
        "'R: <joint action> : <state> : <next state> : <joint observation> : <reward>', "
        "'R: <joint action> : <state> : <next state> :' and a row, or 'R: <joint action> : <state> :' and a matrix";
    const std::size_t ns = states_.size();
    const std::size_t njo = joint_observations_.size();
    constexpr std::size_t any = RewardTable::any;
    if (seg.size() < 3 || seg.size() > 5 || (seg.size() < 5 && !seg.back().empty())) bad_form(line, seg, colons, forms, 4, 3);
    const IndexList actions = actions_of(line, seg[0], colons[1]);
    const IndexList from = states_of(line, seg[1], colons[2], "state");
    if (seg.size() == 3) {  // matrix: one row per next state, one column per joint observation
      const std::string what = "R of joint action " + quoted(joint_text(seg[0])) + " from state " + quoted(joint_text(seg[1]));
      Eigen::MatrixXd m(static_cast<Eigen::Index>(ns), static_cast<Eigen::Index>(njo));
      for (std::size_t n = 0; n < ns; ++n) {
        const SourceLine& r = row_line(line, njo, what + ", row " + std::to_string(n + 1));
        m.row(static_cast<Eigen::Index>(n)) =
            row(r, njo,
                "row " + std::to_string(n + 1) + " of " + std::to_string(ns) + " of " + what +
                    " (one reward per joint observation; rows are next states)",
                false)
                .transpose();
      }
      const bool constant = (m.array() == m(0, 0)).all();
      for (std::size_t a : actions) {
        for (std::size_t s : from) {
          if (constant) {
            set_reward(line, s, a, any, any, m(0, 0));
            continue;
          }
          for (std::size_t n = 0; n < ns; ++n) {
            const Eigen::RowVectorXd r = m.row(static_cast<Eigen::Index>(n));
            if ((r.array() == r(0)).all()) {
              set_reward(line, s, a, n, any, r(0));
            } else {
              for (std::size_t o = 0; o < njo; ++o) set_reward(line, s, a, n, o, r(static_cast<Eigen::Index>(o)));
            }
          }
        }
      }
      return;
    }
    const bool any_next = !seg[2].empty() && seg[2][0].kind == Token::Kind::star && seg[2].size() == 1;
    const IndexList to = states_of(line, seg[2], colons[3], "next state");
    if (seg.size() == 4) {  // row: one reward per joint observation
      const std::string what = "R of joint action " + quoted(joint_text(seg[0])) + ", state " + quoted(joint_text(seg[1])) +
                               ", next state " + quoted(joint_text(seg[2]));
      const SourceLine& r = row_line(line, njo, what);
      const Eigen::VectorXd values = row(r, njo, what + " (one reward per joint observation)", false);
      const bool constant = (values.array() == values(0)).all();
      for (std::size_t a : actions) {
        for (std::size_t s : from) {
          if (constant) {
            if (any_next) {
              set_reward(line, s, a, any, any, values(0));
            } else {
              for (std::size_t n : to) set_reward(line, s, a, n, any, values(0));
            }
            continue;
          }
          for (std::size_t n : to) {
            for (std::size_t o = 0; o < njo; ++o) set_reward(line, s, a, n, o, values(static_cast<Eigen::Index>(o)));
          }
        }
      }
      return;
    }
    // one entry
    const bool any_obs = seg[3].size() == 1 && seg[3][0].kind == Token::Kind::star;
    const IndexList obs = observations_of(line, seg[3], colons[4]);
    const double value = single_value(line, seg[4], colons[4], false);
    for (std::size_t a : actions) {
      for (std::size_t s : from) {
        if (any_next && any_obs) {
          set_reward(line, s, a, any, any, value);
        } else if (any_obs) {
          for (std::size_t n : to) set_reward(line, s, a, n, any, value);
        } else if (any_next) {
          for (std::size_t o : obs) set_reward(line, s, a, any, o, value);
        } else {
          for (std::size_t n : to) {
            for (std::size_t o : obs) set_reward(line, s, a, n, o, value);
          }
        }
      }
    }
  }

  void set_reward(const SourceLine& line, std::size_t s, std::size_t a, std::size_t next, std::size_t obs, double value) {
    rewards_->set(s, a, next, obs, value);
    if (rewards_->detail_entries() > options_.max_entries) {
      fail(line.number, 1, "the rewards that depend on the next state or observation need more than " +
                               std::to_string(options_.max_entries) + " entries (ParseOptions::max_entries)");
    }
  }

  double single_value(const SourceLine& line, const std::vector<Token>& segment, std::size_t colon, bool is_probability) const {
    const std::string what = is_probability ? "a probability" : "a reward";
    if (segment.empty()) fail(line.number, colon + 1, "expected " + what + " after ':'");
    if (segment.size() > 1) fail(line, segment[1], "expected one number (" + what + "), found " + describe(segment[1]) + " after it");
    return is_probability ? probability(line, segment[0]) : number(line, segment[0], what);
  }

  // `row_parts` and `matrix_parts`: how many parts (between colons) the line of the row and of
  // the matrix form has, to recognise numbers written on that line instead of the next.
  [[noreturn]] void bad_form(const SourceLine& line, const std::vector<std::vector<Token>>& seg,
                             const std::vector<std::size_t>& colons, const std::string& forms, std::size_t row_parts,
                             std::size_t matrix_parts) const {
    const bool numbers_after_last_colon =
        !seg.back().empty() && std::all_of(seg.back().begin(), seg.back().end(),
                                           [](const Token& t) { return t.kind == Token::Kind::number; });
    if (numbers_after_last_colon && (seg.size() == row_parts || seg.size() == matrix_parts)) {
      fail(line, seg.back().front(),
           "numbers after this ':' do not fit any form: a row or matrix goes on the lines after the line that ends "
           "with ':'; expected one of " + forms);
    }
    fail(line.number, colons.back(), "this line has " + std::to_string(colons.size()) + " ':'; expected one of " + forms);
  }

  static std::string joint_text(const std::vector<Token>& segment) {
    std::string text;
    for (const Token& t : segment) {
      if (!text.empty()) text += ' ';
      text += t.text;
    }
    return text;
  }

  void mark_rows(std::vector<std::size_t>& lines, std::size_t action, std::size_t line_number) const {
    for (std::size_t s = 0; s < states_.size(); ++s) lines[action * states_.size() + s] = line_number;
  }

  // ------------------------------------------------------------------ the model
  DecPomdp finish() {
    const std::size_t ns = states_.size();
    const double tol = options_.tolerance;
    const auto sum_error = [&](double sum) {
      return "sums to " + format_number(sum) + ", expected 1 (within " + format_number(tol) + ")";
    };
    check_start();
    for (std::size_t a = 0; a < joint_actions_.size(); ++a) {
      for (std::size_t s = 0; s < ns; ++s) {
        const auto row = static_cast<Eigen::Index>(s);
        const double t_sum = transitions_[a].row(row).sum();
        if (std::abs(t_sum - 1.0) > tol) {
          row_error("T(. | state " + quoted(state_text(s)) + ", joint action " + quoted(action_text(a)) + ") " +
                        sum_error(t_sum),
                    transition_line_[a * ns + s], "T");
        }
      }
    }
    for (std::size_t a = 0; a < joint_actions_.size(); ++a) {
      for (std::size_t s = 0; s < ns; ++s) {
        const auto row = static_cast<Eigen::Index>(s);
        const double o_sum = observations_p_[a].row(row).sum();
        if (std::abs(o_sum - 1.0) > tol) {
          row_error("O(. | joint action " + quoted(action_text(a)) + ", next state " + quoted(state_text(s)) + ") " +
                        sum_error(o_sum),
                    observation_line_[a * ns + s], "O");
        }
      }
    }
    DecPomdpData data;
    data.agents = agents_;
    data.states = states_;
    data.actions = actions_;
    data.observations = observations_;
    data.discount = discount_;
    data.values = values_;
    data.initial_belief = belief_;
    data.rewards = rewards_->expected(transitions_, observations_p_);
    if (values_ == ValueKind::cost) data.rewards = -data.rewards;
    data.transitions = std::move(transitions_);
    data.observation_probabilities = std::move(observations_p_);
    try {
      return DecPomdp(data, tol);
    } catch (const ModelError& e) {  // checked above already; this is a last line of defence
      fail(last_line_, last_column_, e.what());
    }
  }

  void check_start() const {
    const double sum = belief_.sum();
    if (std::abs(sum - 1.0) > options_.tolerance) {
      fail(start_line_, 1, "the start distribution sums to " + format_number(sum) + ", expected 1 (within " +
                               format_number(options_.tolerance) + ")");
    }
  }

  [[noreturn]] void row_error(const std::string& message, std::size_t line, const std::string& letter) const {
    if (line == 0) {
      fail(last_line_, last_column_, message + ": no '" + letter + ":' line sets this row");
    }
    fail(line, 1, message + " (this row was last set here)");
  }

  [[nodiscard]] std::string state_text(std::size_t s) const { return label(states_, s); }
  [[nodiscard]] std::string action_text(std::size_t a) const {
    std::string text;
    for (std::size_t i = 0; i < joint_actions_.num_components(); ++i) {
      if (i > 0) text += ' ';
      text += label(actions_[i], static_cast<std::size_t>(joint_actions_.component(a, i)));
    }
    return text;
  }

  std::string_view source_;
  ParseOptions options_;
  std::vector<std::string_view> lines_;
  std::size_t next_ = 0;
  SourceLine pending_;
  bool has_pending_ = false;
  SourceLine current_;
  SourceLine header_line_;
  std::size_t last_line_ = 1;
  std::size_t last_column_ = 1;

  std::vector<std::string> agents_;
  std::vector<std::string> states_;
  std::vector<std::vector<std::string>> actions_;
  std::vector<std::vector<std::string>> observations_;
  double discount_ = 1.0;
  ValueKind values_ = ValueKind::reward;
  Eigen::VectorXd belief_;
  std::size_t start_line_ = 0;
  JointSpace joint_actions_;
  JointSpace joint_observations_;
  std::vector<Eigen::MatrixXd> transitions_;
  std::vector<Eigen::MatrixXd> observations_p_;
  std::vector<std::size_t> transition_line_;
  std::vector<std::size_t> observation_line_;
  std::optional<RewardTable> rewards_;
};

}  // namespace detail

/// @brief Reads a Dec-POMDP from `.dpomdp` text.
/// @param text The file's contents.
/// @param source The name to give in errors (usually the file name).
/// @param options Tolerance and size limits.
/// @return The validated model.
/// @throws ParseError naming the line and column of the first problem and what was expected.
[[nodiscard]] inline DecPomdp parse_dpomdp(std::string_view text, std::string_view source = "<text>",
                                           const ParseOptions& options = {}) {
  return detail::DpomdpParser(text, source, options).run();
}

/// @brief Reads only the header of `.dpomdp` text (agents, discount, values, states, start,
/// actions, observations), checking it as parse_dpomdp does, without reading T, O and R.
/// @param text The file's contents.
/// @param source The name to give in errors.
/// @param options Tolerance (of the start distribution) and size limits.
/// @return The header.
/// @throws ParseError for a malformed header.
[[nodiscard]] inline DpomdpHeader parse_dpomdp_header(std::string_view text, std::string_view source = "<text>",
                                                      const ParseOptions& options = {}) {
  return detail::DpomdpParser(text, source, options).run_header();
}

/// @brief Reads a Dec-POMDP from a `.dpomdp` file.
/// @param file The file.
/// @param options Tolerance and size limits.
/// @return The validated model.
/// @throws ParseError for a file that cannot be opened (line 0) or read.
[[nodiscard]] inline DecPomdp load_dpomdp(const std::filesystem::path& file, const ParseOptions& options = {}) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ParseError(file.string(), 0, 0, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParseError(file.string(), 0, 0, "cannot read the file");
  return parse_dpomdp(text.str(), file.string(), options);
}

}  // namespace decpomdp::model
