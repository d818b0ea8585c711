// GPT LM and Decision Transformer against the PyTorch float64 oracle (tools/dt_oracle.py) and
// finite-difference gradient checks of the full losses, in double.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "golden.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/nn/gpt_lm.hpp"

using namespace synthrl;
using dt_test::Golden;
using dt_test::rel_err;

namespace {

GptConfig tiny_gpt(const Mat<double>& cfg, Index c0) {
  GptConfig g;
  g.n_embd = static_cast<Index>(cfg(0, c0));
  g.n_layer = static_cast<Index>(cfg(0, c0 + 1));
  g.n_head = static_cast<Index>(cfg(0, c0 + 2));
  g.n_inner = static_cast<Index>(cfg(0, c0 + 4));
  g.attn_pdrop = g.resid_pdrop = 0.0;
  return g;
}

template <class Module>
void load(Module& m, const Golden& g, const std::string& prefix) {
  m.visit_params([&](std::string_view name, auto& value, auto&) {
    const Mat<double>& src = g[prefix + std::string(name)];
    REQUIRE(src.size() == value.size());
    for (Index i = 0; i < value.size(); ++i) value.data()[i] = src.data()[i];
  });
}

template <class Module>
double worst_vs(Module& m, const Golden& g, const std::string& prefix, bool grads) {
  double worst = 0;
  m.visit_params([&](std::string_view name, auto& value, auto& grad) {
    const Mat<double>& want = g[prefix + std::string(name)];
    const auto& have = grads ? grad : value;
    Mat<double> h = Eigen::Map<const Mat<double>>(have.data(), want.rows(), want.cols());
    const double e = rel_err(h, want);
    INFO(prefix << name << " rel err " << e);
    CHECK(e < 1e-9);
    worst = std::max(worst, e);
  });
  return worst;
}

TokenMat tokens_of(const Mat<double>& m) { return m.cast<std::int32_t>(); }

DtBatch<double> batch_of(const Golden& g, int step, Index K) {
  const std::string p = "step" + std::to_string(step) + ".";
  DtBatch<double> b;
  const Mat<double>& s = g[p + "states"];
  const Mat<double>& a = g[p + "actions"];
  const Index B = s.rows(), S = s.cols() / K, A = a.cols() / K;
  b.resize(B, K, S, A);
  b.states = Eigen::Map<const Mat<double>>(s.data(), B * K, S);
  b.actions = Eigen::Map<const Mat<double>>(a.data(), B * K, A);
  b.rtg = Eigen::Map<const Mat<double>>(g[p + "rtg"].data(), B * K, 1);
  for (Index i = 0; i < B * K; ++i) {
    b.timesteps[static_cast<std::size_t>(i)] =
        static_cast<std::int32_t>(g[p + "timesteps"].data()[i]);
    b.mask(i) = g[p + "mask"].data()[i];
  }
  return b;
}

}  // namespace

TEST_CASE("GptLm: logits, gradients and two transformers.AdamW updates match PyTorch",
          "[dt][oracle]") {
  Golden g("gpt_step.txt");
  const Mat<double>& cfg = g["config"];
  GptLmConfig lc;
  lc.vocab = static_cast<Index>(cfg(0, 0));
  lc.positions = static_cast<Index>(cfg(0, 4));
  lc.gpt = tiny_gpt(cfg, 1);
  lc.embd_pdrop = 0.0;
  Rng rng(1);
  GptLm<double> lm(lc, rng);
  load(lm, g, "init.");
  NextTokenConfig nc;
  nc.weight_decay = g.scalar("weight_decay");
  AdamW<double> opt = make_pretrain_optimizer(lm, nc);
  for (int step = 0; step < 2; ++step) {
    const std::string p = "step" + std::to_string(step) + ".";
    const TokenMat tok = tokens_of(g[p + "tokens"]);
    if (step == 0) {
      CHECK(rel_err(lm.forward(tok), g["step0.logits"]) < 1e-10);
    }
    lm.zero_grad();
    const double loss = lm.loss(tok);
    CHECK(loss == Approx(g.scalar(p + "loss")).epsilon(1e-12));
    if (step == 0) worst_vs(lm, g, "step0.grad.", true);
    opt.set_lr(g["lrs"](0, step));
    opt.step();
  }
  CHECK(worst_vs(lm, g, "final.", false) < 1e-9);
}

TEST_CASE(
    "Decision Transformer: pre-trained transfer, tied head and two clipped AdamW updates match "
    "PyTorch",
    "[dt][oracle]") {
  Golden gg("gpt_step.txt");
  Golden g("dt_pretrained.txt");
  const Mat<double>& gcfg = gg["config"];
  GptLmConfig lc;
  lc.vocab = static_cast<Index>(gcfg(0, 0));
  lc.positions = static_cast<Index>(gcfg(0, 4));
  lc.gpt = tiny_gpt(gcfg, 1);
  lc.embd_pdrop = 0.0;
  Rng rng(2);
  GptLm<double> lm(lc, rng);
  load(lm, gg, "init.");
  const Mat<double>& cfg = g["config"];
  const Index S = static_cast<Index>(cfg(0, 5)), A = static_cast<Index>(cfg(0, 6)),
              K = static_cast<Index>(cfg(0, 7));
  DtModelConfig mc = dt_config_from_lm(lc, S, A);
  mc.gpt.attn_pdrop = mc.gpt.resid_pdrop = mc.embd_pdrop = 0.0;
  PretrainedDt<double> dt(mc, rng);
  transfer_lm_to_dt(lm, dt);
  // The new embeddings come from the oracle; the transferred tensors must already agree.
  dt.tokens().visit_params([&](std::string_view name, auto& value, auto&) {
    if (name == "embed_timestep.weight") {
      CHECK(rel_err(value, g["init.embed_timestep.weight"]) == 0.0);
      return;
    }
    const Mat<double>& src = g["init." + std::string(name)];
    for (Index i = 0; i < value.size(); ++i) value.data()[i] = src.data()[i];
  });
  dt.transformer().visit_params([&](std::string_view name, auto& value, auto&) {
    Mat<double> v = Eigen::Map<const Mat<double>>(value.data(), value.rows(), value.cols());
    CHECK(rel_err(v, g["init.transformer." + std::string(name)]) == 0.0);
  });
  DtTrainConfig tc;
  tc.lr = 6e-3;
  tc.warmup = 3;
  tc.weight_decay = g.scalar("weight_decay");
  tc.eps = g.scalar("eps");
  tc.double_update_timestep = true;
  AdamW<double> opt = make_dt_optimizer(dt, tc);
  DtTrainer<PretrainedDt<double>> trainer(dt, opt, tc);
  for (int step = 0; step < 2; ++step) {
    const std::string p = "step" + std::to_string(step) + ".";
    const DtBatch<double> b = batch_of(g, step, K);
    if (step == 0) {
      // Only unpadded rows: HF's fully padded rows also see future keys (nn attention docs).
      const Mat<double>& pred = dt.forward(b);
      const Mat<double>& want = g["step0.pred"];
      for (Index i = 0; i < pred.rows(); ++i)
        if (b.mask(i) != 0) CHECK(rel_err(pred.row(i), want.row(i)) < 1e-10);
    }
    const double loss = trainer.step(b);
    CHECK(loss == Approx(g.scalar(p + "loss")).epsilon(1e-12));
    CHECK(trainer.last_grad_norm() == Approx(g.scalar(p + "grad_norm")).epsilon(1e-10));
    CHECK(opt.lr() == Approx(g["lrs"](0, step)).epsilon(1e-14));
    if (step == 0) worst_vs(dt, g, "step0.grad.", true);
  }
  CHECK(worst_vs(dt, g, "final.", false) < 1e-9);
}

TEST_CASE("Decision Transformer: baseline (own timestep table, Linear head) matches PyTorch",
          "[dt][oracle]") {
  Golden g("dt_baseline.txt");
  const Mat<double>& cfg = g["config"];
  const Index S = static_cast<Index>(cfg(0, 5)), A = static_cast<Index>(cfg(0, 6)),
              K = static_cast<Index>(cfg(0, 7));
  DtModelConfig mc;
  mc.state_dim = S;
  mc.act_dim = A;
  mc.max_timestep = static_cast<Index>(cfg(0, 3));
  mc.gpt = tiny_gpt(cfg, 0);
  mc.embd_pdrop = 0.0;
  Rng rng(3);
  BaselineDt<double> dt(mc, rng);
  load(dt, g, "init.");
  DtTrainConfig tc;
  tc.lr = 6e-3;
  tc.warmup = 3;
  tc.weight_decay = g.scalar("weight_decay");
  tc.eps = g.scalar("eps");
  tc.double_update_timestep = false;
  AdamW<double> opt = make_dt_optimizer(dt, tc);
  DtTrainer<BaselineDt<double>> trainer(dt, opt, tc);
  for (int step = 0; step < 2; ++step) {
    const std::string p = "step" + std::to_string(step) + ".";
    const double loss = trainer.step(batch_of(g, step, K));
    CHECK(loss == Approx(g.scalar(p + "loss")).epsilon(1e-12));
    CHECK(trainer.last_grad_norm() == Approx(g.scalar(p + "grad_norm")).epsilon(1e-10));
    if (step == 0) worst_vs(dt, g, "step0.grad.", true);
  }
  CHECK(worst_vs(dt, g, "final.", false) < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Gradient checks of the whole losses (central differences, h = 1e-6).

namespace {

template <class Module, class LossFn>
double gradcheck_params(Module& m, LossFn&& loss_and_grad, Index max_coords, std::uint64_t seed) {
  m.zero_grad();
  loss_and_grad(true);
  std::vector<ParamRef<double>> ps = collect_params<double>(m);
  std::vector<Mat<double>> analytic;
  for (auto& p : ps) analytic.emplace_back(Eigen::Map<Mat<double>>(p.grad, p.rows, p.cols));
  Rng pick(seed);
  double worst = 0;
  const double h = 1e-6;
  for (std::size_t k = 0; k < ps.size(); ++k) {
    const Index n = ps[k].size();
    const Index count = std::min(n, max_coords);
    for (Index c = 0; c < count; ++c) {
      const Index i =
          count == n ? c : static_cast<Index>(pick.below(static_cast<std::uint64_t>(n)));
      double& x = ps[k].value[i];
      const double keep = x;
      x = keep + h;
      const double up = loss_and_grad(false);
      x = keep - h;
      const double dn = loss_and_grad(false);
      x = keep;
      const double num = (up - dn) / (2 * h), ana = analytic[k].data()[i];
      const double e = std::abs(num - ana) / std::max({1e-4, std::abs(num), std::abs(ana)});
      if (e > worst) {
        worst = e;
        INFO(ps[k].name << "[" << i << "] numeric " << num << " analytic " << ana);
        CHECK(e < 1e-5);
      }
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("GptLm: full next-token loss passes a finite-difference gradient check",
          "[dt][gradcheck]") {
  GptLmConfig lc;
  lc.vocab = 7;
  lc.positions = 6;
  lc.gpt.n_embd = 8;
  lc.gpt.n_layer = 2;
  lc.gpt.n_head = 2;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  lc.gpt.initializer_range = 0.3;  // larger weights than GPT-2's 0.02, for a stronger signal
  Rng rng(11);
  GptLm<double> lm(lc, rng);
  TokenMat tok(2, 5);
  for (Index i = 0; i < tok.size(); ++i) tok.data()[i] = static_cast<std::int32_t>(rng.below(7));
  const double worst = gradcheck_params(
      lm, [&](bool bwd) { return lm.loss(tok, nullptr, bwd); }, 40, 5);
  CHECK(worst < 1e-5);
}

TEST_CASE("GptLm: loss with explicit targets passes a gradient check", "[dt][gradcheck]") {
  GptLmConfig lc;
  lc.vocab = 5;
  lc.positions = 4;
  lc.gpt.n_embd = 4;
  lc.gpt.n_layer = 1;
  lc.gpt.n_head = 1;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  lc.gpt.initializer_range = 0.3;
  Rng rng(12);
  GptLm<double> lm(lc, rng);
  TokenMat tok(2, 4), tgt(2, 4);
  for (Index i = 0; i < tok.size(); ++i) {
    tok.data()[i] = static_cast<std::int32_t>(rng.below(5));
    tgt.data()[i] = static_cast<std::int32_t>((tok.data()[i] * 3 + 1) % 5);
  }
  CHECK(gradcheck_params(
            lm, [&](bool bwd) { return lm.loss(tok, &tgt, bwd); }, 64, 6) < 1e-5);
}

namespace {
template <class Dt>
double dt_gradcheck(std::uint64_t seed) {
  DtModelConfig mc;
  mc.state_dim = 3;
  mc.act_dim = 2;
  mc.max_timestep = 9;
  mc.gpt.n_embd = 8;
  mc.gpt.n_layer = 2;
  mc.gpt.n_head = 2;
  mc.gpt.attn_pdrop = mc.gpt.resid_pdrop = mc.embd_pdrop = 0.0;
  mc.gpt.initializer_range = 0.3;
  Rng rng(seed);
  Dt dt(mc, rng);
  const Index B = 2, K = 3;
  DtBatch<double> b;
  b.resize(B, K, 3, 2);
  rng.fill_normal(b.states, 0.0, 1.0);
  rng.fill_uniform(b.actions, -0.9, 0.9);
  rng.fill_uniform(b.rtg, 0.0, 2.0);
  for (Index i = 0; i < B * K; ++i) {
    b.timesteps[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(rng.below(9));
    b.mask(i) = 1.0;
  }
  b.mask(3) = 0.0;  // sample 1 has one padded step
  b.actions.row(3).setConstant(-10.0);
  Mat<double> dpred;
  MaskedActionMse mse;
  return gradcheck_params(
      dt,
      [&](bool bwd) {
        const double l = mse(dt.forward(b), b.actions, b.mask, dpred);
        if (bwd) dt.backward(dpred);
        return l;
      },
      64, seed + 1);
}
}  // namespace

TEST_CASE("Decision Transformer: tied-head masked MSE passes a full gradient check",
          "[dt][gradcheck]") {
  CHECK(dt_gradcheck<PretrainedDt<double>>(21) < 1e-5);
}

TEST_CASE("Decision Transformer: baseline and kzl token order pass a gradient check",
          "[dt][gradcheck]") {
  CHECK(dt_gradcheck<BaselineDt<double>>(22) < 1e-5);
  CHECK(dt_gradcheck<DecisionTransformer<double, TimestepThenLn, TiedActionHead>>(23) < 1e-5);
}
