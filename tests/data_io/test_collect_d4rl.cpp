// D4RL fidelity of collected datasets: infos/action_log_probs recomputed here from the behaviour
// definition (own clipped-Gaussian formula via std::erfc), metadata/* per kind, the folded ARS
// policy, and a write/read round trip that keeps every key.
#include <catch2/catch.hpp>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "synthrl/collect/collect.hpp"
#include "synthrl/data/d4rl.hpp"
#include "synthrl/env/registry.hpp"

using namespace synthrl;

namespace {
CollectConfig config(DatasetKind k, Index n, double noise = 0.05) {
  CollectConfig c;
  c.kind = k;
  c.transitions = n;
  c.seed = 3;
  c.action_noise = noise;
  return c;
}
Dataset pendulum(DatasetKind k, Index n, double noise = 0.05) {
  return collect_dataset([] { return make_env("pendulum"); }, "pendulum", config(k, n, noise));
}
bool has(const Dataset& d, const std::string& key) { return d.extras().count(key) == 1; }

/// log f of one clipped-Gaussian dimension, written independently of collect/behaviour.hpp.
double log_f(double a, double m, double s, double lo, double hi) {
  if (a <= lo) return std::log(0.5 * std::erfc((m - lo) / (s * std::sqrt(2.0))));
  if (a >= hi) return std::log(0.5 * std::erfc((hi - m) / (s * std::sqrt(2.0))));
  const double z = (a - m) / s;
  return -0.5 * z * z - std::log(s * std::sqrt(2.0 * std::numbers::pi));
}
}  // namespace

TEST_CASE("Behaviour densities: clipped Gaussian sums to one, log Phi in both regimes",
          "[collect][d4rl]") {
  CHECK(log_normal_cdf(0.0) == Approx(std::log(0.5)).epsilon(1e-15));
  CHECK(log_normal_cdf(-1.0) == Approx(std::log(0.15865525393145707)).epsilon(1e-13));
  // The asymptotic branch (x <= -30) against erfc, which is still representable at x = -35.
  CHECK(log_normal_cdf(-35.0) ==
        Approx(std::log(0.5 * std::erfc(35.0 / std::sqrt(2.0)))).epsilon(1e-10));
  CHECK(log_normal_cdf(-30.0) ==
        Approx(std::log(0.5 * std::erfc(30.0 / std::sqrt(2.0)))).epsilon(1e-10));
  // ∫ over the open box + the two atoms = 1, for means inside and beyond the box.
  const Vec<double> lo = Vec<double>::Constant(1, -2.0), hi = Vec<double>::Constant(1, 2.0);
  for (double m : {0.0, 1.9, 2.3, -2.05}) {
    const Vec<double> mean = Vec<double>::Constant(1, m);
    const int K = 200000;
    const double h = 4.0 / K;
    double total = 0;
    for (int k = 0; k < K; ++k) {  // midpoint rule
      const Vec<double> a = Vec<double>::Constant(1, -2.0 + (k + 0.5) * h);
      total += std::exp(clipped_gaussian_log_prob(a, mean, 0.3, lo, hi)) * h;
    }
    total += std::exp(clipped_gaussian_log_prob(lo, mean, 0.3, lo, hi)) +
             std::exp(clipped_gaussian_log_prob(hi, mean, 0.3, lo, hi));
    CHECK(total == Approx(1.0).epsilon(1e-6));
  }
  CHECK(uniform_log_prob(lo, hi) == Approx(-std::log(4.0)));
  CHECK_THROWS_AS(clipped_gaussian_log_prob(lo, lo, 0.0, lo, hi), InvalidArgument);
}

TEST_CASE("collect_dataset: Pendulum log-probs follow the epsilon-uniform clipped-Gaussian mix",
          "[collect][d4rl]") {
  const double sigma = 0.2;
  const Dataset med = pendulum(DatasetKind::Medium, 600, sigma);
  REQUIRE(has(med, "infos/action_log_probs"));
  const NdArray& lp = med.extras().at("infos/action_log_probs");
  CHECK(lp.dtype == DType::Float32);
  REQUIRE(lp.shape == std::vector<std::size_t>{600});
  CHECK(med.extras().at("metadata/algorithm").text == "scripted");
  CHECK(med.extras().at("metadata/policy/output_distribution").text ==
        "epsilon_uniform_clipped_gaussian");
  const double eps = med.extras().at("metadata/policy/epsilon").as_double(0);
  CHECK(eps > 0.0);
  CHECK(eps < 1.0);
  CHECK(med.extras().at("metadata/policy/action_std").as_double(0) == sigma);
  PendulumExpert mean_policy;  // noise-free: the mean of the behaviour's Gaussian part
  Index on_bound = 0;
  for (Index t = 0; t < med.size(); ++t) {
    const Vec<double> s = med.observations().row(t).transpose().cast<double>();
    const double a = med.actions()(t, 0);
    const double m = mean_policy(s)[0];
    const bool bound = a <= -2.0 || a >= 2.0;
    on_bound += bound;
    const double p = (bound ? 0.0 : eps / 4.0) + (1 - eps) * std::exp(log_f(a, m, sigma, -2, 2));
    REQUIRE(lp.as_double(static_cast<std::size_t>(t)) == Approx(std::log(p)).margin(2e-4));
  }
  CHECK(on_bound > 0);  // energy pumping saturates the torque: the atoms are exercised

  const Dataset rnd = pendulum(DatasetKind::Random, 300);
  REQUIRE(has(rnd, "infos/action_log_probs"));
  for (std::size_t t = 0; t < 300; ++t)
    REQUIRE(rnd.extras().at("infos/action_log_probs").as_double(t) ==
            static_cast<float>(-std::log(4.0)));
  CHECK_FALSE(has(rnd, "metadata/algorithm"));  // D4RL's random files carry no metadata

  const Dataset mix = pendulum(DatasetKind::MediumExpert, 800);
  CHECK(has(mix, "infos/action_log_probs"));
  CHECK_FALSE(has(mix, "metadata/algorithm"));
  const Dataset rep = pendulum(DatasetKind::MediumReplay, 800);
  CHECK(has(rep, "infos/action_log_probs"));
  CHECK(rep.extras().at("metadata/algorithm").text == "scripted");
  CHECK_FALSE(has(rep, "metadata/policy/output_distribution"));
  const Dataset exp = pendulum(DatasetKind::Expert, 400);
  CHECK(exp.extras().at("metadata/policy/epsilon").as_double(0) == 0.0);
  // σ = 0: a deterministic expert has no density, so no log-prob key.
  const Dataset det = pendulum(DatasetKind::Expert, 400, 0.0);
  CHECK_FALSE(has(det, "infos/action_log_probs"));
  CHECK(det.extras().at("metadata/policy/output_distribution").text == "epsilon_uniform_clipped");
}

TEST_CASE("write_d4rl/read_d4rl: collected infos and metadata survive bit-exact",
          "[collect][d4rl]") {
  const Dataset d = pendulum(DatasetKind::Medium, 500);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("synthrl_test_collect_" + std::to_string(::getpid()) + ".hdf5"))
                               .string();
  write_d4rl(path, d);
  const Dataset r = read_d4rl(path);
  std::filesystem::remove(path);
  REQUIRE(r.extras().size() == d.extras().size());
  for (const auto& [key, arr] : d.extras()) {
    INFO(key);
    REQUIRE(has(r, key));
    CHECK(r.extras().at(key).dtype == arr.dtype);
    CHECK(r.extras().at(key).shape == arr.shape);
    CHECK(r.extras().at(key).bytes == arr.bytes);
    CHECK(r.extras().at(key).text == arr.text);
  }
  for (const char* k : {"infos/qpos", "infos/qvel", "infos/action_log_probs", "metadata/iteration"})
    CHECK(has(r, k));
}

#ifdef SYNTHRL_HAVE_MUJOCO
TEST_CASE("collect_dataset: ARS data carry the folded linear policy and its log-probs",
          "[collect][d4rl][mujoco]") {
  auto make = [] { return make_env("hopper"); };
  CollectConfig c = config(DatasetKind::Medium, 400, 0.1);
  c.expert_target = 60;  // medium = 20: within the first evaluations
  c.ars.directions = 4;
  c.ars.top = 4;
  c.eval_every = 1;
  c.eval_episodes = 1;
  c.max_iterations = 6;
  c.max_seconds = 0;
  CollectReport rep;
  const Dataset m = collect_dataset(make, "hopper", c, &rep);
  REQUIRE(rep.medium_policy.has_value());
  const auto& x = m.extras();
  CHECK(x.at("metadata/algorithm").text == "ARS");
  const auto it = static_cast<Index>(x.at("metadata/iteration").as_double(0));
  CHECK(it >= 1);
  CHECK(it <= rep.ars_iterations);
  CHECK(x.at("metadata/policy/nonlinearity").text == "none");
  CHECK(x.at("metadata/policy/output_distribution").text == "clipped_gaussian");
  const NdArray &w = x.at("metadata/policy/last_fc/weight"),
                &b = x.at("metadata/policy/last_fc/bias");
  const NdArray& ls = x.at("metadata/policy/last_fc_log_std/bias");
  REQUIRE(w.shape == std::vector<std::size_t>{3, 11});
  REQUIRE(b.shape == std::vector<std::size_t>{3});
  CHECK(ls.as_double(0) == Approx(std::log(0.1)));
  const LinearPolicy& p = *rep.medium_policy;
  const NdArray& lp = x.at("infos/action_log_probs");
  for (Index t = 0; t < m.size(); ++t) {
    const Vec<double> s = m.observations().row(t).transpose().cast<double>();
    const Vec<double> ars = p.weights() * (s - p.obs_mean()).cwiseProduct(p.obs_inv_std());
    double want = 0;
    for (Index i = 0; i < 3; ++i) {
      double fc = b.as_double(static_cast<std::size_t>(i));
      for (Index j = 0; j < 11; ++j) fc += w.as_double(static_cast<std::size_t>(i * 11 + j)) * s[j];
      REQUIRE(fc == Approx(ars[i]).margin(1e-9));
      want += log_f(m.actions()(t, i), fc, std::exp(ls.as_double(0)), p.action_low()[i],
                    p.action_high()[i]);
    }
    REQUIRE(lp.as_double(static_cast<std::size_t>(t)) == Approx(want).margin(1e-3));
  }
  // The replay buffer: deterministic ARS rollouts have no density, so no log-prob key.
  c.kind = DatasetKind::MediumReplay;
  const Dataset r = collect_dataset(make, "hopper", c);
  CHECK_FALSE(has(r, "infos/action_log_probs"));
  CHECK(r.extras().at("metadata/algorithm").text == "ARS");
  CHECK_FALSE(has(r, "metadata/policy/last_fc/weight"));
}
#endif
