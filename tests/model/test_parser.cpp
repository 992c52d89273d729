#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/model/parser.hpp>

#include "helpers.hpp"

using decpomdp::model::DecPomdp;
using decpomdp::model::parse_dpomdp;
using decpomdp::model::ParseError;
using decpomdp::model::ValueKind;

namespace {

// Every form of the header and of T, O and R lines that example.dpomdp documents, with
// values chosen so that each line's effect can be checked by hand. Joint actions are
// (alice, bob) = alice * 3 + bob; joint observations (alice, bob) = alice * 2 + bob.
const char* const every_form = R"(# a comment line, then a blank line

agents: alice bob
discount: 0.95
values: cost
states: 3
start include: 0 2
actions:
go stay
3
observations:
2
ping pong
T: * :
uniform
T: go * :
identity
T: stay 1 : * :
0.2 0.3 0.5
T: 5 : 0 :
0 0 1
T: stay 0 : 2 : 1 : 0.5
T: stay 0 : 2 : 0 : 0.25
T: stay 0 : 2 : 2 : .25
T: go 2 :
0.1 0.9 0
0 1 0
0.5 0 5e-1
O: * :
uniform
O: go * : * :
0.1 0.2 0.3 0.4
O: stay 1 : 2 : 1 pong : 0.7
O: stay 1 : 2 : 1 ping : 0.1
O: stay 1 : 2 : 0 * : 0.1
O: stay 2 :
1 0 0 0
0 0 0 1
0.25 0.25 0.25 0.25
O: 3 : 1 :
0.4 0.3 0.2 0.1
O: 3 : 1 : 1 ping : 0.1   # a comment after the numbers
O: 3 : 1 : 1 pong : 0.2
R: * : * : * : * : 1
R: go 0 : 1 : * : * : 4
R: stay * : 0 : * : * : -2
R: stay 1 : 1 : 2 : * : 10
R: stay 2 : 1 : 1 :
1 2 3 4
R: go 2 : 2 :
0 0 0 0
5 5 5 5
1 2 3 4
R: stay 0 : 2 : 1 : * : 7
R: stay 0 : 2 : * : * : +3
)";

Eigen::RowVector3d row3(double a, double b, double c) { return {a, b, c}; }

ParseError error_of(const std::string& text) {
  try {
    (void)parse_dpomdp(text, "bad.dpomdp");
  } catch (const ParseError& e) {
    return e;
  }
  FAIL("expected a ParseError for:\n" << text);
  return ParseError("", 0, 0, "");
}

// A small valid model whose lines the malformed cases below replace.
std::vector<std::string> valid_lines() {
  return {"agents: 2",       "discount: 1", "values: reward", "states: a b",         "start:",
          "0.5 0.5",         "actions:",    "x y",            "2",                   "observations:",
          "2",               "u v",         "T: * :",         "identity",            "O: * :",
          "uniform",         "R: x 0 : a : * : * : 1"};
}

std::string join(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  return text;
}

std::string with_line(std::size_t line, const std::string& replacement) {
  std::vector<std::string> lines = valid_lines();
  lines.at(line - 1) = replacement;
  return join(lines);
}

std::string without_line(std::size_t line) {
  std::vector<std::string> lines = valid_lines();
  lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(line - 1));
  return join(lines);
}

std::string with_lines_after(std::size_t line, const std::vector<std::string>& extra) {
  std::vector<std::string> lines = valid_lines();
  lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(line), extra.begin(), extra.end());
  return join(lines);
}

}  // namespace

TEST_CASE("The parser reads every header form", "[model][parser]") {
  const DecPomdp m = parse_dpomdp(every_form, "forms");
  CHECK(m.agent_names() == std::vector<std::string>{"alice", "bob"});
  CHECK(m.discount() == 0.95);
  CHECK(m.values() == ValueKind::cost);
  CHECK(m.num_states() == 3);
  CHECK(m.state_names() == std::vector<std::string>(3, ""));
  CHECK(m.initial_belief().transpose() == row3(0.5, 0.0, 0.5));
  CHECK(m.action_names(0) == std::vector<std::string>{"go", "stay"});
  CHECK(m.num_actions(1) == 3);
  CHECK(m.num_observations(0) == 2);
  CHECK(m.observation_names(1) == std::vector<std::string>{"ping", "pong"});
  CHECK(m.num_joint_actions() == 6);
  CHECK(m.num_joint_observations() == 4);
}

TEST_CASE("The parser reads every T form, later lines overwriting earlier ones", "[model][parser]") {
  const DecPomdp m = parse_dpomdp(every_form, "forms");
  const auto t = [&](std::size_t a) { return Eigen::MatrixXd(m.transition(a)); };
  CHECK(t(0) == Eigen::Matrix3d::Identity());  // 'T: go * :' identity
  CHECK(t(1) == Eigen::Matrix3d::Identity());
  Eigen::Matrix3d matrix;  // 'T: go 2 :' with three rows (overwrites the identity)
  matrix << 0.1, 0.9, 0, 0, 1, 0, 0.5, 0, 0.5;
  CHECK(t(2) == matrix);
  const double third = 1.0 / 3.0;
  CHECK(t(3).row(0) == row3(third, third, third));  // uniform from 'T: * :'
  CHECK(t(3).row(2) == row3(0.25, 0.5, 0.25));      // three single entries
  for (int s = 0; s < 3; ++s) CHECK(t(4).row(s) == row3(0.2, 0.3, 0.5));  // row form with '*' state
  CHECK(t(5).row(0) == row3(0, 0, 1));  // 'T: 5 : 0 :' joint action by index
  CHECK(t(5).row(1) == row3(third, third, third));
}

TEST_CASE("The parser reads every O form", "[model][parser]") {
  const DecPomdp m = parse_dpomdp(every_form, "forms");
  const auto o = [&](std::size_t a) { return Eigen::MatrixXd(m.observation(a)); };
  const Eigen::RowVector4d ramp(0.1, 0.2, 0.3, 0.4);
  for (std::size_t a = 0; a < 3; ++a) {
    for (int s = 0; s < 3; ++s) CHECK(o(a).row(s) == ramp);  // 'O: go * : * :' row
  }
  CHECK(o(4).row(2) == Eigen::RowVector4d(0.1, 0.1, 0.1, 0.7));  // entries, '0 *' a partial wildcard
  CHECK(o(4).row(0) == Eigen::RowVector4d::Constant(0.25));      // uniform from 'O: * :'
  Eigen::Matrix<double, 3, 4> matrix;
  matrix << 1, 0, 0, 0, 0, 0, 0, 1, 0.25, 0.25, 0.25, 0.25;
  CHECK(o(5) == matrix);
  CHECK(o(3).row(1) == Eigen::RowVector4d(0.4, 0.3, 0.1, 0.2));  // a row, then two entries over it
}

TEST_CASE("The parser reads every R form into expected rewards, negating costs", "[model][parser]") {
  const DecPomdp m = parse_dpomdp(every_form, "forms");
  const auto r = [&](std::size_t s, std::size_t a) { return m.reward(s, a); };
  CHECK(r(0, 0) == -1.0);  // 'R: * : * : * : * : 1' as a cost
  CHECK(r(1, 0) == -4.0);  // 'R: go 0 : 1 : ...'
  CHECK(r(0, 3) == 2.0);   // 'R: stay * : 0 : ... : -2'
  CHECK(r(0, 5) == 2.0);
  // R(s, a, s'): from state 1 under (stay, 1), s' = 2 (prob 0.5) costs 10, the rest 1.
  CHECK(r(1, 4) == Approx(-(0.2 * 1 + 0.3 * 1 + 0.5 * 10)).epsilon(1e-12));
  // Row form R(s, a, s', o): from state 1 under (stay, 2), s' = 1 (prob 1/3) always gives
  // joint observation 3, which costs 4; the other next states cost 1.
  CHECK(r(1, 5) == Approx(-(1.0 / 3 + 4.0 / 3 + 1.0 / 3)).epsilon(1e-12));
  // Matrix form: from state 2 under (go, 2): s' = 0 (prob 0.5) costs 0, s' = 2 (prob 0.5)
  // costs 1..4 by joint observation, observed with 0.1..0.4.
  CHECK(r(2, 2) == Approx(-0.5 * (0.1 * 1 + 0.2 * 2 + 0.3 * 3 + 0.4 * 4)).epsilon(1e-12));
  // A later line for all next states replaces an earlier one for a single next state.
  CHECK(r(2, 3) == -3.0);
}

TEST_CASE("The parser reads every start form", "[model][parser]") {
  const auto start = [](const std::string& lines) {
    std::vector<std::string> text = valid_lines();
    text[3] = "states: a b c";
    text.erase(text.begin() + 4, text.begin() + 6);
    text.insert(text.begin() + 4, lines);
    return parse_dpomdp(join(text), "start").initial_belief();
  };
  const double third = 1.0 / 3.0;
  CHECK(start("start:\nuniform").transpose() == row3(third, third, third));
  CHECK(start("start: uniform").transpose() == row3(third, third, third));
  CHECK(start("start:\n0.2 0.3 0.5").transpose() == row3(0.2, 0.3, 0.5));
  CHECK(start("start: 0.2 0.3 0.5").transpose() == row3(0.2, 0.3, 0.5));
  CHECK(start("start: b").transpose() == row3(0, 1, 0));
  CHECK(start("start: 2").transpose() == row3(0, 0, 1));
  CHECK(start("start include: a 2").transpose() == row3(0.5, 0, 0.5));
  CHECK(start("start exclude: b").transpose() == row3(0.5, 0, 0.5));
  CHECK(start("start exclude: 0").transpose() == row3(0, 0.5, 0.5));
}

TEST_CASE("The parser reads agent lists, names on the keyword line and matrices without a colon", "[model][parser]") {
  std::vector<std::string> lines = valid_lines();
  lines[0] = "agents: first second";
  lines[6] = "actions: x y";  // the first agent's list on the keyword line, the second's below
  lines.erase(lines.begin() + 7);
  lines[11] = "T: *";  // the matrix form as example.dpomdp writes it, without the last ':'
  const DecPomdp m = parse_dpomdp(join(lines), "lists");
  CHECK(m.agent_names() == std::vector<std::string>{"first", "second"});
  CHECK(m.action_names(0) == std::vector<std::string>{"x", "y"});
  CHECK(m.num_actions(1) == 2);
  CHECK(Eigen::MatrixXd(m.transition(3)) == Eigen::Matrix2d::Identity());
  // Windows line ends are fine too.
  std::string crlf;
  for (const std::string& l : valid_lines()) crlf += l + "\r\n";
  CHECK(parse_dpomdp(crlf, "crlf").num_states() == 2);
}

TEST_CASE("A missing or misplaced header entry names the line and what was expected", "[model][parser]") {
  ParseError e = error_of(without_line(3));  // no 'values:'
  CHECK(e.line() == 3);
  CHECK(e.column() == 1);
  CHECK_THAT(e.message(), Catch::Contains("expected 'values:', found 'states'") && Catch::Contains("in this order"));
  e = error_of(join({"discount: 1"}));
  CHECK(e.line() == 1);
  CHECK_THAT(e.message(), Catch::Contains("expected 'agents:'"));
  e = error_of("");
  CHECK_THAT(e.message(), Catch::Contains("unexpected end of file: expected 'agents:'"));
  e = error_of(with_line(2, "discount 1"));
  CHECK(e.line() == 2);
  CHECK(e.column() == 10);
  CHECK_THAT(e.message(), Catch::Contains("expected ':' after 'discount'"));
  e = error_of(with_line(3, "values: profit"));
  CHECK(e.column() == 9);
  CHECK_THAT(e.message(), Catch::Contains("expected 'reward' or 'cost', found 'profit'"));
  e = error_of(with_line(2, "discount: 1.5"));
  CHECK_THAT(e.message(), Catch::Contains("the discount factor must be in [0, 1]"));
  e = error_of(with_line(1, "agents: 0"));
  CHECK_THAT(e.message(), Catch::Contains("expected a positive whole number of agents"));
  e = error_of(with_line(4, "states: a 3"));
  CHECK(e.column() == 11);
  CHECK_THAT(e.message(), Catch::Contains("expected a state name, found '3'"));
}

TEST_CASE("Agent lists of the wrong length are reported", "[model][parser]") {
  ParseError e = error_of(without_line(9));  // one action line for two agents
  CHECK(e.line() == 9);
  CHECK_THAT(e.message(), Catch::Contains("expected the actions of agent 1 (one line per agent") &&
                              Catch::Contains("found 'observations'"));
  e = error_of(with_lines_after(9, {"3"}));  // three action lines for two agents
  CHECK(e.line() == 10);
  CHECK_THAT(e.message(), Catch::Contains("expected 'observations:', found '3'"));
}

TEST_CASE("Rows of the wrong length are reported with the count expected", "[model][parser]") {
  ParseError e = error_of(with_line(6, "0.5 0.25 0.25"));
  CHECK(e.line() == 6);
  CHECK(e.column() == 10);
  CHECK_THAT(e.message(), Catch::Contains("expected 2 probabilities for the start distribution") &&
                              Catch::Contains("found 3"));
  e = error_of(with_lines_after(17, {"T: x 0 : a :", "1"}));
  CHECK(e.line() == 19);
  CHECK(e.column() == 2);
  CHECK_THAT(e.message(), Catch::Contains("expected 2 probabilities") && Catch::Contains("found 1"));
  e = error_of(with_lines_after(17, {"O: y 1 :", "0.25 0.25 0.25 0.25", "0.25 0.25 0.25"}));
  CHECK(e.line() == 20);
  CHECK_THAT(e.message(), Catch::Contains("row 2 of 2") && Catch::Contains("expected 4 probabilities"));
  e = error_of(with_lines_after(17, {"R: x 0 : a : b :", "1 2 3 4 5"}));
  CHECK(e.line() == 19);
  CHECK(e.column() == 9);
  CHECK_THAT(e.message(), Catch::Contains("expected 4 numbers"));
  // The row is missing: the next line is another entry.
  e = error_of(with_lines_after(17, {"T: x 0 : a :", "T: * :", "identity"}));
  CHECK(e.line() == 19);
  CHECK_THAT(e.message(), Catch::Contains("expected a probability, found 'T'"));
  // Numbers where the line should end with ':'.
  e = error_of(with_lines_after(17, {"T: x 0 : a : 0.5 0.5"}));
  CHECK(e.line() == 18);
  CHECK(e.column() == 14);
  CHECK_THAT(e.message(), Catch::Contains("a row or matrix goes on the lines after"));
}

TEST_CASE("Probability rows that do not sum to 1 name the joint action, state and line", "[model][parser]") {
  ParseError e = error_of(with_lines_after(17, {"T: y 1 : b : a : 0.5"}));
  CHECK(e.line() == 18);
  CHECK_THAT(e.message(), Catch::Contains("T(. | state 'b', joint action 'y 1') sums to 1.5, expected 1") &&
                              Catch::Contains("last set here"));
  e = error_of(with_lines_after(17, {"O: x 1 : a :", "0.5 0.5 0.5 0"}));
  CHECK(e.line() == 18);
  CHECK_THAT(e.message(), Catch::Contains("O(. | joint action 'x 1', next state 'a') sums to 1.5"));
  e = error_of(with_line(6, "0.5 0.6"));
  CHECK(e.line() == 6);
  CHECK_THAT(e.message(), Catch::Contains("the start distribution sums to 1.1"));
  // A row no line sets sums to 0.
  std::vector<std::string> lines = valid_lines();
  lines[12] = "T: x * :";
  e = error_of(join(lines));
  CHECK_THAT(e.message(), Catch::Contains("joint action 'y 0') sums to 0") && Catch::Contains("no 'T:' line sets this row"));
  e = error_of(with_lines_after(17, {"T: x 0 : a : b : 1.5"}));
  CHECK(e.column() == 18);
  CHECK_THAT(e.message(), Catch::Contains("probability 1.5 is outside [0, 1]"));
  e = error_of(with_lines_after(17, {"O: x 0 : a :", "-0.25 0.5 0.5 0.25"}));
  CHECK(e.column() == 1);
  CHECK_THAT(e.message(), Catch::Contains("probability -0.25 is outside [0, 1]"));
}

TEST_CASE("Unknown names and indices out of range are reported with the choices", "[model][parser]") {
  ParseError e = error_of(with_lines_after(17, {"R: x 0 : c : * : * : 1"}));
  CHECK(e.line() == 18);
  CHECK(e.column() == 10);
  CHECK_THAT(e.message(), Catch::Contains("unknown state 'c' (expected one of a b, or an index)"));
  e = error_of(with_lines_after(17, {"R: z 0 : a : * : * : 1"}));
  CHECK(e.column() == 4);
  CHECK_THAT(e.message(), Catch::Contains("unknown action 'z' of agent 0"));
  e = error_of(with_lines_after(17, {"O: x 0 : a : 0 w : 0.5"}));
  CHECK(e.column() == 16);
  CHECK_THAT(e.message(), Catch::Contains("unknown observation 'w' of agent 1"));
  e = error_of(with_lines_after(17, {"T: x 2 : a : a : 1"}));
  CHECK(e.column() == 6);
  CHECK_THAT(e.message(), Catch::Contains("action index 2 of agent 1 is out of range (2 actions: 0..1)"));
  e = error_of(with_lines_after(17, {"T: 4 : a : a : 1"}));
  CHECK_THAT(e.message(), Catch::Contains("joint action index 4 is out of range (4 joint actions: 0..3)"));
  e = error_of(with_lines_after(17, {"T: x : a : a : 1"}));
  CHECK_THAT(e.message(), Catch::Contains("expected a joint action: '*', a joint action index, or 2 individual actions"));
  e = error_of(with_lines_after(17, {"T: x 0 1 : a : a : 1"}));
  CHECK(e.column() == 8);
  CHECK_THAT(e.message(), Catch::Contains("found 3 items"));
  e = error_of(with_lines_after(17, {"T: x 0 : 5 : a : 1"}));
  CHECK_THAT(e.message(), Catch::Contains("state index 5 is out of range (2 states: 0..1)"));
  e = error_of(with_line(5, "start: c"));
  CHECK_THAT(e.message(), Catch::Contains("unknown state 'c'"));
}

TEST_CASE("Bad numbers, characters and names are reported where they are", "[model][parser]") {
  ParseError e = error_of(with_line(6, "0.5 0.5x"));
  CHECK(e.line() == 6);
  CHECK(e.column() == 5);
  CHECK_THAT(e.message(), Catch::Contains("bad number '0.5x'"));
  e = error_of(with_line(6, "0.5 1.2.3"));
  CHECK_THAT(e.message(), Catch::Contains("bad number '1.2.3'"));
  e = error_of(with_line(6, "0.5 ."));
  CHECK_THAT(e.message(), Catch::Contains("bad number '.'"));
  e = error_of(with_line(6, "0.5 $0.5"));
  CHECK(e.column() == 5);
  CHECK_THAT(e.message(), Catch::Contains("unexpected character '$'"));
  e = error_of(with_line(4, "states: a a"));
  CHECK(e.column() == 11);
  CHECK_THAT(e.message(), Catch::Contains("duplicate state name 'a'"));
  e = error_of(with_line(4, "states: a identity"));
  CHECK_THAT(e.message(), Catch::Contains("'identity' is a reserved word"));
  e = error_of(with_lines_after(17, {"R: x 0 : a : * : * : many"}));
  CHECK_THAT(e.message(), Catch::Contains("expected a reward, found 'many'"));
  e = error_of(with_lines_after(17, {"T: x 0 : 1.5 : a : 1"}));
  CHECK_THAT(e.message(), Catch::Contains("expected a state index, found '1.5'"));
}

TEST_CASE("Wrong line shapes are reported", "[model][parser]") {
  ParseError e = error_of(with_lines_after(17, {"Q: * : uniform"}));
  CHECK(e.line() == 18);
  CHECK_THAT(e.message(), Catch::Contains("expected a 'T:', 'O:' or 'R:' line, found 'Q'"));
  e = error_of(with_lines_after(17, {"T * :"}));
  CHECK(e.column() == 3);
  CHECK_THAT(e.message(), Catch::Contains("expected ':' after 'T'"));
  e = error_of(with_lines_after(17, {"T: x 0 : a : b : 0.5 : 0.5"}));
  CHECK_THAT(e.message(), Catch::Contains("this line has 5 ':'"));
  e = error_of(with_lines_after(17, {"T: x 0 : a : b :"}));
  CHECK_THAT(e.message(), Catch::Contains("expected a probability after ':'"));
  e = error_of(with_lines_after(17, {"O: * :", "identity"}));
  CHECK_THAT(e.message(), Catch::Contains("'identity' is only defined for T"));
  e = error_of(with_lines_after(17, {"T: * :", "uniform 1"}));
  CHECK_THAT(e.message(), Catch::Contains("expected nothing after 'uniform'"));
  e = error_of(with_lines_after(17, {"R: x 0 : a : * : * : 1 2"}));
  CHECK_THAT(e.message(), Catch::Contains("expected one number (a reward)"));
}

TEST_CASE("A truncated file is reported at its end with what was expected", "[model][parser]") {
  std::vector<std::string> lines = valid_lines();
  lines.resize(13);  // ends with 'T: * :'
  ParseError e = error_of(join(lines));
  CHECK(e.line() == 13);
  CHECK_THAT(e.message(), Catch::Contains("unexpected end of file: expected a row of 2 numbers for T of joint action '*'"));
  lines.resize(8);  // ends inside the action lists
  e = error_of(join(lines));
  CHECK_THAT(e.message(), Catch::Contains("unexpected end of file: expected the actions of agent 1"));
  e = error_of(join({"agents: 2", "discount: 1", "values: reward", "states: 2", "start:"}));
  CHECK_THAT(e.message(), Catch::Contains("unexpected end of file: expected the start distribution"));
  e = error_of(with_lines_after(17, {"O: x 1 :", "0.25 0.25 0.25 0.25"}));  // the matrix needs 2 rows
  CHECK_THAT(e.message(), Catch::Contains("unexpected end of file") && Catch::Contains("row 2"));
  // Nothing but the header: every row of T is missing.
  lines = valid_lines();
  lines.resize(12);
  e = error_of(join(lines));
  CHECK_THAT(e.message(), Catch::Contains("no 'T:' line sets this row"));
}

TEST_CASE("Models too large to hold are refused with an error", "[model][parser]") {
  std::vector<std::string> lines = valid_lines();
  lines[3] = "states: 100000";
  lines[4] = "start: 0";
  lines.erase(lines.begin() + 5);
  ParseError e = error_of(join(lines));
  CHECK_THAT(e.message(), Catch::Contains("too many states (100000)"));
  CHECK(e.line() == 4);
  // Each count is checked against what it implies before anything of that size is
  // allocated: a count of states, of agents (each needs two lines), of one agent's actions
  // (times the states squared), of observations (times the states and joint actions).
  CHECK_THAT(error_of(with_line(4, "states: 100000000")).message(), Catch::Contains("too many states (100000000)"));
  CHECK_THAT(error_of(with_line(1, "agents: 100000000")).message(),
             Catch::Contains("too many agents (100000000): the file has 17 lines"));
  CHECK_THAT(error_of(with_line(9, "40000000")).message(), Catch::Contains("too many actions of agent 1 (40000000)"));
  e = error_of(with_line(11, "20000000"));
  CHECK_THAT(e.message(), Catch::Contains("too many observations of agent 0 (20000000)"));
  CHECK(e.line() == 11);
  CHECK(e.column() == 1);
  CHECK_THAT(error_of(with_line(8, "10000000")).message(), Catch::Contains("too large to hold explicitly"));
  decpomdp::model::ParseOptions tight;
  tight.max_entries = 10;
  try {
    (void)parse_dpomdp(join(valid_lines()), "tight", tight);
    FAIL("expected a ParseError");
  } catch (const ParseError& error) {
    CHECK_THAT(error.message(), Catch::Contains("ParseOptions::max_entries"));
  }
}

TEST_CASE("The header can be read on its own", "[model][parser]") {
  const decpomdp::model::DpomdpHeader h = decpomdp::model::parse_dpomdp_header(every_form, "forms");
  CHECK(h.agents == std::vector<std::string>{"alice", "bob"});
  CHECK(h.states.size() == 3);
  CHECK(h.actions.size() == 2);
  CHECK(h.observations[1] == std::vector<std::string>{"ping", "pong"});
  CHECK(h.values == ValueKind::cost);
  // Errors after the header do not matter to it.
  CHECK_NOTHROW(decpomdp::model::parse_dpomdp_header(with_lines_after(17, {"T: nonsense"}), "header"));
}

TEST_CASE("load_dpomdp names the file, and reads the project's Dec-Tiger", "[model][parser]") {
  try {
    (void)decpomdp::model::load_dpomdp("/nonexistent/dir/tiger.dpomdp");
    FAIL("expected a ParseError");
  } catch (const ParseError& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("/nonexistent/dir/tiger.dpomdp:") && Catch::Contains("cannot open"));
  }
  const DecPomdp tiger = decpomdp::model::load_dpomdp(model_test::data_file("dectiger.dpomdp"));
  CHECK(tiger.num_states() == 2);
  CHECK(tiger.num_joint_actions() == 9);
  // Listening keeps the tiger in place; each agent hears it right with 0.85.
  CHECK(tiger.transition_probability(0, 0, 0) == 1.0);
  CHECK(tiger.observation_probability(0, 0, 0) == Approx(0.85 * 0.85));
  CHECK(tiger.observation_probability(0, 0, 1) == Approx(0.85 * 0.15));
  CHECK(tiger.observation_probability(0, 1, 3) == Approx(0.85 * 0.85));
  // Opening resets: the tiger is anywhere, observations are uninformative.
  CHECK(tiger.transition_probability(0, 4, 1) == 0.5);
  CHECK(tiger.observation_probability(4, 1, 2) == 0.25);
  // The six reward values of the definition.
  CHECK(tiger.reward(0, 0) == -2);     // both listen
  CHECK(tiger.reward(0, 4) == -50);    // both open left, tiger left
  CHECK(tiger.reward(1, 4) == 20);     // both open left, tiger right
  CHECK(tiger.reward(0, 5) == -100);   // one door each
  CHECK(tiger.reward(0, 1) == -101);   // listen, open the tiger's door
  CHECK(tiger.reward(1, 1) == 9);      // listen, open the treasure's door
}
