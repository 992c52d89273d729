#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include <decpomdp/ppo/config.hpp>
#include <decpomdp/reflect.hpp>
#include <decpomdp/train/options.hpp>

namespace ppo = decpomdp::ppo;
namespace reflect = decpomdp::reflect;

namespace {
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("Config round-trips through JSON", "[ppo][config]") {
  ppo::Config c;
  c.batch_size = 777;
  c.hidden_sizes = {32, 16, 8};
  c.activation = decpomdp::nn::Activation::relu;
  c.share_parameters = false;
  c.gamma = 0.97;
  const nlohmann::json j = reflect::to_json(c);
  CHECK(j["batch_size"] == 777);
  CHECK(j["activation"] == "relu");
  CHECK(j["hidden_sizes"] == nlohmann::json::array({32, 16, 8}));
  ppo::Config back;
  reflect::from_json(j, back);
  CHECK(reflect::differences(back, c).empty());
  CHECK(reflect::differences(ppo::Config{}, c).size() == 5);
}

TEST_CASE("A partial JSON config keeps the other defaults and unknown fields are errors", "[ppo][config]") {
  ppo::Config c;
  reflect::from_json(nlohmann::json{{"epochs", 9}}, c, "my.json");
  CHECK(c.epochs == 9);
  CHECK(c.batch_size == ppo::Config{}.batch_size);
  CHECK_THROWS_WITH(reflect::from_json(nlohmann::json{{"epoch", 9}}, c, "my.json"),
                    Catch::Contains("my.json: unknown field 'epoch'") && Catch::Contains("epochs"));
  CHECK_THROWS_WITH(reflect::from_json(nlohmann::json{{"epochs", "nine"}}, c, "my.json"),
                    Catch::Contains("my.json: field 'epochs': expected an integer"));
  CHECK_THROWS_WITH(reflect::from_json(nlohmann::json{{"epochs", -1}}, c, "my.json"),
                    Catch::Contains("non-negative"));
  CHECK_THROWS_WITH(reflect::from_json(nlohmann::json{{"activation", "sigmoid"}}, c), Catch::Contains("activation"));
}

TEST_CASE("Fields are set from command-line text", "[ppo][config]") {
  ppo::Config c;
  reflect::set_field(c, "actor_learning_rate", "2.5e-4");
  reflect::set_field(c, "hidden_sizes", "128,64");
  reflect::set_field(c, "input_norm", "false");
  reflect::set_field(c, "activation", "relu");
  CHECK(c.actor_learning_rate == 2.5e-4);
  CHECK(c.hidden_sizes == std::vector<std::size_t>{128, 64});
  CHECK_FALSE(c.input_norm);
  CHECK(c.activation == decpomdp::nn::Activation::relu);
  CHECK(reflect::value_text(c.hidden_sizes) == "128,64");
  CHECK_THROWS_WITH(reflect::set_field(c, "epochs", "3x"), Catch::Contains("field 'epochs'") && Catch::Contains("'3x'"));
  CHECK_THROWS_WITH(reflect::set_field(c, "nope", "1"), Catch::Contains("unknown field 'nope'"));
  CHECK_THROWS_WITH(reflect::set_field(c, "share_parameters", "maybe"), Catch::Contains("true or false"));
}

TEST_CASE("A FIELD=VALUE setting sets its field or says which setting is wrong", "[ppo][config]") {
  ppo::Config c;
  reflect::apply_setting(c, "epochs=7");
  reflect::apply_setting(c, "hidden_sizes=32,16");
  CHECK(c.epochs == 7);
  CHECK(c.hidden_sizes == std::vector<std::size_t>{32, 16});
  CHECK_THROWS_WITH(reflect::apply_setting(c, "epochs"), "epochs: expected FIELD=VALUE");
  CHECK_THROWS_WITH(reflect::apply_setting(c, "nope=1"), Catch::StartsWith("nope=1: unknown field 'nope'"));
  CHECK_THROWS_WITH(reflect::apply_setting(c, "epochs=3x"), Catch::StartsWith("epochs=3x: ") && Catch::Contains("'3x'"));
  CHECK(c.epochs == 7);
}

TEST_CASE("The step sizes fall linearly to zero over learning_rate_decay_steps", "[ppo][config]") {
  ppo::Config c;
  CHECK(ppo::learning_rate_scale(c, 0) == 1.0);
  CHECK(ppo::learning_rate_scale(c, 1000000) == 1.0);  // 0: constant
  c.learning_rate_decay_steps = 1000;
  CHECK(ppo::learning_rate_scale(c, 0) == 1.0);
  CHECK(ppo::learning_rate_scale(c, 250) == Approx(0.75));
  CHECK(ppo::learning_rate_scale(c, 1000) == 0.0);
  CHECK(ppo::learning_rate_scale(c, 5000) == 0.0);  // never negative past the decay
}

TEST_CASE("The paper's Table II is a named preset", "[ppo][config]") {
  const ppo::Config p = ppo::preset("paper_table2");
  CHECK(p.actor_learning_rate == 1e-5);
  CHECK(p.critic_learning_rate == 1e-5);
  CHECK(p.batch_size == 4096);
  CHECK(p.minibatch_size == 128);
  CHECK(p.gae_lambda == 0.95);
  CHECK(p.epochs == 30);
  CHECK(p.value_coef == 0.5);
  CHECK(p.entropy_coef == 0.01);
  CHECK(p.clip == 0.2);
  CHECK(p.num_envs == 10);
  CHECK(ppo::rollout_length(p) == 410);
  CHECK(reflect::differences(ppo::preset("default"), ppo::Config{}).empty());
  CHECK_THROWS_WITH(ppo::preset("paper"), Catch::Contains("unknown preset 'paper'") && Catch::Contains("paper_table2"));
}

TEST_CASE("Invalid hyperparameters are rejected with the field's name", "[ppo][config]") {
  ppo::Config c;
  c.gamma = 1.5;
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("gamma must be in [0, 1] (got 1.5)"));
  c = ppo::Config{};
  c.num_envs = 0;
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("num_envs"));
  c = ppo::Config{};
  c.hidden_sizes = {64, 0};
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("hidden_sizes"));
  c = ppo::Config{};
  c.recurrent_chunk = 3;
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("recurrent_chunk must be 1, 2, 4, 8, 16, 32 or 64 (got 3)"));
  c = ppo::Config{};
  c.recurrent = 32;
  c.minibatch_size = 100;  // 16 steps per sequence do not divide it
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("minibatch_size must be a multiple of recurrent_chunk"));
  c.minibatch_size = 512;
  c.batch_size = 2056;  // 257 steps per environment
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("batch_size must give a rollout length"));
  c.recurrent = 0;
  CHECK_NOTHROW(ppo::validate(c));  // a feed-forward actor has no sequences
  c = ppo::Config{};
  c.conv_filters = 8;  // an encoder needs the planes' shape
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("conv_planes must be three positive sizes"));
  c.conv_planes = {6, 0, 6};
  CHECK_THROWS_WITH(ppo::validate(c), Catch::Contains("conv_planes") && Catch::Contains("6,0,6"));
  c.conv_planes = {6, 6, 6};
  CHECK_NOTHROW(ppo::validate(c));
}

TEST_CASE("The guides list every field with its default and help", "[ppo][config][docs]") {
  // The tables in the guides are the output of reflect::markdown_table, so they cannot drift
  // from the structs; on failure, paste the expected table into the guide.
  const std::string algorithms = read_text(DECPOMDP_SOURCE_DIR "/docs/algorithms.md");
  const std::string config_table = reflect::markdown_table(ppo::Config{});
  INFO("expected in docs/algorithms.md:\n" << config_table);
  CHECK(algorithms.find(config_table) != std::string::npos);
  const std::string training = read_text(DECPOMDP_SOURCE_DIR "/docs/training.md");
  const std::string options_table = reflect::markdown_table(decpomdp::train::Options{});
  INFO("expected in docs/training.md:\n" << options_table);
  CHECK(training.find(options_table) != std::string::npos);
}
