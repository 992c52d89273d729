// The two-step game of the QMIX paper (Rashid et al. 2018, section 6.1), trained as the
// paper did (uniform exploration, full episodes): QMIX's greedy policy reaches the optimum
// 8; VDN, which cannot represent the payoff matrix of state 2B, settles for 7.
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/algorithms.hpp>
#include <decpomdp/mappo.hpp>
#include <decpomdp/model.hpp>

#include "helpers.hpp"

namespace {

namespace dm = decpomdp::model;
namespace train = decpomdp::train;

template <class A>
double greedy_value(std::uint64_t seed) {
  auto model = std::make_shared<const dm::DecPomdp>(dm::load_dpomdp(model_test::data_file("two_step.dpomdp")));
  const dm::DecPomdpEnv env(model, dm::DecPomdpEnvOptions{2, dm::HorizonEnd::terminate, true});
  decpomdp::value::Config c;
  c.num_envs = 8;
  c.steps = 2;  // one episode per environment and iteration
  c.gamma = 1.0;
  c.epsilon_start = c.epsilon_finish = 1.0;
  c.recurrent = 0;  // the observation and the time step are all there is to remember
  c.batch_episodes = 32;
  c.buffer_episodes = 500;
  c.target_interval = 50;
  c.learning_rate = 2e-3;
  train::Options o;
  o.seed = seed;
  o.output_dir.clear();
  o.eval_interval = 0;
  o.eval_episodes = 1;
  o.progress = train::ProgressMode::none;
  train::Trainer<dm::DecPomdpEnv, A> t(std::vector<dm::DecPomdpEnv>(c.num_envs, env), std::vector<dm::DecPomdpEnv>(1, env),
                                       c, o);
  const train::Summary s = t.run(decpomdp::Budget{8 * 2 * 1500});
  return s.evaluation->greedy.mean_return / 2.0;  // an episode's return adds both agents' (equal) rewards
}

}  // namespace

TEST_CASE("QMIX learns the two-step game's optimum 8, VDN the 7 the paper reports", "[value][learning]") {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    INFO("seed " << seed);
    CHECK(greedy_value<decpomdp::QMIX>(seed) == Approx(8.0));
    CHECK(greedy_value<decpomdp::VDN>(seed) == Approx(7.0));
  }
}
