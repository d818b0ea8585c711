// ARS on Hopper: determinism across thread counts, improvement over a few iterations, and the
// ARS dataset recipes with small targets.
#include <catch2/catch.hpp>

#include "synthrl/algo/ars/ars.hpp"
#include "synthrl/collect/collect.hpp"
#include "synthrl/env/mujoco/locomotion.hpp"

using namespace synthrl;

namespace {
ArsConfig small(Index threads) {
  ArsConfig c;
  c.directions = 8;
  c.top = 4;
  c.step = 0.02;
  c.noise = 0.03;
  c.reward_shift = 1.0;
  c.threads = threads;
  c.seed = 11;
  return c;
}
}  // namespace

TEST_CASE("Ars: same seed gives identical weights for 1 and 2 threads", "[ars][mujoco]") {
  Ars<Hopper> one([] { return Hopper(); }, small(1));
  Ars<Hopper> two([] { return Hopper(); }, small(2));
  for (int i = 0; i < 3; ++i) {
    const ArsIterationStats a = one.iterate(), b = two.iterate();
    CHECK(a.env_steps == b.env_steps);
    CHECK(a.mean_rollout_return == b.mean_rollout_return);
  }
  CHECK(one.policy().weights() == two.policy().weights());
  CHECK(one.policy().obs_mean() == two.policy().obs_mean());
  CHECK(one.policy().weights().cwiseAbs().maxCoeff() > 0.0);
  CHECK(one.evaluate(2, 1) == two.evaluate(2, 1));
  ArsConfig bad = small(1);
  bad.top = 9;
  CHECK_THROWS_AS(Ars<Hopper>([] { return Hopper(); }, bad), InvalidArgument);
}

TEST_CASE("Ars: Hopper return improves within a few iterations", "[ars][mujoco]") {
  Ars<Hopper> ars([] { return Hopper(); }, small(2));
  const double before = ars.evaluate(4, 3);
  for (int i = 0; i < 8; ++i) ars.iterate();
  const double after = ars.evaluate(4, 3);
  INFO("before " << before << " after " << after);
  CHECK(after > before + 100);
}

TEST_CASE("collect_dataset: ARS medium, medium-replay and medium-expert on Hopper",
          "[collect][mujoco]") {
  auto make = [] { return Hopper(); };
  CollectConfig c;
  c.transitions = 3000;
  c.seed = 2;
  c.expert_target = 450;  // medium = 150: reached within a few iterations
  c.ars.directions = 8;
  c.eval_every = 1;
  c.eval_episodes = 3;
  c.max_iterations = 40;
  c.max_seconds = 0;
  CollectReport rm, rr, rme;
  c.kind = DatasetKind::Medium;
  const Dataset m = collect_dataset(make, "hopper", c, &rm);
  c.kind = DatasetKind::MediumReplay;
  const Dataset r = collect_dataset(make, "hopper", c, &rr);
  c.kind = DatasetKind::MediumExpert;
  const Dataset me = collect_dataset(make, "hopper", c, &rme);
  CHECK(m.size() == 3000);
  CHECK(me.size() == 3000);
  CHECK(r.size() <= 3000);
  CHECK(rm.target_reached);
  CHECK(rm.medium_return >= 150);
  CHECK(rme.expert_return >= 450);
  CHECK(rme.target_reached);
  CHECK(rm.medium_policy.has_value());
  CHECK(rme.expert_policy.has_value());
  // The replay data are the training rollouts: their mean return is below the medium policy's.
  CHECK(rr.mean_episode_return < rm.medium_return);
  CHECK(m.extras().at("infos/qpos").shape == std::vector<std::size_t>{3000, 6});
  CHECK(m.extras().at("metadata/algorithm").text == "ARS");
  // Deterministic for the seed (no time budget).
  c.kind = DatasetKind::Medium;
  const Dataset m2 = collect_dataset(make, "hopper", c);
  CHECK(m2.observations() == m.observations());
}
