// Decision Transformer pieces: trajectories, the window sampler's padding rules and length
// weighting, trainer determinism, evaluation, transfer and bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/env/pendulum.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/gpt_lm.hpp"

using namespace synthrl;

namespace {

// Three trajectories of lengths 2, 5 (timeout) and 3 (terminal), S = 2, A = 1.
struct Toy {
  Mat<double> obs{10, 2}, act{10, 1};
  std::vector<double> rew;
  std::vector<std::uint8_t> term, tout;
  Toy() {
    for (Index i = 0; i < 10; ++i) {
      obs(i, 0) = static_cast<double>(i);
      obs(i, 1) = static_cast<double>(i * i) * 0.1;
      act(i, 0) = 0.05 * static_cast<double>(i);
      rew.push_back(static_cast<double>(i + 1));
    }
    term = {0, 1, 0, 0, 0, 0, 0, 0, 0, 1};
    tout = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0};
  }
  DtTrajectories<double> data(double scale = 10.0) const {
    return DtTrajectories<double>(obs, act, rew, term, tout, scale);
  }
};

DtModelConfig tiny_model(Index S, Index A, Index T = 16) {
  DtModelConfig mc;
  mc.state_dim = S;
  mc.act_dim = A;
  mc.max_timestep = T;
  mc.gpt.n_embd = 8;
  mc.gpt.n_layer = 1;
  mc.gpt.n_head = 2;
  return mc;
}

}  // namespace

TEST_CASE("DtTrajectories: boundaries, scaled returns-to-go, timesteps and normalisation", "[dt]") {
  const Toy toy;
  const auto d = toy.data(10.0);
  REQUIRE(d.num_trajectories() == 3);
  CHECK(d.length(0) == 2);
  CHECK(d.length(1) == 5);
  CHECK(d.length(2) == 3);
  CHECK(d.max_length() == 5);
  // RTG of step 2 (start of trajectory 1) = (3 + 4 + 5 + 6 + 7) / 10.
  CHECK(d.rtg()(2) == Approx(2.5));
  CHECK(d.rtg()(6) == Approx(0.7));
  CHECK(d.rtg()(0) == Approx(0.3));
  CHECK(d.timesteps()[4] == 2);
  CHECK(d.timesteps()[7] == 0);
  CHECK(d.trajectory_return(2) == Approx(27.0));
  CHECK(d.trajectory_of(6) == 1);
  CHECK(d.trajectory_of(7) == 2);
  // mean 4.5, population std of 0..9 = sqrt(8.25), plus 1e-6.
  CHECK(d.state_mean()(0) == Approx(4.5));
  CHECK(d.state_std()(0) == Approx(std::sqrt(8.25) + 1e-6));
  CHECK(d.states()(0, 0) == Approx(-4.5 / (std::sqrt(8.25) + 1e-6)));
  CHECK(d.pad_state()(0) == Approx(d.states()(0, 0)));  // zero state normalised
}

TEST_CASE("DtTrajectories: mismatched sizes and non-finite values are rejected", "[dt]") {
  Toy toy;
  std::vector<double> short_rew(toy.rew.begin(), toy.rew.end() - 1);
  CHECK_THROWS_AS(DtTrajectories<double>(toy.obs, toy.act, short_rew, toy.term, toy.tout, 10.0),
                  InvalidArgument);
  toy.obs(3, 1) = std::nan("");
  CHECK_THROWS_AS(toy.data(), DataError);
  Toy ok;
  CHECK_THROWS_AS(ok.data(0.0), InvalidArgument);
}

TEST_CASE(
    "LengthWeightedWindows: left padding with -mean/std states, -10 actions, zero RTG and mask",
    "[dt]") {
  const Toy toy;
  const auto d = toy.data();
  DtBatch<double> b;
  b.resize(2, 4, 2, 1);
  fill_window(d, 6, 0, b);  // last step of trajectory 1: 1 real step, 3 padded
  fill_window(d, 2, 1, b);  // start of trajectory 1: 4 real steps
  for (Index k = 0; k < 3; ++k) {
    CHECK(b.mask(k) == 0.0);
    CHECK(b.actions(k, 0) == -10.0);
    CHECK(b.rtg(k, 0) == 0.0);
    CHECK(b.timesteps[static_cast<std::size_t>(k)] == 0);
    CHECK(b.states.row(k) == d.pad_state());
  }
  CHECK(b.mask(3) == 1.0);
  CHECK(b.timesteps[3] == 4);
  CHECK(b.states.row(3) == d.states().row(6));
  CHECK(b.rtg(3, 0) == Approx(0.7));
  for (Index k = 4; k < 8; ++k) CHECK(b.mask(k) == 1.0);
  CHECK(b.timesteps[4] == 0);
  CHECK(b.timesteps[7] == 3);
  CHECK(b.actions(7, 0) == Approx(0.25));
}

TEST_CASE("LengthWeightedWindows: trajectories are drawn in proportion to their length", "[dt]") {
  const Toy toy;
  const auto d = toy.data();
  LengthWeightedWindows s;
  DtBatch<double> b;
  std::vector<double> count(3, 0.0);
  Rng rng(4);
  const Index draws = 20000;
  s.sample(d, draws, 1, rng, b);
  for (Index i = 0; i < draws; ++i) {
    // K = 1: each window is one real step; identify its trajectory by its (unique) state.
    for (Index g = 0; g < d.size(); ++g)
      if (b.states.row(i) == d.states().row(g))
        count[static_cast<std::size_t>(d.trajectory_of(g))] += 1;
  }
  double chi2 = 0;
  for (Index e = 0; e < 3; ++e) {
    const double expect = static_cast<double>(draws) * static_cast<double>(d.length(e)) / 10.0;
    chi2 += (count[static_cast<std::size_t>(e)] - expect) *
            (count[static_cast<std::size_t>(e)] - expect) / expect;
  }
  CHECK(chi2 < 13.8);  // chi-square, 2 degrees of freedom, p = 0.001
}

TEST_CASE("DtTrainer: the same seed gives bit-identical parameters, another seed does not",
          "[dt]") {
  const Toy toy;
  const auto d = toy.data();
  auto run = [&](std::uint64_t seed) {
    Rng rng(1);
    PretrainedDt<double> m(tiny_model(2, 1), rng);
    DtTrainConfig tc;
    tc.batch = 4;
    tc.context = 3;
    tc.warmup = 2;
    tc.lr = 1e-2;
    tc.seed = seed;
    AdamW<double> opt = make_dt_optimizer(m, tc);
    DtTrainer<PretrainedDt<double>> t(m, opt, tc);
    for (int k = 0; k < 4; ++k) t.step(d);
    Mat<double> w = m.tokens().embed_action().weight();
    return w;
  };
  const Mat<double> a = run(3), b = run(3), c = run(4);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("DtTrainer: training on one window drives the masked action error down", "[dt]") {
  const Toy toy;
  const auto d = toy.data();
  Rng rng(2);
  BaselineDt<double> m(tiny_model(2, 1), rng);
  DtTrainConfig tc;
  tc.batch = 8;
  tc.context = 3;
  tc.warmup = 1;
  tc.lr = 3e-3;
  tc.clip_norm = 1.0;
  AdamW<double> opt = make_dt_optimizer(m, tc);
  DtTrainer<BaselineDt<double>> t(m, opt, tc);
  const double first = t.step(d);
  double last = first;
  for (int k = 0; k < 200; ++k) last = t.step(d);
  CHECK(last < 0.2 * first);
}

TEST_CASE("evaluate_dt: conditioned Pendulum episodes are deterministic for a seed", "[dt]") {
  Rng rng(3);
  PretrainedDt<double> m(tiny_model(3, 1, 256), rng);
  Pendulum env;
  const Vec<double> mean = Vec<double>::Zero(3), std = Vec<double>::Ones(3);
  const Vec<double> scale = Vec<double>::Constant(1, 2.0);
  const DtEvalResult a = evaluate_dt(m, env, mean, std, 5, -150.0, 100.0, 2, 9, scale);
  const DtEvalResult b = evaluate_dt(m, env, mean, std, 5, -150.0, 100.0, 2, 9, scale);
  REQUIRE(a.returns.size() == 2);
  CHECK(a.lengths[0] == 200);
  CHECK(a.returns == b.returns);
  CHECK(a.mean_return == Approx((a.returns[0] + a.returns[1]) / 2));
  CHECK(a.returns[0] < 0.0);
  // A horizon longer than the timestep table is refused.
  PretrainedDt<double> small(tiny_model(3, 1, 100), rng);
  CHECK_THROWS_AS(evaluate_dt(small, env, mean, std, 5, -150.0, 100.0, 1, 9), InvalidArgument);
}

TEST_CASE("GptLm: bad input gives clear exceptions", "[dt]") {
  GptLmConfig lc;
  lc.vocab = 5;
  lc.positions = 4;
  lc.gpt.n_embd = 8;
  lc.gpt.n_layer = 1;
  Rng rng(1);
  GptLm<double> lm(lc, rng);
  TokenMat too_long = TokenMat::Zero(2, 5);
  CHECK_THROWS_AS(lm.loss(too_long), InvalidArgument);
  CHECK_THROWS_WITH(lm.loss(too_long), Catch::Contains("context 4"));
  TokenMat bad = TokenMat::Zero(2, 4);
  bad(1, 2) = 5;
  CHECK_THROWS_AS(lm.loss(bad), OutOfRange);
  TokenMat ok = TokenMat::Zero(2, 4), tgt = TokenMat::Zero(2, 4);
  tgt(0, 0) = -1;
  CHECK_THROWS_AS(lm.loss(ok, &tgt), OutOfRange);
  TokenMat one = TokenMat::Zero(2, 1);
  CHECK_THROWS_AS(lm.loss(one), InvalidArgument);  // nothing to predict
  GptLmConfig bad_cfg = lc;
  bad_cfg.gpt.n_head = 3;
  CHECK_THROWS_AS(GptLm<double>(bad_cfg, rng), InvalidArgument);
}

TEST_CASE("transfer_lm_to_dt: copies blocks, ln_f and wpe; refuses another shape", "[dt]") {
  GptLmConfig lc;
  lc.vocab = 7;
  lc.positions = 16;
  lc.gpt.n_embd = 8;
  lc.gpt.n_layer = 2;
  lc.gpt.n_head = 2;
  Rng rng(5);
  GptLm<double> lm(lc, rng);
  PretrainedDt<double> dt(dt_config_from_lm(lc, 3, 2), rng);
  transfer_lm_to_dt(lm, dt);
  CHECK(dt.tokens().timestep().weight() == lm.wpe().weight());
  std::vector<Mat<double>> a, b;
  lm.stack().visit_params([&](std::string_view, auto& v, auto&) {
    a.emplace_back(Eigen::Map<Mat<double>>(v.data(), v.rows(), v.cols()));
  });
  dt.transformer().visit_params([&](std::string_view, auto& v, auto&) {
    b.emplace_back(Eigen::Map<Mat<double>>(v.data(), v.rows(), v.cols()));
  });
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i] == b[i]);
  CHECK(dt_config_from_lm(lc, 3, 2).gpt.resid_pdrop == 0.2);
  // Another width, another depth, another table size: refused with the tensor's name.
  DtModelConfig wide = dt_config_from_lm(lc, 3, 2);
  wide.gpt.n_embd = 16;
  PretrainedDt<double> w(wide, rng);
  CHECK_THROWS_AS(transfer_lm_to_dt(lm, w), InvalidArgument);
  DtModelConfig deep = dt_config_from_lm(lc, 3, 2);
  deep.gpt.n_layer = 3;
  PretrainedDt<double> dp(deep, rng);
  CHECK_THROWS_WITH(transfer_lm_to_dt(lm, dp), Catch::Contains("h.2"));
  DtModelConfig table = dt_config_from_lm(lc, 3, 2);
  table.max_timestep = 1000;
  PretrainedDt<double> tb(table, rng);
  CHECK_THROWS_WITH(transfer_lm_to_dt(lm, tb), Catch::Contains("wpe"));
}

TEST_CASE("DecisionTransformer: timesteps outside the table are out of range", "[dt]") {
  Rng rng(6);
  BaselineDt<double> m(tiny_model(2, 1, 10), rng);
  DtBatch<double> b;
  b.resize(1, 2, 2, 1);
  b.states.setZero();
  b.actions.setZero();
  b.rtg.setZero();
  b.mask.setOnes();
  b.timesteps = {3, 10};
  CHECK_THROWS_AS(m.forward(b), OutOfRange);
  b.timesteps = {3, 4};
  CHECK(m.forward(b).rows() == 2);
  DtBatch<double> wrong;
  wrong.resize(1, 2, 3, 1);  // state_dim 3 for a model of 2
  wrong.timesteps = {0, 1};
  wrong.mask.setOnes();
  CHECK_THROWS_AS(m.forward(wrong), InvalidArgument);
}

TEST_CASE(
    "Dropout lanes: two lanes draw exactly the single-lane mask and end at the same Rng state",
    "[dt][threads]") {
  Mat<double> x = Mat<double>::Ones(5 * 4, 3);  // 5 sequences x 4 rows, sequence-major
  Rng one(7, 1);
  Dropout<double> d(0.3);
  d.train(one);
  const Mat<double> full = d.forward(x);
  Rng a(7, 1), b(7, 1);
  Dropout<double> d0(0.3), d1(0.3);
  d0.train(a, SequenceLane{0, 2, 3});
  d1.train(b, SequenceLane{2, 3, 0});
  const Mat<double> m0 = d0.forward(x.topRows(8)), m1 = d1.forward(x.bottomRows(12));
  CHECK(m0 == full.topRows(8));
  CHECK(m1 == full.bottomRows(12));
  const std::uint64_t next = one.bits();
  CHECK(a.bits() == next);
  CHECK(b.bits() == next);
  Dropout<double> bad(0.3);
  Rng r;
  bad.train(r, SequenceLane{0, 7, 0});
  CHECK_THROWS_AS(bad.forward(x), InvalidArgument);  // 60 elements are not 7 equal sequences
  CHECK_THROWS_AS(bad.train(r, SequenceLane{-1, 1, 0}), InvalidArgument);
}

TEST_CASE("DtTrainer: 2 threads (a replica on half the batch) match 1 thread to rounding",
          "[dt][threads]") {
  const Toy toy;
  const auto d = toy.data();
  auto run = [&](int threads) {
    Rng rng(1);
    PretrainedDt<double> m(tiny_model(2, 1), rng);
    DtTrainConfig tc;
    tc.batch = 5;  // odd: halves of 2 and 3 sequences
    tc.context = 3;
    tc.warmup = 2;
    tc.lr = 1e-2;
    tc.seed = 11;
    tc.threads = threads;
    AdamW<double> opt = make_dt_optimizer(m, tc);
    DtTrainer<PretrainedDt<double>> t(m, opt, tc);
    std::vector<double> losses;
    for (int k = 0; k < 4; ++k) losses.push_back(t.step(d));
    std::vector<double> flat;
    for (const auto& p : collect_params<double>(m))
      for (Index i = 0; i < p.size(); ++i) flat.push_back(p.value[i]);
    losses.push_back(static_cast<double>(t.dropout_rng().bits() >> 11));
    return std::pair{losses, flat};
  };
  const auto [l1, p1] = run(1);
  const auto [l2, p2] = run(2);
  const auto [l2b, p2b] = run(2);
  REQUIRE(p1.size() == p2.size());
  for (std::size_t k = 0; k < l1.size(); ++k) CHECK(l2[k] == Approx(l1[k]).epsilon(1e-12));
  double worst = 0;
  for (std::size_t i = 0; i < p1.size(); ++i)
    worst = std::max(worst, std::abs(p1[i] - p2[i]) / std::max(1e-3, std::abs(p1[i])));
  CHECK(worst < 1e-10);
  CHECK(p2 == p2b);  // a fixed thread count is bit-reproducible
  CHECK(l2 == l2b);
}

TEST_CASE("NextTokenTrainer: 2 threads (a replica on half the batch) match 1 thread to rounding",
          "[dt][threads]") {
  GptLmConfig lc;
  lc.vocab = 7;
  lc.positions = 6;
  lc.gpt.n_embd = 8;
  lc.gpt.n_layer = 2;
  lc.gpt.n_head = 2;
  lc.gpt.resid_pdrop = 0.2;  // dropout active in every layer
  Rng data_rng(5);
  TokenMat tokens(5, 6), targets(5, 6);
  for (Index i = 0; i < tokens.size(); ++i) {
    tokens.data()[i] = static_cast<std::int32_t>(data_rng.below(7));
    targets.data()[i] = static_cast<std::int32_t>(data_rng.below(7));
  }
  auto run = [&](int threads, bool with_targets) {
    Rng rng(1);
    GptLm<double> lm(lc, rng);
    NextTokenConfig nc;
    nc.lr = 1e-2;
    nc.seed = 4;
    nc.threads = threads;
    AdamW<double> opt = make_pretrain_optimizer(lm, nc);
    NextTokenTrainer<double> t(lm, opt, nc, LrSchedule::warmup_constant(2));
    std::vector<double> out;
    for (int k = 0; k < 3; ++k) out.push_back(t.step(tokens, with_targets ? &targets : nullptr));
    for (const auto& p : collect_params<double>(lm))
      for (Index i = 0; i < p.size(); ++i) out.push_back(p.value[i]);
    out.push_back(static_cast<double>(t.dropout_rng().bits() >> 11));
    return out;
  };
  for (bool with_targets : {false, true}) {
    const auto a = run(1, with_targets), b = run(2, with_targets), c = run(2, with_targets);
    REQUIRE(a.size() == b.size());
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, std::abs(a[i] - b[i]) / std::max(1e-3, std::abs(a[i])));
    CHECK(worst < 1e-10);
    CHECK(b == c);
  }
}
