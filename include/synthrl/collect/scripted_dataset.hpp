#pragma once
/// @file collect/scripted_dataset.hpp
/// A small offline dataset from a classic-control scripted expert with Gaussian action noise σ
/// (then clipped to the action box), in the D4RL step layout: `terminals` where the env
/// terminated, `timeouts` at the time limit, whole episodes only.
///
///   episode e: env.reset(episode_seed(seed, e)), expert = make_scripted_policy(env, σ, seed + e)
///
/// Used by the CQL examples and tests; `collect_dataset` (collect/collect.hpp) has the D4RL
/// recipes.

#include <algorithm>
#include <cstdint>
#include <span>
#include <string_view>

#include "synthrl/data/dataset.hpp"
#include "synthrl/env/registry.hpp"

namespace synthrl {

/// `episodes` whole episodes of the scripted expert of `env` ("pendulum" or "mountaincar");
/// episode e uses the noise σ = noises[e % noises.size()].
inline Dataset scripted_expert_dataset(std::string_view env_name, Index episodes,
                                       std::uint64_t seed, std::span<const double> noises) {
  require(episodes >= 1, "scripted_expert_dataset", "episodes", episodes, ">= 1");
  require(!noises.empty(), "scripted_expert_dataset", "noise levels", noises.size(), ">= 1");
  AnyEnv env = make_env(env_name);
  const Vec<double> low = env.action_low(), high = env.action_high();
  const Index H = env.max_steps(), N = episodes * H;
  DatasetArrays a;
  a.observations.resize(N, env.obs_dim());  // (N, S), trimmed below
  a.actions.resize(N, env.act_dim());       // (N, A)
  a.rewards.resize(N);                      // (N)
  Index i = 0;
  for (Index e = 0; e < episodes; ++e) {
    const double noise = noises[static_cast<std::size_t>(e) % noises.size()];
    AnyPolicy pi = make_scripted_policy(env_name, noise, seed + static_cast<std::uint64_t>(e));
    Vec<double> obs = env.reset(episode_seed(seed, static_cast<std::uint64_t>(e)));
    for (;;) {
      Vec<double> act = pi(obs);
      for (Index j = 0; j < act.size(); ++j) act(j) = std::clamp(act(j), low(j), high(j));
      StepResult r = env.step(as_span(act));
      a.observations.row(i) = obs.transpose().cast<float>();
      a.actions.row(i) = act.transpose().cast<float>();
      a.rewards(i) = static_cast<float>(r.reward);
      a.terminals.push_back(r.terminated ? 1 : 0);
      a.timeouts.push_back(r.truncated && !r.terminated ? 1 : 0);
      ++i;
      if (r.done()) break;
      obs = r.obs;
    }
  }
  a.observations.conservativeResize(i, Eigen::NoChange);
  a.actions.conservativeResize(i, Eigen::NoChange);
  a.rewards.conservativeResize(i);
  return Dataset(std::move(a));
}

/// The same with one noise level σ for every episode.
inline Dataset scripted_expert_dataset(std::string_view env_name, Index episodes,
                                       std::uint64_t seed, double noise) {
  return scripted_expert_dataset(env_name, episodes, seed, std::span<const double>(&noise, 1));
}

}  // namespace synthrl
