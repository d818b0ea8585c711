// Mean return of the uniform random policy against D4RL's random references (HalfCheetah
// −280.18, Walker2d 1.63) over 100 seeded episodes each.
#include <catch2/catch.hpp>

#include "synthrl/env/mujoco/locomotion.hpp"
#include "synthrl/env/rollout.hpp"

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
