// Causal self-attention, GPT block and stack: gradient checks (h = 1e-6, 1e-6 relative),
// causality (exact), padding masks and parameter names.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "gradcheck.hpp"
#include "synthrl/nn/causal_self_attention.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/gpt_block.hpp"

using namespace synthrl;
using synthrl::test::double_backward_error;
using synthrl::test::gradcheck;
using synthrl::test::randn;

namespace {
constexpr double kTol = 1e-6;

void check_report(const synthrl::test::GradReport& rep) {
  REQUIRE_FALSE(rep.worst.empty());
  for (const auto& [name, err] : rep.worst) {
    INFO("tensor " << name);
    CHECK(err < kTol);
  }
}

GptConfig tiny(Index C, Index H, Index layers, Activation act = Activation::kRelu) {
  GptConfig cfg;
  cfg.n_embd = C;
  cfg.n_head = H;
  cfg.n_layer = layers;
  cfg.n_inner = 3 * C;
  cfg.activation = act;
  cfg.attn_pdrop = cfg.resid_pdrop = 0.0;
  cfg.initializer_range = 0.4;  // large weights: every gradient entry is far from 0
  return cfg;
}

// Random LayerNorm gains/biases and linear biases (GPT-2 init sets them to 1/0).
template <class M>
void randomise_affine(M& m, std::uint64_t seed) {
  Rng rng(seed, 3);
  m.visit_params([&](std::string_view name, auto& value, auto&) {
    const bool ln = name.find("ln_") != std::string_view::npos;
    if (name.size() >= 4 && name.substr(name.size() - 4) == "bias") {
      for (Index i = 0; i < value.size(); ++i) value.data()[i] = 0.2 * rng.normal();
    } else if (ln) {
      for (Index i = 0; i < value.size(); ++i) value.data()[i] = 1.0 + 0.2 * rng.normal();
    }
  });
}

template <class M>
auto fwd_of(M& m, Index B, Index T, const TokenMat* mask = nullptr) {
  return [&m, B, T, mask](const Mat<double>& x) -> const Mat<double>& {
    return mask ? m.forward(x, B, T, *mask) : m.forward(x, B, T);
  };
}
template <class M>
auto bwd_of(M& m) {
  return [&m](const Mat<double>& dy) -> Mat<double> { return m.backward(dy); };
}

TokenMat left_padded(Index B, Index T, std::vector<Index> pads) {
  TokenMat m = TokenMat::Ones(B, T);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < pads[static_cast<std::size_t>(b)]; ++t) m(b, t) = 0;
  return m;
}
}  // namespace

TEST_CASE("CausalSelfAttention: backward matches finite differences", "[nn][attention]") {
  Rng rng(1);
  const GptConfig cfg = tiny(4, 2, 1);
  CausalSelfAttention<double> att(cfg, rng);
  randomise_affine(att, 2);
  SECTION("full sweep B=2, T=3, C=4, H=2") {
    check_report(gradcheck(att, randn(6, 4, 3), fwd_of(att, 2, 3), bwd_of(att), 4));
  }
  SECTION("with a padding mask, including a fully padded query") {
    const TokenMat mask = left_padded(2, 3, {2, 0});
    check_report(gradcheck(att, randn(6, 4, 5), fwd_of(att, 2, 3, &mask), bwd_of(att), 6));
  }
  SECTION("larger shape, 100 sampled coordinates") {
    Rng r2(7);
    CausalSelfAttention<double> big(tiny(8, 2, 1), r2);
    randomise_affine(big, 8);
    const TokenMat mask = left_padded(3, 7, {0, 3, 1});
    check_report(gradcheck(big, randn(21, 8, 9), fwd_of(big, 3, 7, &mask), bwd_of(big), 10, 100));
  }
  SECTION("two backwards double the gradients") {
    CHECK(double_backward_error(att, randn(6, 4, 11), fwd_of(att, 2, 3), bwd_of(att), 12) < 1e-12);
  }
}

TEST_CASE("CausalSelfAttention: attention dropout backward matches finite differences",
          "[nn][attention][dropout]") {
  GptConfig cfg = tiny(4, 2, 1);
  cfg.attn_pdrop = 0.3;
  cfg.resid_pdrop = 0.2;
  Rng init(1), noise(2);
  CausalSelfAttention<double> att(cfg, init);
  att.train(noise);
  const Rng::State s = noise.save();
  auto fwd = [&](const Mat<double>& x) -> const Mat<double>& {
    noise.restore(s);
    return att.forward(x, 2, 3);
  };
  check_report(gradcheck(att, randn(6, 4, 3), fwd, bwd_of(att), 4));
}

TEST_CASE("CausalSelfAttention: outputs and gradients are causal", "[nn][attention]") {
  Rng rng(3);
  CausalSelfAttention<double> att(tiny(8, 2, 1), rng);
  randomise_affine(att, 4);
  const Index B = 2, T = 6, C = 8;
  const TokenMat mask = left_padded(B, T, {2, 0});
  for (const TokenMat* m : {static_cast<const TokenMat*>(nullptr), &mask}) {
    const Mat<double> x = randn(B * T, C, 5);
    const Mat<double> y = m ? att.forward(x, B, T, *m) : att.forward(x, B, T);
    for (Index t = 0; t + 1 < T; ++t) {
      Mat<double> x2 = x;
      for (Index b = 0; b < B; ++b) x2.row(b * T + t + 1) += randn(1, C, 6 + t);
      const Mat<double> y2 = m ? att.forward(x2, B, T, *m) : att.forward(x2, B, T);
      for (Index b = 0; b < B; ++b)
        CHECK(y2.middleRows(b * T, t + 1) == y.middleRows(b * T, t + 1));  // bit-identical
      CHECK(y2.row(t + 1) != y.row(t + 1));
      // Loss on positions <= t only: the gradient w.r.t. later tokens is exactly zero.
      if (m)
        att.forward(x, B, T, *m);
      else
        att.forward(x, B, T);
      Mat<double> dy = Mat<double>::Zero(B * T, C);
      for (Index b = 0; b < B; ++b) dy.middleRows(b * T, t + 1) = randn(t + 1, C, 20 + t);
      const Mat<double> dx = att.backward(dy);
      for (Index b = 0; b < B; ++b) {
        CHECK(dx.middleRows(b * T + t + 1, T - t - 1).cwiseAbs().maxCoeff() == 0.0);
        CHECK(dx.middleRows(b * T, t + 1).cwiseAbs().maxCoeff() > 0.0);
      }
    }
  }
}

TEST_CASE("CausalSelfAttention: padded keys get zero weight, fully padded rows stay finite",
          "[nn][attention]") {
  Rng rng(5);
  CausalSelfAttention<double> att(tiny(4, 1, 1), rng);
  const TokenMat mask = left_padded(1, 4, {2});
  const Mat<double> x = randn(4, 4, 1);
  const Mat<double>& y = att.forward(x, 1, 4, mask);
  CHECK(y.allFinite());
  const Mat<double>& P = att.probabilities();  // (B*H*T, T)
  for (Index i = 0; i < 4; ++i) {
    CHECK(P.row(i).sum() == Approx(1.0).epsilon(1e-14));
    for (Index j = i + 1; j < 4; ++j) CHECK(P(i, j) == 0.0);  // future
  }
  CHECK(P(2, 0) == 0.0);  // real query, padded keys
  CHECK(P(3, 1) == 0.0);
  CHECK(P(2, 2) == 1.0);
  CHECK(P(1, 0) > 0.0);  // fully padded query: softmax over its padded past
  CHECK(P(1, 1) > 0.0);
  TokenMat bad = mask;
  bad(0, 0) = 2;
  CHECK_THROWS_AS(att.forward(x, 1, 4, bad), std::invalid_argument);
  CHECK_THROWS_AS(att.forward(x, 1, 4, TokenMat::Ones(2, 4)), std::invalid_argument);
  CHECK_THROWS_AS(att.forward(x, 2, 4), std::invalid_argument);
  GptConfig odd = tiny(6, 4, 1);
  CHECK_THROWS_AS(CausalSelfAttention<double>(odd), std::invalid_argument);
}

TEST_CASE("GptBlock: backward matches finite differences (relu and gelu, dropout on)",
          "[nn][gpt]") {
  for (Activation act : {Activation::kRelu, Activation::kGelu}) {
    GptConfig cfg = tiny(4, 2, 2, act);
    cfg.resid_pdrop = 0.25;
    cfg.attn_pdrop = 0.2;
    Rng init(1), noise(2);
    GptBlock<double> blk(cfg, init);
    randomise_affine(blk, 3);
    blk.train(noise);
    const Rng::State s = noise.save();
    const TokenMat mask = left_padded(2, 3, {1, 0});
    auto fwd = [&](const Mat<double>& x) -> const Mat<double>& {
      noise.restore(s);
      return blk.forward(x, 2, 3, mask);
    };
    check_report(gradcheck(blk, randn(6, 4, 4), fwd, bwd_of(blk), 5));
  }
}

TEST_CASE("GptStack: backward matches finite differences; names follow HF", "[nn][gpt]") {
  GptConfig cfg = tiny(4, 2, 2);
  Rng rng(1);
  GptStack<double> gpt(cfg, rng);
  randomise_affine(gpt, 2);
  const TokenMat mask = left_padded(2, 3, {1, 0});
  check_report(gradcheck(gpt, randn(6, 4, 3), fwd_of(gpt, 2, 3, &mask), bwd_of(gpt), 4));
  CHECK(double_backward_error(gpt, randn(6, 4, 5), fwd_of(gpt, 2, 3), bwd_of(gpt), 6) < 1e-12);

  std::vector<std::string> names;
  gpt.visit_params([&](std::string_view n, auto&, auto&) { names.emplace_back(n); });
  REQUIRE(names.size() == 2 * 12 + 2);
  CHECK(names[0] == "h.0.ln_1.weight");
  CHECK(names[2] == "h.0.attn.c_attn.weight");
  CHECK(names[5] == "h.0.attn.c_proj.bias");
  CHECK(names[8] == "h.0.mlp.c_fc.weight");
  CHECK(names[11] == "h.0.mlp.c_proj.bias");
  CHECK(names[12] == "h.1.ln_1.weight");
  CHECK(names[24] == "ln_f.weight");
  CHECK(names[25] == "ln_f.bias");
}

TEST_CASE("GptStack: GPT-2 init statistics and determinism", "[nn][gpt][init]") {
  GptConfig cfg;  // paper sizes: C=128, 3 layers, n_inner 512
  Rng a(42), b(42);
  GptStack<double> g1(cfg, a), g2(cfg, b);
  const auto p1 = collect_params<double>(g1);
  const auto p2 = collect_params<double>(g2);
  REQUIRE(p1.size() == p2.size());
  for (std::size_t k = 0; k < p1.size(); ++k) {
    INFO(p1[k].name);
    CHECK(p1[k].flat_value() == p2[k].flat_value());
    const auto v = p1[k].flat_value();
    const std::string& n = p1[k].name;
    const double sd = std::sqrt(v.array().square().mean());
    if (n.find("ln_") != std::string::npos && n.ends_with("weight")) {
      CHECK((v.array() == 1.0).all());
    } else if (n.ends_with("bias")) {
      CHECK((v.array() == 0.0).all());
    } else if (n.ends_with("c_proj.weight")) {
      CHECK(sd == Approx(0.02 / std::sqrt(6.0)).epsilon(0.05));
    } else {
      CHECK(sd == Approx(0.02).epsilon(0.05));
    }
  }
  CHECK(count_params<double>(g1) == 3 * (2 * 128 + 128 * 384 + 384 + 128 * 128 + 128 + 2 * 128 +
                                         128 * 512 + 512 + 512 * 128 + 128) +
                                        2 * 128);
}

TEST_CASE("GptStack: dropout is deterministic per seed and off in eval mode",
          "[nn][gpt][dropout]") {
  GptConfig cfg = tiny(8, 2, 2);
  cfg.attn_pdrop = cfg.resid_pdrop = 0.1;
  Rng init(1);
  GptStack<double> gpt(cfg, init);
  const Mat<double> x = randn(10, 8, 2);
  const Mat<double> y_eval = gpt.forward(x, 2, 5);
  Rng n1(9), n2(9);
  gpt.train(n1);
  const Mat<double> y1 = gpt.forward(x, 2, 5);
  gpt.train(n2);
  const Mat<double> y2 = gpt.forward(x, 2, 5);
  CHECK(y1 == y2);
  CHECK(y1 != y_eval);
  gpt.eval();
  CHECK(gpt.forward(x, 2, 5) == y_eval);
  CHECK_THROWS_AS(gpt.forward(x, 3, 5), std::invalid_argument);
  CHECK_THROWS_AS(gpt.forward(x, 2, 5, TokenMat::Ones(5, 2)), std::invalid_argument);
}

TEST_CASE("CausalSelfAttention: repeated passes over several causal blocks equal a fresh module's",
          "[nn][attention][dropout]") {
  // T = 150 spans three 64-row causal blocks. Entries right of a query's block are cleared only
  // when the buffers take their shape; every later pass must still see them as zero.
  GptConfig cfg = tiny(8, 2, 1);
  cfg.attn_pdrop = 0.3;
  const Index B = 2, T = 150;
  Rng init(7), noise(8);
  CausalSelfAttention<double> reused(cfg, init);
  reused.train(noise);
  reused.forward(randn(2 * 40, 8, 1), 2, 40);  // another shape first
  for (int pass = 0; pass < 3; ++pass) {
    CAPTURE(pass);
    const Mat<double> x = randn(B * T, 8, 10 + static_cast<std::uint64_t>(pass)),
                      dy = randn(B * T, 8, 20 + static_cast<std::uint64_t>(pass));
    Rng init2(7), noise2(8);
    CausalSelfAttention<double> fresh(cfg, init2);
    fresh.train(noise2);
    const Rng::State s = noise.save();
    noise2.restore(s);
    reused.zero_grad();
    const Mat<double> y = reused.forward(x, B, T);
    CHECK(y == fresh.forward(x, B, T));
    CHECK(reused.probabilities() == fresh.probabilities());
    const Mat<double>& P = reused.probabilities();
    for (Index r = 0; r < P.rows(); ++r) {
      const Index i = r % T;
      if (i + 1 < T) CHECK(P.row(r).tail(T - i - 1).cwiseAbs().maxCoeff() == 0.0);
    }
    CHECK(reused.backward(dy) == fresh.backward(dy));
    CHECK(reused.c_attn().weight_grad() == fresh.c_attn().weight_grad());
  }
}
