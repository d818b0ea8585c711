#pragma once
/// @file env/policy.hpp
/// Behaviour policies for rollouts and dataset collection.
///
/// A policy maps an observation `(obs_dim)` to an action `(act_dim)`; it may keep state (its
/// own noise generator, observation statistics) and is seeded at construction, so the same seed
/// gives the same actions. `UniformPolicy` draws U[low, high) per dimension (D4RL's "random").

#include <concepts>
#include <cstdint>

#include "synthrl/core/rng.hpp"
#include "synthrl/env/env.hpp"

namespace synthrl {

/// Callable `obs -> action`.
template <class P>
concept Policy = requires(P& p, const Vec<double>& obs) {
  { p(obs) } -> std::convertible_to<Vec<double>>;
};

/// Uniform random actions in the box [low, high).
class UniformPolicy {
 public:
  UniformPolicy(Vec<double> low, Vec<double> high, std::uint64_t seed)
      : low_(std::move(low)), high_(std::move(high)), rng_(seed, 0x756e6966) {
    require(low_.size() == high_.size() && low_.size() > 0, "UniformPolicy::UniformPolicy",
            "bound sizes", low_.size(), high_.size());
    for (Index i = 0; i < low_.size(); ++i)
      require(low_[i] <= high_[i], "UniformPolicy::UniformPolicy", "low[" + std::to_string(i) + "]",
              low_[i], "<= high");
  }
  /// The action box of `env`.
  template <Environment E>
  static UniformPolicy for_env(const E& env, std::uint64_t seed) {
    return UniformPolicy(env.action_low(), env.action_high(), seed);
  }
  Vec<double> operator()(const Vec<double>& /*obs*/) {
    Vec<double> a(low_.size());
    for (Index i = 0; i < a.size(); ++i) a[i] = rng_.uniform(low_[i], high_[i]);
    return a;
  }

 private:
  Vec<double> low_, high_;  // (A)
  Rng rng_;
};

}  // namespace synthrl
