/// @file algorithms.hpp
/// @brief Every algorithm the library ships (MAPPO, IPPO, VDN, QMIX) and a helper that picks
/// one by name, for programs that take the algorithm on their command line.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "decpomdp/algorithm_names.hpp"
#include "decpomdp/ppo/algorithms.hpp"
#include "decpomdp/value/value_decomposition.hpp"

namespace decpomdp {

static_assert(algorithm_names == std::array{MAPPO::name(), IPPO::name(), VDN::name(), QMIX::name()},
              "algorithm_names lists the shipped algorithms");

/// @brief Calls `f(std::type_identity<A>{})` for the algorithm named @p name: mappo, ippo,
/// vdn or qmix (with_algorithm() knows the PPO pair only, so a program that needs nothing
/// else compiles less).
/// @tparam F Callable with each type_identity.
/// @param name The algorithm's name.
/// @param f The callable.
/// @return What @p f returns.
/// @throws std::invalid_argument for another name.
template <class F>
decltype(auto) with_any_algorithm(std::string_view name, F&& f) {
  if (name == VDN::name()) return f(std::type_identity<VDN>{});
  if (name == QMIX::name()) return f(std::type_identity<QMIX>{});
  if (name == MAPPO::name() || name == IPPO::name()) return with_algorithm(name, std::forward<F>(f));
  throw std::invalid_argument("unknown algorithm '" + std::string(name) + "' (known: " + known_algorithms() + ")");
}

}  // namespace decpomdp
