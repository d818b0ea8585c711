// evaluate_dt's bookkeeping against a trajectory computed by hand: what the model is fed at
// every step (normalised states, its own earlier actions with a zero placeholder for the current
// one, returns-to-go after each reward, timesteps, left padding and mask), what the env receives,
// and the returns and lengths it reports (docs/reference.md section 3, `evaluate_episode_rtg`).
#include <catch2/catch.hpp>

#include <cstdint>
#include <span>
#include <vector>

#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"

using namespace synthrl;

namespace {

constexpr Index kK = 4, kEnd = 6;  // context; the env terminates after 6 steps

/// obs_t = (t, 10 - 2t); r_t = 1 + t + 10 a_t with a_t the action the env received; the episode
/// terminates after kEnd steps (horizon 20).
struct LedgerEnv {
  Index t = 0;
  std::vector<double> received;  // every action the env got
  Index obs_dim() const { return 2; }
  Index act_dim() const { return 1; }
  Index max_steps() const { return 20; }
  Vec<double> action_low() const { return Vec<double>::Constant(1, -5.0); }
  Vec<double> action_high() const { return Vec<double>::Constant(1, 5.0); }
  Vec<double> obs() const {
    Vec<double> o(2);
    o << static_cast<double>(t), 10.0 - 2.0 * static_cast<double>(t);
    return o;
  }
  Vec<double> reset(std::uint64_t) {
    t = 0;
    return obs();
  }
  StepResult step(std::span<const double> a) {
    received.push_back(a[0]);
    StepResult r;
    r.reward = 1.0 + static_cast<double>(t) + 10.0 * a[0];
    ++t;
    r.obs = obs();
    r.terminated = t == kEnd;
    return r;
  }
};

/// Records every batch; answers 0.1 (t + 1) at every row, t = the last row's timestep.
struct SpyModel {
  using Scalar = double;
  DtModelConfig cfg;
  bool eval_mode = false;
  std::vector<DtBatch<double>> seen;
  Mat<double> out;
  SpyModel() {
    cfg.state_dim = 2;
    cfg.act_dim = 1;
    cfg.max_timestep = 20;
  }
  const DtModelConfig& config() const { return cfg; }
  void eval() { eval_mode = true; }
  const Mat<double>& forward(const DtBatch<double>& b) {
    seen.push_back(b);
    const double t = b.timesteps.back();
    out.setConstant(b.B * b.K, 1, 0.1 * (t + 1.0));
    return out;
  }
};

double model_action(Index t) { return 0.1 * static_cast<double>(t + 1); }

}  // namespace

TEST_CASE("evaluate_dt: feeds the model the hand-computed history at every step", "[dt]") {
  SpyModel model;
  LedgerEnv env;
  Vec<double> mean(2), std(2), scale(1);
  mean << 1.0, 2.0;
  std << 2.0, 4.0;
  scale << 2.0;  // the env receives 2 x the model's action
  const double target = 100.0, rtg_scale = 10.0;
  const DtEvalResult res = evaluate_dt(model, env, mean, std, kK, target, rtg_scale, 2, 7, scale);
  CHECK(model.eval_mode);
  REQUIRE(model.seen.size() == static_cast<std::size_t>(2 * kEnd));
  // By hand: the env gets a_t = 2 * 0.1 (t + 1), so r_t = 1 + t + 2 (t + 1) = 3t + 3.
  auto reward = [](Index t) { return 3.0 * static_cast<double>(t) + 3.0; };
  double ret = 0;
  for (Index t = 0; t < kEnd; ++t) ret += reward(t);
  REQUIRE(res.returns.size() == 2);
  CHECK(res.returns[0] == Approx(ret).epsilon(1e-12));  // 63
  CHECK(res.returns[1] == Approx(ret).epsilon(1e-12));
  CHECK(res.mean_return == Approx(ret).epsilon(1e-12));
  CHECK(res.lengths == std::vector<Index>{kEnd, kEnd});
  for (Index t = 0; t < 2 * kEnd; ++t)
    CHECK(env.received[static_cast<std::size_t>(t)] ==
          Approx(2.0 * model_action(t % kEnd)).epsilon(1e-15));

  for (Index call = 0; call < 2 * kEnd; ++call) {
    const Index t = call % kEnd;  // step within the episode
    const DtBatch<double>& b = model.seen[static_cast<std::size_t>(call)];
    REQUIRE(b.B == 1);
    REQUIRE(b.K == kK);
    const Index n = std::min(kK, t + 1), pad = kK - n;
    for (Index k = 0; k < kK; ++k) {
      INFO("step " << t << ", row " << k);
      const auto uk = static_cast<std::size_t>(k);
      if (k < pad) {  // left padding: zeros, masked
        CHECK(b.mask(k) == 0.0);
        CHECK(b.timesteps[uk] == 0);
        CHECK(b.rtg(k, 0) == 0.0);
        CHECK(b.states.row(k).cwiseAbs().maxCoeff() == 0.0);
        CHECK(b.actions(k, 0) == 0.0);
        continue;
      }
      const Index s = t - (kK - 1 - k);  // the step this row holds
      double rtg = target;
      for (Index i = 0; i < s; ++i) rtg -= reward(i);
      CHECK(b.mask(k) == 1.0);
      CHECK(b.timesteps[uk] == s);
      CHECK(b.rtg(k, 0) == Approx(rtg / rtg_scale).epsilon(1e-12));
      CHECK(b.states(k, 0) == Approx((static_cast<double>(s) - 1.0) / 2.0).margin(1e-15));
      CHECK(b.states(k, 1) ==
            Approx((10.0 - 2.0 * static_cast<double>(s) - 2.0) / 4.0).margin(1e-15));
      // Earlier steps hold the model's own (unscaled) outputs; the current step a zero.
      CHECK(b.actions(k, 0) == Approx(s < t ? model_action(s) : 0.0).margin(1e-15));
    }
  }
}

TEST_CASE("evaluate_dt: stops at the horizon and checks its inputs", "[dt]") {
  SpyModel model;
  LedgerEnv env;
  Vec<double> mean = Vec<double>::Zero(2), std = Vec<double>::Ones(2);
  // The horizon must fit the model's timestep table.
  model.cfg.max_timestep = 10;
  CHECK_THROWS_AS(evaluate_dt(model, env, mean, std, kK, 1.0, 1.0, 1, 0), InvalidArgument);
  model.cfg.max_timestep = 20;
  CHECK_THROWS_AS(evaluate_dt(model, env, Vec<double>::Zero(3), std, kK, 1.0, 1.0, 1, 0),
                  InvalidArgument);
  CHECK_THROWS_AS(evaluate_dt(model, env, mean, std, 0, 1.0, 1.0, 1, 0), InvalidArgument);
  CHECK_THROWS_AS(evaluate_dt(model, env, mean, std, kK, 1.0, 0.0, 1, 0), InvalidArgument);
  CHECK(model.seen.empty());
}
