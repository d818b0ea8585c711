// ARS linear policies (normalisation, save/load), the D4RL builder and the dataset recipes on the
// classic-control tasks (scripted behaviour policies).
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "synthrl/algo/ars/linear_policy.hpp"
#include "synthrl/collect/collect.hpp"
#include "synthrl/env/registry.hpp"

using namespace synthrl;

namespace {
CollectConfig config(DatasetKind k, Index n, std::uint64_t seed = 0) {
  CollectConfig c;
  c.kind = k;
  c.transitions = n;
  c.seed = seed;
  return c;
}
auto pendulum_factory() {
  return [] { return make_env("pendulum"); };
}
std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / name).string();
}
}  // namespace

TEST_CASE("RunningStats: Welford and parallel merge agree with the direct formulas", "[ars]") {
  Rng rng(3);
  RunningStats all(2), a(2), b(2);
  std::vector<Vec<double>> xs;
  for (int i = 0; i < 50; ++i) {
    Vec<double> x(2);
    x << rng.normal(1.0, 2.0), rng.uniform(-5, 5);
    xs.push_back(x);
    all.push(x);
    (i < 20 ? a : b).push(x);
  }
  a.merge(b);
  Vec<double> mean = Vec<double>::Zero(2), var = Vec<double>::Zero(2);
  for (auto& x : xs) mean += x / 50.0;
  for (auto& x : xs) var += (x - mean).cwiseAbs2() / 50.0;
  CHECK((all.mean() - mean).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((a.mean() - mean).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((all.stddev() - var.cwiseSqrt()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((a.stddev() - var.cwiseSqrt()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(a.count() == 50);
}

TEST_CASE("LinearPolicy: normalised linear map, clipping, save/load round trip", "[ars]") {
  LinearPolicy p(3, 2, Vec<double>::Constant(2, -1.0), Vec<double>::Constant(2, 1.0));
  p.weights() << 0.5, 0.0, 1.0, -2.0, 0.1, 0.0;
  Vec<double> mu(3), sd(3);
  mu << 1.0, 0.0, -1.0;
  sd << 2.0, 1e-12, 4.0;  // the middle entry is constant: ignored
  p.set_normalization(mu, sd);
  Vec<double> s(3);
  s << 3.0, 100.0, 1.0;
  const Vec<double> a = p(s);
  // z = ((3-1)/2, 0, (1+1)/4) = (1, 0, 0.5): a0 = 0.5 + 0.5 = 1.0, a1 = -2 → clipped to -1.
  CHECK(a[0] == Approx(1.0));
  CHECK(a[1] == -1.0);
  s[0] = 1.4;
  CHECK(p(s)[0] == Approx(0.5 * 0.2 + 0.5));

  const std::string path = temp_path("synthrl_test_policy.txt");
  save_linear_policy(path, p, "hopper");
  REQUIRE(is_linear_policy_file(path));
  LoadedLinearPolicy q = load_linear_policy(path);
  CHECK(q.env == "hopper");
  CHECK(q.policy.weights() == p.weights());
  CHECK(q.policy.obs_mean() == p.obs_mean());
  CHECK(q.policy.obs_inv_std() == p.obs_inv_std());
  CHECK(q.policy(s) == p(s));
  {
    std::ofstream f(path);
    f << "synthrl-linear-policy 1\nenv hopper\nobs_dim 3\nact_dim 2\nmean 1 2 nan\n";
  }
  CHECK_THROWS_AS(load_linear_policy(path), DataError);
  std::remove(path.c_str());
  CHECK_THROWS_AS(load_linear_policy(path), IoError);
  CHECK_FALSE(is_linear_policy_file(path));
}

TEST_CASE("D4rlBuilder: budget cut leaves the last episode without flags", "[collect]") {
  Pendulum env;
  UniformPolicy pol = UniformPolicy::for_env(env, 1);
  D4rlBuilder b(450);
  std::uint64_t ep = 0;
  detail::fill_with(env, pol, b, 450, 0, ep);
  REQUIRE(b.size() == 450);
  const Dataset d = b.build("uniform", 0);
  REQUIRE(d.size() == 450);
  REQUIRE(d.episodes().size() == 3);
  CHECK(d.episodes()[0].timeout);
  CHECK(d.episodes()[1].timeout);
  CHECK_FALSE(d.episodes()[2].complete());
  CHECK(d.episodes()[2].length == 50);
  // Within an episode, next_observations[t] == observations[t + 1]; qpos is the state of s_t.
  const NdArray& qpos = d.extras().at("infos/qpos");
  REQUIRE(qpos.shape == std::vector<std::size_t>{450, 1});
  for (Index t = 0; t < 199; ++t) {
    REQUIRE(d.next_observations().row(t) == d.observations().row(t + 1));
    REQUIRE(static_cast<float>(std::cos(qpos.as_double(static_cast<std::size_t>(t)))) ==
            Approx(d.observations()(t, 0)).margin(1e-6));
  }
  CHECK(d.extras().at("metadata/algorithm").text == "uniform");
}

TEST_CASE("collect_dataset: classic-control recipes and their ordering", "[collect]") {
  CollectReport rr, re, rm, rmr, rme;
  const Dataset rnd =
      collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Random, 4000), &rr);
  const Dataset exp =
      collect_dataset(pendulum_factory(), "Pendulum-v1", config(DatasetKind::Expert, 4000), &re);
  const Dataset med =
      collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Medium, 4000), &rm);
  const Dataset rep = collect_dataset(pendulum_factory(), "pendulum",
                                      config(DatasetKind::MediumReplay, 4000), &rmr);
  const Dataset mix = collect_dataset(pendulum_factory(), "pendulum",
                                      config(DatasetKind::MediumExpert, 4000), &rme);
  for (const Dataset* d : {&rnd, &exp, &med, &rep, &mix}) {
    CHECK(d->size() == 4000);
    CHECK(d->obs_dim() == 3);
    CHECK(d->act_dim() == 1);
    CHECK(d->actions().cwiseAbs().maxCoeff() <= 2.0f);
    for (const auto& e : d->episodes()) CHECK(e.length == 200);  // Pendulum only times out
  }
  CHECK(rr.mean_episode_return < rmr.mean_episode_return);
  CHECK(rmr.mean_episode_return < rm.mean_episode_return + 150);
  CHECK(rm.mean_episode_return < re.mean_episode_return);
  CHECK(re.mean_episode_return > -250);
  // Medium sits near a third of the way from random to expert.
  const double ms = normalized_score(rm.mean_episode_return, "pendulum");
  CHECK(ms > 20);
  CHECK(ms < 50);
  // medium-expert: the first half is medium, the second expert.
  double first = 0, second = 0;
  for (const auto& e : mix.episodes()) (e.start < 2000 ? first : second) += e.ret;
  CHECK(first < second);
  CHECK(rme.transitions == 4000);
}

TEST_CASE("collect_dataset: deterministic for a seed; validates its config", "[collect]") {
  const Dataset a =
      collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Medium, 1000, 5));
  const Dataset b =
      collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Medium, 1000, 5));
  const Dataset c =
      collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Medium, 1000, 6));
  CHECK(a.observations() == b.observations());
  CHECK(a.actions() == b.actions());
  CHECK(a.rewards() == b.rewards());
  CHECK(a.actions() != c.actions());
  CHECK_THROWS_AS(collect_dataset(pendulum_factory(), "pendulum", config(DatasetKind::Random, 0)),
                  InvalidArgument);
  CollectConfig bad = config(DatasetKind::Medium, 10);
  bad.medium_fraction = 1.5;
  CHECK_THROWS_AS(collect_dataset(pendulum_factory(), "pendulum", bad), InvalidArgument);
  CHECK_THROWS_AS(parse_dataset_kind("full-replay"), InvalidArgument);
  CHECK(parse_dataset_kind("medium-replay") == DatasetKind::MediumReplay);
}

TEST_CASE("collect_dataset: MountainCar expert data ends at terminals", "[collect]") {
  CollectReport r;
  const Dataset d = collect_dataset([] { return make_env("mountaincar"); }, "mountaincar",
                                    config(DatasetKind::Expert, 1500), &r);
  Index term = 0;
  for (const auto& e : d.episodes()) term += e.terminal ? 1 : 0;
  CHECK(term >= 10);
  CHECK(r.mean_episode_return > 80);
}

TEST_CASE("ReplaySubsample: every rollout while they fit, then every 2^k-th from the whole run",
          "[collect]") {
  auto rollout = [](Index id, Index length) {
    EpisodeRecord e;
    e.rewards = Vec<double>::Constant(length, static_cast<double>(id));
    e.observations = Mat<double>::Constant(length, 2, static_cast<double>(id));
    e.terminals.assign(static_cast<std::size_t>(length), 0);
    e.timeouts.assign(static_cast<std::size_t>(length), 0);
    e.timeouts.back() = 1;
    return e;
  };
  auto ids = [](const detail::ReplaySubsample& r) {  // and every kept record is whole
    std::vector<Index> out;
    for (const auto& e : r.kept()) {
      const auto n = static_cast<std::size_t>(e.length());
      CHECK((e.terminals.size() == n && e.timeouts.size() == n && e.timeouts.back() == 1));
      CHECK(e.observations.rows() == e.length());
      CHECK(e.observations(0, 1) == e.rewards(0));
      out.push_back(static_cast<Index>(e.rewards(0)));
    }
    return out;
  };
  detail::ReplaySubsample fits(100);
  for (Index i = 0; i < 10; ++i) fits.add(rollout(i, 10));  // exactly 100 rows
  CHECK(ids(fits) == std::vector<Index>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  detail::ReplaySubsample thinned(100);
  for (Index i = 0; i < 45; ++i) thinned.add(rollout(i, 10));  // 450 rows: stride 4 and 8
  // Stride 4 would keep 0, 4, ..., 44 (12 rollouts, 120 rows > 100), so the stride is 8.
  CHECK(ids(thinned) == std::vector<Index>{0, 8, 16, 24, 32, 40});
  detail::ReplaySubsample one(5);
  one.add(rollout(0, 7));  // a single rollout longer than the budget stays (the builder cuts it)
  one.add(rollout(1, 3));
  CHECK(ids(one) == std::vector<Index>{0});
}
