#pragma once
/// @file env/rollout.hpp
/// Running a policy in an environment: one episode, or K seeded episodes.
///
/// Episode k of a run with seed s is reset with `episode_seed(s, k)`; an episode ends when the
/// env terminates or truncates (its time limit). Returns are undiscounted sums of rewards.

#include <cstdint>
#include <vector>

#include "synthrl/env/env.hpp"
#include "synthrl/env/policy.hpp"

namespace synthrl {

/// Outcome of one episode.
struct EpisodeStats {
  double ret = 0.0;         ///< undiscounted return
  Index length = 0;         ///< steps taken
  bool terminated = false;  ///< ended by the task (not by the time limit)
};

/// Runs one episode from `env.reset(seed)` until done.
template <Environment E, Policy P>
EpisodeStats run_episode(E& env, P& policy, std::uint64_t seed) {
  EpisodeStats s;
  Vec<double> obs = env.reset(seed);
  for (;;) {
    const Vec<double> a = policy(obs);
    StepResult r = env.step(as_span(a));
    s.ret += r.reward;
    ++s.length;
    if (r.done()) {
      s.terminated = r.terminated;
      return s;
    }
    obs = std::move(r.obs);
  }
}

/// Runs `episodes` episodes with seeds `episode_seed(seed, k)`.
template <Environment E, Policy P>
std::vector<EpisodeStats> run_episodes(E& env, P& policy, Index episodes, std::uint64_t seed) {
  require(episodes > 0, "run_episodes", "episodes", episodes, "> 0");
  std::vector<EpisodeStats> out;
  out.reserve(static_cast<std::size_t>(episodes));
  for (Index k = 0; k < episodes; ++k)
    out.push_back(run_episode(env, policy, episode_seed(seed, static_cast<std::uint64_t>(k))));
  return out;
}

/// Mean return of a list of episodes.
inline double mean_return(const std::vector<EpisodeStats>& eps) {
  require(!eps.empty(), "mean_return", "episodes", 0, "> 0");
  double s = 0;
  for (const auto& e : eps) s += e.ret;
  return s / static_cast<double>(eps.size());
}

}  // namespace synthrl
