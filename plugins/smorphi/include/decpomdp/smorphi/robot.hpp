/// @file robot.hpp
/// @brief One Smorphi robot as a decpomdp::Agent: its pose, its actions and what each
/// action proposes; the world decides which proposals are accepted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "decpomdp/concepts.hpp"
#include "decpomdp/smorphi/map_data.hpp"

namespace decpomdp::smorphi {

/// @brief Where a robot is: its anchor (the cell of module M1) and its shape.
struct Pose {
  Cell anchor;            ///< cell of M1
  std::size_t shape = 0;  ///< index into the shape set
  /// @brief Poses compare by anchor and shape.
  friend constexpr bool operator==(const Pose&, const Pose&) noexcept = default;
};

/// @brief What an action would do if the world accepts it.
struct Proposal {
  /// @brief The kind of change.
  enum class Kind : std::uint8_t {
    move,         ///< translate by one cell
    reconfigure,  ///< take a transition of the shape set
    unavailable,  ///< the robot cannot do this (fixed shape, or no such transition): always illegal
  };
  Kind kind = Kind::unavailable;  ///< what kind of action it is
  Pose to;                        ///< the pose after the action
  std::size_t transition = 0;     ///< for reconfigure: the transition's index in the shape set
};

/// @brief The proposal of a step of the placement graph (legality.hpp).
/// @param step The step.
/// @return A move or a reconfiguration to the step's placement.
[[nodiscard]] inline Proposal proposal_of(const Step& step) noexcept {
  return {step.reconfigures() ? Proposal::Kind::reconfigure : Proposal::Kind::move, {step.anchor, step.shape},
          step.transition};
}

/// @brief Settings of one robot.
struct RobotOptions {
  /// @brief If set, the robot never reconfigures and keeps this shape (by name) all
  /// episode: the fixed-morphology baseline.
  std::optional<std::string> fixed_shape;
};

/// @brief A Smorphi robot: 4 moves (0 up, 1 down, 2 left, 3 right) and one action per
/// outgoing transition slot (action `first_reconfiguration + k` takes the current shape's k-th transition).
///
/// With the default O/I shape set that is the spec's 5 actions. A robot with a fixed shape
/// has the same actions (so teams share one action space), but its reconfigure actions are
/// always illegal (and masked when the world's mask is on).
class Robot {
 public:
  using state_type = Pose;  ///< the robot's part of the world state

  /// @brief A robot of a map's shape set.
  /// @param map The analysed map (holds the shape set); shared, immutable.
  /// @param options Its settings.
  Robot(std::shared_ptr<const MapData> map, RobotOptions options = {}) : map_(std::move(map)) {
    if (!map_) throw std::invalid_argument("Robot: no map data");
    if (options.fixed_shape) {
      const auto s = map_->shapes().find(*options.fixed_shape);
      if (!s) throw std::invalid_argument("Robot: unknown fixed shape '" + *options.fixed_shape + "'");
      fixed_ = *s;
    }
  }

  /// @brief Number of actions: 4 moves plus the reconfiguration slots.
  /// @return The moves and `shapes.max_transitions_from()`.
  [[nodiscard]] std::size_t action_count() const noexcept {
    return move_offsets.size() + map_->shapes().max_transitions_from();
  }

  /// @brief Whether the robot may reconfigure.
  /// @return false for a fixed-shape robot.
  [[nodiscard]] bool reconfigurable() const noexcept { return !fixed_.has_value(); }
  /// @brief The shape a fixed robot keeps.
  /// @return The shape index, or nothing for a reconfigurable robot.
  [[nodiscard]] std::optional<std::size_t> fixed_shape() const noexcept { return fixed_; }
  /// @brief The map data the robot acts on.
  /// @return The shared map data.
  [[nodiscard]] const MapData& map() const noexcept { return *map_; }

  /// @brief What an action proposes from a pose (no legality check: the world does that).
  /// @param pose The current pose.
  /// @param action An action in [0, action_count()).
  /// @return The proposal.
  [[nodiscard]] Proposal propose(const Pose& pose, int action) const noexcept {
    Proposal p;
    if (action >= 0 && action < first_reconfiguration) {
      p.kind = Proposal::Kind::move;
      p.to = {pose.anchor + move_offsets[static_cast<std::size_t>(action)], pose.shape};
      return p;
    }
    const auto& out = map_->shapes().transitions_from(pose.shape);
    const auto slot = static_cast<std::size_t>(action - first_reconfiguration);
    p.to = pose;
    if (fixed_ || action < first_reconfiguration || slot >= out.size()) return p;  // unavailable: the robot stays
    const Transition& t = map_->shapes().transitions()[out[slot]];
    p.kind = Proposal::Kind::reconfigure;
    p.transition = out[slot];
    p.to = {pose.anchor + t.anchor_shift, t.to};
    return p;
  }

  /// @brief Clears the flags of the actions the robot itself never allows in a pose: the
  /// reconfiguration slots of a fixed robot, and slots beyond the current shape's transitions.
  ///
  /// The world applies this only when its action mask is on (off, every flag stays 1), so
  /// Robot deliberately does not model decpomdp::MaskedAgent.
  /// @param pose The current pose.
  /// @param mask One flag per action; entries the robot forbids are set to 0.
  void clear_unavailable(const Pose& pose, std::span<std::uint8_t> mask) const noexcept {
    const std::size_t slots = map_->shapes().transitions_from(pose.shape).size();
    for (std::size_t a = 4; a < mask.size(); ++a) {
      if (fixed_ || a - 4 >= slots) mask[a] = 0;
    }
  }

 private:
  std::shared_ptr<const MapData> map_;
  std::optional<std::size_t> fixed_;
};

static_assert(decpomdp::Agent<Robot>);
static_assert(!decpomdp::MaskedAgent<Robot>);  // the world's option decides (see clear_unavailable)

}  // namespace decpomdp::smorphi
