// Independent REINFORCE with a baseline (Williams 1992), written outside the library as a
// user would: a parameter-shared actor, Monte-Carlo returns within each iteration's
// rollout (an unfinished episode's tail is valued at the baseline), a running-mean
// baseline and one Adam step per iteration. It models decpomdp::Algorithm, so
// train::Trainer trains, logs, checkpoints and resumes it and train::Policy deploys it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <decpomdp/mappo.hpp>

namespace reinforce {

namespace nn = decpomdp::nn;

struct Config {
  std::size_t num_envs = 8;       ///< environments stepped together
  std::size_t steps = 64;         ///< steps per environment and iteration
  double gamma = 0.99;            ///< discount
  double learning_rate = 3e-3;    ///< Adam step size
  double baseline_rate = 0.1;     ///< how fast the baseline follows the mean return
  double entropy_coef = 0.01;     ///< entropy bonus
  std::size_t hidden = 64;        ///< width of the two hidden layers
  static constexpr std::array<decpomdp::reflect::Help, 7> help{{{"num_envs", "environments stepped together"},
                                                                {"steps", "steps per environment and iteration"},
                                                                {"gamma", "discount"},
                                                                {"learning_rate", "Adam step size"},
                                                                {"baseline_rate", "baseline's step towards the mean return"},
                                                                {"entropy_coef", "entropy bonus"},
                                                                {"hidden", "width of the two hidden layers"}}};
};

struct Update {
  double loss = 0.0;      ///< the policy-gradient loss
  double entropy = 0.0;   ///< mean policy entropy
  double baseline = 0.0;  ///< the baseline after the update
  static constexpr std::array<decpomdp::reflect::Help, 3> help{
      {{"loss", "policy-gradient loss"}, {"entropy", "mean policy entropy"}, {"baseline", "baseline after the update"}}};
};

}  // namespace reinforce

BOOST_HANA_ADAPT_STRUCT(reinforce::Config, num_envs, steps, gamma, learning_rate, baseline_rate, entropy_coef, hidden);
BOOST_HANA_ADAPT_STRUCT(reinforce::Update, loss, entropy, baseline);

namespace reinforce {

class Reinforce {
 public:
  using config_type = Config;
  using update_type = Update;
  static std::string_view name() { return "reinforce"; }

  Reinforce(decpomdp::ppo::Spaces spaces, Config config, std::uint64_t seed, std::size_t /*threads*/)
      : config_(config), seed_(seed), actors_(make_actors(spaces, config, seed)), adam_(actors_.net(0).parameters.size()),
        sampling_(decpomdp::SeedTree{seed}.stream(decpomdp::Stream::sampling).rng()) {
    if (config.num_envs == 0 || config.steps == 0) throw std::invalid_argument("reinforce: num_envs and steps must be positive");
  }

  template <class Env>
  std::optional<decpomdp::IterationReportOf<Update>> iterate(decpomdp::VectorEnv<Env>& envs, decpomdp::ThreadPool&,
                                                             const std::function<bool()>& stop) {
    const std::size_t rows = envs.num_envs() * envs.num_agents(), width = actors_.spaces().action_width;
    const std::size_t samples = config_.steps * rows;
    inputs_.resize(static_cast<Eigen::Index>(actors_.input_size()), static_cast<Eigen::Index>(samples));
    masks_.assign(samples * width, 1);
    actions_.resize(rows);
    taken_.resize(samples);
    rewards_.resize(samples);
    ends_.resize(samples);
    decpomdp::EpisodeAccumulator finished;
    for (std::size_t t = 0; t < config_.steps; ++t) {  // collect
      if (stop && stop()) return std::nullopt;
      const auto obs = envs.observations(), masks = envs.action_masks();
      actors_.act(obs, masks, actions_, sampling_, /*greedy=*/false, act_workspace_);
      for (std::size_t r = 0; r < rows; ++r) {
        const std::size_t i = t * rows + r, agent = r % envs.num_agents();
        actors_.write_input(obs.subspan(r * envs.observation_size(), envs.observation_size()), agent,
                            inputs_.col(static_cast<Eigen::Index>(i)).data());
        actors_.effective_mask(agent, masks.empty() ? masks : masks.subspan(r * width, width),
                               std::span<std::uint8_t>(masks_).subspan(i * width, width));
        taken_[i] = actions_[r];
      }
      envs.step(actions_);
      for (std::size_t r = 0; r < rows; ++r) {
        rewards_[t * rows + r] = envs.rewards()[r];
        ends_[t * rows + r] = envs.outcomes()[r / envs.num_agents()].done();
      }
      for (std::size_t e = 0; e < envs.num_envs(); ++e) {
        if (envs.outcomes()[e].done()) finished.add(envs.episode(e));
      }
    }
    // Returns to go, backwards; advantages against the baseline.
    std::vector<double> advantage(samples);
    double mean_return = 0.0;
    for (std::size_t r = 0; r < rows; ++r) {
      double g = baseline_;
      for (std::size_t t = config_.steps; t-- > 0;) {
        const std::size_t i = t * rows + r;
        g = rewards_[i] + (ends_[i] ? 0.0 : config_.gamma * g);
        advantage[i] = g - baseline_;
        mean_return += g / static_cast<double>(samples);
      }
    }
    // One gradient step on -mean(advantage * log pi(a)) - entropy_coef * H.
    nn::Mlp<float>& net = actors_.net(0);
    if (workspace_.capacity < static_cast<Eigen::Index>(samples)) workspace_.resize(net.spec, samples);
    const auto logits = nn::forward(net, inputs_, workspace_);
    auto dlogits = nn::output_gradient(workspace_);
    std::vector<float> log_probs(width);
    Update update;
    const double n = static_cast<double>(samples);
    for (std::size_t i = 0; i < samples; ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      const std::span<const std::uint8_t> mask(masks_.data() + i * width, width);
      nn::masked_log_softmax<float>(std::span<const float>(logits.col(col).data(), width), mask, log_probs);
      const double h = nn::entropy<float>(log_probs, mask);
      update.loss -= advantage[i] * log_probs[static_cast<std::size_t>(taken_[i])] / n;
      update.entropy += h / n;
      nn::log_prob_entropy_gradient<float>(log_probs, mask, taken_[i], static_cast<float>(-advantage[i] / n),
                                           static_cast<float>(-config_.entropy_coef / n),
                                           std::span<float>(dlogits.col(col).data(), width));
    }
    nn::Vector<float> grad = nn::Vector<float>::Zero(net.parameters.size());
    nn::backward(net, inputs_, workspace_, grad);
    nn::clip_by_global_norm(grad, 1.0);
    nn::adam_step(nn::AdamConfig{config_.learning_rate}, adam_, net.parameters, grad);
    baseline_ += config_.baseline_rate * (mean_return - baseline_);
    update.baseline = baseline_;

    counters_[0] += 1;
    counters_[1] += config_.steps * envs.num_envs();
    const decpomdp::EpisodeStats training = finished.stats();
    counters_[2] += training.episodes;
    decpomdp::IterationReportOf<Update> report;
    report.iteration = counters_[0];
    report.timesteps = counters_[1];
    report.episodes = counters_[2];
    report.training = training;
    report.update = update;
    return report;
  }

  std::uint64_t iterations() const { return counters_[0]; }
  std::uint64_t timesteps() const { return counters_[1]; }
  std::uint64_t episodes() const { return counters_[2]; }
  const decpomdp::ppo::Actors& actors() const { return actors_; }

  // Everything that decides what happens next, for an exact resume.
  void write_state(nn::Archive& archive) const {
    archive.put_text("meta", nlohmann::json{{"algorithm", name()},
                                            {"config", decpomdp::reflect::to_json(config_)},
                                            {"seed", seed_}}
                                 .dump());
    actors_.save(archive);
    nn::save(archive, "adam", adam_);
    archive.put<double>("baseline", std::vector<double>{baseline_});
    archive.put<std::uint64_t>("rng/sampling", std::span<const std::uint64_t>(sampling_.state()));
    archive.put<std::uint64_t>("counters", std::span<const std::uint64_t>(counters_));
  }

  void read_state(const nn::Archive& archive) {
    const nlohmann::json expected = {{"algorithm", name()}, {"config", decpomdp::reflect::to_json(config_)}, {"seed", seed_}};
    if (nlohmann::json::parse(archive.text("meta")) != expected) archive.fail("was written by another algorithm, config or seed");
    actors_ = decpomdp::ppo::Actors::load(archive);
    nn::load_into(archive, "adam", adam_);
    archive.get_into<double>("baseline", std::span<double>(&baseline_, 1));
    std::array<std::uint64_t, 4> sampling{};
    archive.get_into<std::uint64_t>("rng/sampling", std::span<std::uint64_t>(sampling));
    sampling_.set_state(sampling);
    archive.get_into<std::uint64_t>("counters", std::span<std::uint64_t>(counters_));
  }

 private:
  static decpomdp::ppo::Actors make_actors(const decpomdp::ppo::Spaces& spaces, const Config& c, std::uint64_t seed) {
    decpomdp::Rng init = decpomdp::SeedTree{seed}.stream(decpomdp::Stream::initialisation).rng();
    nn::MlpSpec hidden;
    hidden.hidden = {c.hidden, c.hidden};
    hidden.output_gain = 0.01;
    return decpomdp::ppo::Actors(spaces, /*share_parameters=*/true, /*agent_id=*/true, hidden, init);
  }

  Config config_;
  std::uint64_t seed_;
  decpomdp::ppo::Actors actors_;
  nn::AdamState<float> adam_;
  decpomdp::Rng sampling_;
  double baseline_ = 0.0;
  std::array<std::uint64_t, 3> counters_{};  // iterations, timesteps, episodes
  // Scratch, rebuilt every iteration.
  nn::Matrix<float> inputs_;
  std::vector<std::uint8_t> masks_;
  std::vector<int> actions_, taken_;
  std::vector<double> rewards_;
  std::vector<std::uint8_t> ends_;
  nn::MlpWorkspace<float> workspace_;
  mutable decpomdp::ppo::ActWorkspace act_workspace_;
};

}  // namespace reinforce
