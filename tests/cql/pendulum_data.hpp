#pragma once
// A small offline Pendulum dataset from the scripted expert with action noise (D4RL layout:
// timeouts at the 200-step limit), for the CQL tests.
#include <algorithm>
#include <cstdint>

#include "synthrl/data/dataset.hpp"
#include "synthrl/env/registry.hpp"

namespace cqltest {

inline synthrl::Dataset pendulum_dataset(synthrl::Index episodes, std::uint64_t seed,
                                         double noise = 1.0) {
  using namespace synthrl;
  AnyEnv env = make_env("pendulum");
  const Index H = env.max_steps(), N = episodes * H;
  DatasetArrays a;
  a.observations.resize(N, env.obs_dim());
  a.actions.resize(N, env.act_dim());
  a.rewards.resize(N);
  Index i = 0;
  for (Index e = 0; e < episodes; ++e) {
    AnyPolicy pi = make_scripted_policy("pendulum", noise, seed + static_cast<std::uint64_t>(e));
    Vec<double> obs = env.reset(episode_seed(seed, static_cast<std::uint64_t>(e)));
    for (;;) {
      Vec<double> act = pi(obs);
      for (Index j = 0; j < act.size(); ++j) act(j) = std::clamp(act(j), -2.0, 2.0);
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

}  // namespace cqltest
