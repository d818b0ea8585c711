// Embedding, Dropout and TanhGaussian: gradient checks (h = 1e-6, 1e-6 relative) and contracts.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include "gradcheck.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/embedding.hpp"
#include "synthrl/nn/tanh_gaussian.hpp"

using namespace synthrl;
using synthrl::test::gradcheck;
using synthrl::test::randn;
using synthrl::test::rel_err;

TEST_CASE("Embedding: rows are looked up and backward accumulates repeated ids",
          "[nn][embedding]") {
  Rng rng(1);
  Embedding<double> emb(5, 3, rng);
  const std::vector<std::int32_t> ids{4, 1, 4, 0};
  const Mat<double> y = emb.forward(ids);
  for (Index i = 0; i < 4; ++i)
    CHECK(y.row(i) == emb.weight().row(ids[static_cast<std::size_t>(i)]));
  const Mat<double> dy = randn(4, 3, 2);
  emb.zero_grad();
  emb.backward(dy);
  CHECK((emb.weight_grad().row(4) - (dy.row(0) + dy.row(2))).cwiseAbs().maxCoeff() == 0.0);
  CHECK(emb.weight_grad().row(1) == dy.row(1));
  CHECK(emb.weight_grad().row(0) == dy.row(3));
  CHECK(emb.weight_grad().row(2).isZero(0.0));
  emb.backward(dy);  // accumulates: twice the gradient
  CHECK(emb.weight_grad().row(1) == 2.0 * dy.row(1));
  // Finite differences w.r.t. the table (no input gradient).
  const std::vector<std::int32_t> ids2{0, 2, 2, 3, 1, 0};
  auto rep = gradcheck(
      emb, Mat<double>::Zero(6, 1),
      [&](const Mat<double>&) -> const Mat<double>& { return emb.forward(ids2); },
      [&](const Mat<double>& dyy) -> Mat<double> {
        emb.backward(dyy);
        return Mat<double>();
      },
      3, -1, false);
  REQUIRE(rep.worst.size() == 1);
  CHECK(rep.max() < 1e-6);
  // N(0, 1) init: sample moments of a large table.
  Rng r2(5);
  Embedding<double> large(200, 50, r2);
  CHECK(std::abs(large.weight().mean()) < 0.02);
  CHECK(std::abs(large.weight().array().square().mean() - 1.0) < 0.03);
}

TEST_CASE("Embedding: bad ids throw out_of_range; backward before forward throws",
          "[nn][embedding]") {
  Embedding<double> emb(5, 3);
  CHECK_THROWS_AS(emb.backward(Mat<double>::Zero(1, 3)), std::logic_error);
  const std::vector<std::int32_t> neg{0, -1}, big{5};
  CHECK_THROWS_AS(emb.forward(neg), std::out_of_range);
  CHECK_THROWS_WITH(emb.forward(big),
                    "Embedding::forward: id at position 0 (got 5, expected [0, 5))");
  TokenMat t(2, 2);
  t << 0, 1, 2, 3;
  CHECK(emb.forward(t).rows() == 4);
  CHECK_THROWS_AS(emb.backward(Mat<double>::Zero(3, 3)), std::invalid_argument);
}

TEST_CASE("Dropout: eval is identity, train keeps 1-p with inverted scaling", "[nn][dropout]") {
  Dropout<double> d(0.25);
  const Mat<double> x = randn(200, 50, 1);
  CHECK(d.forward(x) == x);
  Rng rng(7);
  d.train(rng);
  const Mat<double> y = d.forward(x);
  const Mat<double> m = d.mask();
  Index kept = 0;
  for (Index i = 0; i < m.size(); ++i) {
    const double v = m.data()[i];
    CHECK((v == 0.0 || v == 1.0 / 0.75));
    if (v != 0.0) ++kept;
  }
  const double frac = static_cast<double>(kept) / static_cast<double>(m.size());
  CHECK(std::abs(frac - 0.75) < 0.02);  // 10000 Bernoulli draws: sd 0.0043
  CHECK(y == x.cwiseProduct(m));
  const Mat<double> dy = randn(200, 50, 2);
  CHECK(d.backward(dy) == dy.cwiseProduct(m));
  // Same seed -> same mask; a new forward draws a new mask.
  Rng again(7);
  Dropout<double> d2(0.25);
  d2.train(again);
  d2.forward(x);
  CHECK(d2.mask() == m);
  d2.forward(x);
  CHECK(d2.mask() != m);
  d.eval();
  CHECK(d.forward(x) == x);
  CHECK(d.backward(dy) == dy);
  CHECK_THROWS_AS(Dropout<double>(1.0), std::invalid_argument);
  CHECK_THROWS_AS(Dropout<double>(-0.1), std::invalid_argument);
}

TEST_CASE("Dropout: the draw rule (32-bit halves, ceil(w/2) draws per row; causal rows)",
          "[nn][dropout]") {
  const double p = 0.3;
  const auto threshold = static_cast<std::uint64_t>(std::ceil(p * 4294967296.0));
  // Expected mask from the Rng directly: row widths w(r), entry j from half j % 2 of draw j / 2.
  const auto expected = [&](Index R, Index C, Index block, std::uint64_t seed) {
    Rng r(seed);
    Mat<double> m = Mat<double>::Zero(R, C);
    for (Index i = 0; i < R; ++i) {
      const Index w = block > 0 ? std::min(C, i % block + 1) : C;
      std::uint64_t d = 0;
      for (Index j = 0; j < w; ++j) {
        if (j % 2 == 0) d = r.bits();
        const std::uint64_t b = j % 2 == 0 ? (d & 0xFFFFFFFFu) : (d >> 32);
        m(i, j) = b >= threshold ? 1.0 / (1.0 - p) : 0.0;
      }
    }
    return std::pair{m, r.bits()};
  };
  const Mat<double> x = randn(12, 7, 3);
  Rng a(5);
  Dropout<double> d(p);
  d.train(a);
  d.forward(x);
  const auto [m, next] = expected(12, 7, 0, 5);
  CHECK(d.mask() == m);
  CHECK(a.bits() == next);  // 12 rows x 4 draws, nothing more
  // Causal: 3 blocks of 4 rows of a (12, 4) probability matrix.
  Mat<double> att = randn(12, 4, 4).cwiseAbs();
  Rng b(6);
  d.train(b);
  const Mat<double> y = d.forward_causal(att);
  const auto [mc, next_c] = expected(12, 4, 4, 6);
  CHECK(d.mask() == mc);
  CHECK(b.bits() == next_c);  // rows draw 1, 1, 2, 2 per block
  CHECK(y == att.cwiseProduct(mc));
  CHECK(y(0, 3) == 0.0);
  // Again (the zero tails are then not rewritten), after a full-width pass, and again: each
  // causal pass gives the fresh module's mask and output.
  for (int pass = 0; pass < 3; ++pass) {
    if (pass == 1) {
      Rng f(9);
      d.train(f);
      d.forward(randn(12, 4, 8));
    }
    Rng g(6);
    d.train(g);
    CHECK(d.forward_causal(att) == y);
    CHECK(d.mask() == mc);
  }
  Rng c(6);
  d.train(c);
  CHECK_THROWS_AS(d.forward_causal(Mat<double>::Zero(10, 4)), InvalidArgument);  // not blocks of 4
}

TEST_CASE("Dropout: backward matches finite differences with a fixed mask", "[nn][dropout]") {
  Dropout<double> d(0.4);
  Rng rng(3);
  d.train(rng);
  const Rng::State s = rng.save();
  auto rep = gradcheck(
      d, randn(6, 4, 1),
      [&](const Mat<double>& x) -> const Mat<double>& {
        rng.restore(s);  // same mask at every evaluation
        return d.forward(x);
      },
      [&](const Mat<double>& dy) -> Mat<double> { return d.backward(dy); }, 2);
  CHECK(rep.max() < 1e-6);
}

namespace {
struct TgInputs {
  Mat<double> mean, log_std, eps, Ra;
  Vec<double> Rl;
};
double tg_loss(TanhGaussian<double>& tg, const TgInputs& in, const Mat<double>& mean,
               const Mat<double>& log_std) {
  const Mat<double>& a = tg.forward(mean, log_std, in.eps);
  return (a.array() * in.Ra.array()).sum() + tg.log_prob().dot(in.Rl);
}
}  // namespace

TEST_CASE("TanhGaussian: log-prob matches the change-of-variables formula", "[nn][policy]") {
  TanhGaussian<double> tg;
  const Mat<double> mean = randn(4, 3, 1), ls = randn(4, 3, 2, 0.5), eps = randn(4, 3, 3);
  const Mat<double>& a = tg.forward(mean, ls, eps);
  for (Index i = 0; i < 4; ++i) {
    double lp = 0;
    for (Index j = 0; j < 3; ++j) {
      const double s = std::exp(ls(i, j)), x = mean(i, j) + s * eps(i, j);
      CHECK(a(i, j) == Approx(std::tanh(x)).epsilon(1e-15));
      const double z = (x - mean(i, j)) / s;
      lp += -0.5 * z * z - std::log(s) - 0.5 * std::log(2 * std::numbers::pi) -
            std::log(1 - std::tanh(x) * std::tanh(x));
    }
    CHECK(tg.log_prob()(i) == Approx(lp).epsilon(1e-11));
  }
  // Stable for saturated actions: |x| = 40 gives tanh(x) = +-1 in double, the naive form is -inf.
  Mat<double> m2(1, 2), l2 = Mat<double>::Zero(1, 2), e2 = Mat<double>::Zero(1, 2);
  m2 << 40.0, -40.0;
  tg.forward(m2, l2, e2);
  const double want = 2 * (-0.5 * std::log(2 * std::numbers::pi)) - 2 * 2 * (std::log(2.0) - 40.0);
  CHECK(std::isfinite(tg.log_prob()(0)));
  CHECK(tg.log_prob()(0) == Approx(want).epsilon(1e-12));
}

TEST_CASE("TanhGaussian: backward matches finite differences, clamp passes no gradient",
          "[nn][policy]") {
  TgInputs in{randn(5, 3, 1), randn(5, 3, 2, 0.5), randn(5, 3, 3), randn(5, 3, 4), {}};
  in.Rl = randn(5, 1, 5);
  in.log_std(0, 0) = -25.0;  // clamped below
  in.log_std(1, 2) = 3.0;    // clamped above
  TanhGaussian<double> tg;
  tg.forward(in.mean, in.log_std, in.eps);
  tg.backward(in.Ra, in.Rl);
  const Mat<double> dm = tg.mean_grad(), dl = tg.log_std_grad();
  CHECK(dl(0, 0) == 0.0);
  CHECK(dl(1, 2) == 0.0);
  const double h = 1e-6;
  double worst = 0;
  for (Index k = 0; k < 15; ++k) {
    Mat<double> m = in.mean, l = in.log_std;
    m.data()[k] += h;
    const double up = tg_loss(tg, in, m, in.log_std);
    m.data()[k] -= 2 * h;
    const double dn = tg_loss(tg, in, m, in.log_std);
    worst = std::max(worst, rel_err((up - dn) / (2 * h), dm.data()[k]));
    l.data()[k] += h;
    const double up2 = tg_loss(tg, in, in.mean, l);
    l.data()[k] -= 2 * h;
    const double dn2 = tg_loss(tg, in, in.mean, l);
    worst = std::max(worst, rel_err((up2 - dn2) / (2 * h), dl.data()[k]));
  }
  CHECK(worst < 1e-6);
  TanhGaussian<double> fresh;
  CHECK_THROWS_AS(fresh.backward(in.Ra, in.Rl), std::logic_error);
  CHECK_THROWS_AS(tg.forward(in.mean, in.log_std, Mat<double>::Zero(5, 2)), std::invalid_argument);
}
