#pragma once
/// @file env/env.hpp
/// The environment concept every rollout, evaluator and dataset collector is written against.
///
///   obs_0          = env.reset(seed)                       // (obs_dim)
///   {obs, r, term, trunc} = env.step(action)               // action: (act_dim)
///
/// `terminated` means the task itself ended the episode (a fall, the goal); `truncated` means the
/// time limit `max_steps()` was reached (D4RL's `timeouts`). Both can be true on the same step.
/// Actions outside [action_low, action_high] are clipped by the environment (as D4RL's
/// NormalizedBoxEnv does), and every reward term uses the clipped action.
/// Calling step() before reset() or after the episode ended is a LogicError.

#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// What one env step returns. `obs` is the observation after the step, `(obs_dim)`.
struct StepResult {
  Vec<double> obs;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  /// True when the episode is over for either reason.
  [[nodiscard]] bool done() const { return terminated || truncated; }
};

/// Static facts about a task: name, sizes, horizon and its D4RL-style reference returns.
struct EnvInfo {
  std::string name;    ///< registry name ("hopper", "pendulum", ...)
  std::string gym_id;  ///< the Gym/Gymnasium id it reproduces ("Hopper-v3")
  Index obs_dim = 0;
  Index act_dim = 0;
  Index max_steps = 0;   ///< time limit (1000 locomotion, 200 Pendulum, 999 MountainCar)
  double ref_min = 0.0;  ///< return mapped to normalised score 0
  double ref_max = 0.0;  ///< return mapped to normalised score 100
  bool needs_mujoco = false;
};

/// An environment: fixed sizes, bounded continuous actions, seeded resets.
template <class E>
concept Environment = requires(E& env, const E& cenv, std::uint64_t seed,
                               std::span<const double> action) {
  { cenv.obs_dim() } -> std::convertible_to<Index>;
  { cenv.act_dim() } -> std::convertible_to<Index>;
  { cenv.max_steps() } -> std::convertible_to<Index>;
  { cenv.action_low() } -> std::convertible_to<Vec<double>>;
  { cenv.action_high() } -> std::convertible_to<Vec<double>>;
  { env.reset(seed) } -> std::convertible_to<Vec<double>>;
  { env.step(action) } -> std::same_as<StepResult>;
};

/// An environment that also exposes its simulator state (D4RL's `infos/qpos`, `infos/qvel`).
template <class E>
concept PhysicsEnvironment = Environment<E> && requires(const E& cenv) {
  { cenv.qpos() } -> std::convertible_to<Vec<double>>;
  { cenv.qvel() } -> std::convertible_to<Vec<double>>;
};

/// A contiguous view of an Eigen vector, for `step()`.
template <class V>
std::span<const double> as_span(const V& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

/// Seed of episode `k` of a run seeded with `seed` (SplitMix64 of both, so neighbouring runs
/// and episodes get unrelated reset noise).
inline std::uint64_t episode_seed(std::uint64_t seed, std::uint64_t k) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + k + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

namespace detail {

/// Shared bookkeeping of an episode: step counter and the "must reset" state.
class EpisodeClock {
 public:
  explicit EpisodeClock(Index max_steps) : max_steps_(max_steps) {}
  void start() {
    t_ = 0;
    running_ = true;
  }
  /// Checks the call order and the action size before a step.
  void before_step(const char* where, std::span<const double> action, Index act_dim) const {
    if (!running_)
      fail<LogicError>(where, "step() called before reset() or after the episode ended");
    require(static_cast<Index>(action.size()) == act_dim, where, "action size", action.size(),
            act_dim);
    for (std::size_t i = 0; i < action.size(); ++i)
      if (!std::isfinite(action[i]))
        fail<InvalidArgument>(where, "action entry " + std::to_string(i), action[i],
                              "a finite number");
  }
  /// Advances the clock; returns true when the time limit is reached.
  bool after_step(bool terminated) {
    ++t_;
    const bool truncated = t_ >= max_steps_;
    if (terminated || truncated) running_ = false;
    return truncated;
  }
  [[nodiscard]] Index t() const { return t_; }
  [[nodiscard]] bool running() const { return running_; }
  [[nodiscard]] Index max_steps() const { return max_steps_; }

 private:
  Index max_steps_;
  Index t_ = 0;
  bool running_ = false;
};

/// Clip `x` to [lo, hi] (NaN stays NaN so that a broken policy is visible, not hidden).
inline double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

}  // namespace detail
}  // namespace synthrl
