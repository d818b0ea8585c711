// Mean return of the uniform random policy against D4RL's random references (HalfCheetah
// −280.18, Walker2d 1.63) over 100 seeded episodes each.
#include <catch2/catch.hpp>

#include "synthrl/env/mujoco/locomotion.hpp"
#include "synthrl/env/rollout.hpp"
#include "synthrl/eval/scores.hpp"

using namespace synthrl;

TEST_CASE("HalfCheetah: uniform random return near D4RL's random reference", "[env][mujoco]") {
  for (bool legacy : {false, true}) {
    HalfCheetah env(LocomotionOptions{legacy, 1000});
    UniformPolicy pol = UniformPolicy::for_env(env, 100);
    const double m = mean_return(run_episodes(env, pol, 100, 1));
    INFO("legacy=" << legacy << " mean=" << m);
    CHECK(m == Approx(-280.18).margin(25));
  }
}

TEST_CASE("Walker2d: uniform random return near D4RL's random reference", "[env][mujoco]") {
  Walker2d env(LocomotionOptions{true, 1000});
  UniformPolicy pol = UniformPolicy::for_env(env, 100);
  const auto eps = run_episodes(env, pol, 100, 1);
  const double m = mean_return(eps);
  INFO("mean=" << m);
  CHECK(m == Approx(1.63).margin(4.0));
  for (const auto& e : eps) CHECK(e.terminated);  // random walkers fall long before 1000 steps
}

// Hopper and Ant: D4RL's random references (-20.27, -325.6) were not made with uniform noise, so
// they cannot be matched; a uniform random policy on gym's v2/v3 rules gives about +21 (Hopper)
// and -62 (Ant, episodes ending when the torso jumps above z = 1). Those are checked here
// (100 episodes, margins about 4 standard errors), together with the early terminations.
TEST_CASE("Hopper and Ant: uniform random returns of the gym rules (D4RL's references differ)",
          "[env][mujoco]") {
  {
    Hopper env(LocomotionOptions{false, 1000});
    UniformPolicy pol = UniformPolicy::for_env(env, 100);
    const auto eps = run_episodes(env, pol, 100, 1);
    const double m = mean_return(eps);
    INFO("hopper mean=" << m);
    CHECK(m == Approx(20.0).margin(7.0));
    CHECK(m > reference_scores("hopper").min + 20.0);  // clearly not D4RL's -20.27
    for (const auto& e : eps) CHECK(e.terminated);
  }
  {
    Ant env(LocomotionOptions{false, 1000});
    UniformPolicy pol = UniformPolicy::for_env(env, 100);
    const double m = mean_return(run_episodes(env, pol, 100, 1));
    INFO("ant mean=" << m);
    CHECK(m == Approx(-62.0).margin(40.0));
  }
}
