#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include <decpomdp/model/parser.hpp>
#include <decpomdp/model/writer.hpp>

#include "helpers.hpp"

using decpomdp::model::DecPomdp;

namespace {

void require_equal(const DecPomdp& a, const DecPomdp& b) {
  REQUIRE(a.num_agents() == b.num_agents());
  CHECK(a.agent_names() == b.agent_names());
  CHECK(a.state_names() == b.state_names());
  for (std::size_t i = 0; i < a.num_agents(); ++i) {
    CHECK(a.action_names(i) == b.action_names(i));
    CHECK(a.observation_names(i) == b.observation_names(i));
  }
  CHECK(a.discount() == b.discount());
  CHECK(a.values() == b.values());
  CHECK(a.initial_belief() == b.initial_belief());
  CHECK(a.reward() == b.reward());
  REQUIRE(a.num_joint_actions() == b.num_joint_actions());
  for (std::size_t ja = 0; ja < a.num_joint_actions(); ++ja) {
    CHECK(Eigen::MatrixXd(a.transition(ja)) == Eigen::MatrixXd(b.transition(ja)));
    CHECK(Eigen::MatrixXd(a.observation(ja)) == Eigen::MatrixXd(b.observation(ja)));
  }
}

}  // namespace

TEST_CASE("Writing then parsing gives the same Dec-Tiger", "[model][writer]") {
  const DecPomdp tiger = decpomdp::model::load_dpomdp(model_test::data_file("dectiger.dpomdp"));
  const std::string text = decpomdp::model::to_dpomdp(tiger, "Dec-Tiger\nrewritten");
  CHECK_THAT(text, Catch::StartsWith("# Dec-Tiger\n# rewritten\nagents: 2\n"));
  CHECK_THAT(text, Catch::Contains("actions:\nlisten open-left open-right\nlisten open-left open-right\n"));
  require_equal(tiger, decpomdp::model::parse_dpomdp(text, "rewritten"));
  // Writing is stable: the text of the re-read model is the same text.
  CHECK(decpomdp::model::to_dpomdp(decpomdp::model::parse_dpomdp(text, "again"), "Dec-Tiger\nrewritten") == text);
}

TEST_CASE("Random models with unnamed items and arbitrary doubles round-trip exactly", "[model][writer]") {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const DecPomdp m = model_test::random_model(seed, {4, {2, 3}, {3, 2}});
    const std::string text = decpomdp::model::to_dpomdp(m);
    CHECK_THAT(text, Catch::Contains("agents: 2\n") && Catch::Contains("states: 4\n"));
    require_equal(m, decpomdp::model::parse_dpomdp(text, "random"));
  }
}

TEST_CASE("A cost model is written as costs and read back as the same rewards", "[model][writer]") {
  const std::string source = R"(agents: 1
discount: 0.5
values: cost
states: s t
start: t
actions:
a b
observations:
1
T: * :
identity
O: * :
uniform
R: a : * : * : * : 2.5
R: b : t : s : * : 4
R: b : t : t : * : 1
)";
  const DecPomdp m = decpomdp::model::parse_dpomdp(source, "costs");
  CHECK(m.reward(0, 0) == -2.5);
  CHECK(m.reward(1, 1) == -1.0);  // from t, b stays in t (identity): cost 1
  CHECK(m.reward(0, 1) == 0.0);  // no line for b from s
  const std::string text = decpomdp::model::to_dpomdp(m);
  CHECK_THAT(text, Catch::Contains("values: cost\n") && Catch::Contains("R: a : s : * : * : 2.5\n"));
  require_equal(m, decpomdp::model::parse_dpomdp(text, "costs again"));
}

TEST_CASE("save_dpomdp writes a file that load_dpomdp reads", "[model][writer]") {
  const DecPomdp tiger = decpomdp::model::load_dpomdp(model_test::data_file("dectiger.dpomdp"));
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "decpomdp_writer_test.dpomdp";
  decpomdp::model::save_dpomdp(tiger, file);
  require_equal(tiger, decpomdp::model::load_dpomdp(file));
  std::filesystem::remove(file);
  CHECK_THROWS_WITH(decpomdp::model::save_dpomdp(tiger, "/nonexistent/dir/x.dpomdp"),
                    Catch::Contains("/nonexistent/dir/x.dpomdp: cannot create") && Catch::Contains("No such file"));
}
