// Gradient checks and contracts of the element-wise layers, Linear, LayerNorm and losses
// (the MLP: test_mlp.cpp).
// Tolerances: finite differences with h = 1e-6 must agree with backward() to 1e-6 relative
// (docs/style.md section 8); "two backwards" must double the parameter gradients to 1e-12.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "gradcheck.hpp"
#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/losses.hpp"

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

template <class M>
auto fwd_of(M& m) {
  return [&m](const Mat<double>& x) -> const Mat<double>& { return m.forward(x); };
}
template <class M>
auto bwd_of(M& m) {
  return [&m](const Mat<double>& dy) -> Mat<double> { return m.backward(dy); };
}

// Inputs bounded away from 0 (ReLU kinks).
Mat<double> away_from_zero(Index r, Index c, std::uint64_t seed) {
  Mat<double> x = randn(r, c, seed);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = (x.data()[i] >= 0 ? 1.0 : -1.0) * (0.1 + std::abs(x.data()[i]));
  return x;
}
}  // namespace

TEST_CASE("Linear: backward matches finite differences (full sweep and sampled)", "[nn][linear]") {
  Rng rng(1);
  Linear<double> small(4, 5, rng);
  check_report(gradcheck(small, randn(6, 4, 2), fwd_of(small), bwd_of(small), 3));
  Linear<double> big(20, 30, rng);
  check_report(gradcheck(big, randn(16, 20, 4), fwd_of(big), bwd_of(big), 5, 100));
  Linear<double> nob(4, 3, rng, false);
  auto rep = gradcheck(nob, randn(5, 4, 6), fwd_of(nob), bwd_of(nob), 7);
  CHECK(rep.worst.size() == 2);  // x and weight only
  check_report(rep);
}

TEST_CASE("Linear: two backwards double the gradients", "[nn][linear]") {
  Rng rng(2);
  Linear<double> l(4, 3, rng);
  CHECK(double_backward_error(l, randn(6, 4, 1), fwd_of(l), bwd_of(l), 2) < 1e-12);
}

TEST_CASE("Linear: computes x W^T + b with PyTorch layout and init bounds", "[nn][linear]") {
  Rng rng(3);
  Linear<double> l(3, 2, rng);
  CHECK(l.weight().rows() == 2);
  CHECK(l.weight().cols() == 3);
  const double bound = 1.0 / std::sqrt(3.0);
  CHECK(l.weight().cwiseAbs().maxCoeff() <= bound);
  CHECK(l.bias().cwiseAbs().maxCoeff() <= bound);
  CHECK(l.weight().cwiseAbs().maxCoeff() > 0.0);
  const Mat<double> x = randn(4, 3, 9);
  const Mat<double> y = l.forward(x);
  for (Index i = 0; i < 4; ++i)
    for (Index o = 0; o < 2; ++o) {
      double s = l.bias()(o);
      for (Index k = 0; k < 3; ++k) s += x(i, k) * l.weight()(o, k);
      CHECK(y(i, o) == Approx(s).epsilon(1e-14));
    }
  std::vector<std::string> names;
  l.visit_params([&](std::string_view n, auto&, auto&) { names.emplace_back(n); });
  CHECK(names == std::vector<std::string>{"weight", "bias"});
  Rng rng2(3);
  Linear<double> l2(3, 2, rng2);
  CHECK(l2.weight() == l.weight());
  CHECK(l2.bias() == l.bias());
}

TEST_CASE("Linear: bad shapes and call order throw", "[nn][linear]") {
  Rng rng(4);
  Linear<double> l(3, 2, rng);
  CHECK_THROWS_AS(l.backward(Mat<double>::Zero(2, 2)), std::logic_error);
  CHECK_THROWS_AS(l.forward(Mat<double>::Zero(2, 4)), std::invalid_argument);
  CHECK_THROWS_WITH(l.forward(Mat<double>::Zero(2, 4)),
                    "Linear::forward: x columns (got (2, 4), expected (*, 3))");
  l.forward(Mat<double>::Zero(2, 3));
  CHECK_THROWS_AS(l.backward(Mat<double>::Zero(3, 2)), std::invalid_argument);
  CHECK_THROWS_AS(Linear<double>(0, 2, rng), std::invalid_argument);
}

template <class L>
concept BorrowsTemporaries = requires(L& l) {
  l.forward_borrowed(Mat<float>(1, 70));
};

TEST_CASE("Linear: fused ReLUs and borrowed inputs give the bits of separate layers",
          "[nn][linear]") {
  // Shapes past the small-product cutoff, so the packed kernels (and their epilogues) run.
  Rng rng(11);
  Linear<float> a1(70, 50, rng), a2(50, 30, rng);
  Linear<float> b1 = a1, b2 = a2;  // same weights
  ReLU<float> relu;
  Mat<float> x(41, 70), dy(41, 30);
  rng.fill_normal(x, 0.0, 1.0);
  rng.fill_normal(dy, 0.0, 1.0);
  const Mat<float> g = relu.forward(a1.forward(x));
  const Mat<float> y = a2.forward(g);
  const Mat<float> df = relu.backward(a2.backward(dy));
  const Mat<float> dx = a1.backward(df);
  const Mat<float>& gf = b1.forward_borrowed(x, Fuse::kRelu);
  CHECK(gf == g);
  CHECK((gf.array() == 0).count() > 100);  // the ReLU did cut
  CHECK(b2.forward_borrowed(gf) == y);
  const Mat<float> dff = b2.backward(dy, Fuse::kRelu);
  CHECK(dff == df);
  CHECK(b1.backward(dff) == dx);
  CHECK(b1.weight_grad() == a1.weight_grad());
  CHECK(b1.bias_grad() == a1.bias_grad());
  CHECK(b2.weight_grad() == a2.weight_grad());
  // Without a bias the ReLU runs after the product.
  Linear<float> n1(70, 50, rng, false), n2 = n1;
  const Mat<float> gn = relu.forward(n1.forward(x));
  CHECK(n2.forward_borrowed(x, Fuse::kRelu) == gn);
  // A copy has no cached input until its own forward; temporaries cannot be borrowed.
  Linear<float> c = b1;
  CHECK_THROWS_AS(c.backward(dff), std::logic_error);
  STATIC_REQUIRE_FALSE(BorrowsTemporaries<Linear<float>>);
}

TEST_CASE("ReLU, Tanh, Gelu: backward matches finite differences", "[nn][activation]") {
  ReLU<double> relu;
  check_report(gradcheck(relu, away_from_zero(6, 4, 1), fwd_of(relu), bwd_of(relu), 2));
  Tanh<double> th;
  check_report(gradcheck(th, randn(6, 4, 3), fwd_of(th), bwd_of(th), 4));
  Gelu<double> ge;
  check_report(gradcheck(ge, randn(6, 4, 5, 2.0), fwd_of(ge), bwd_of(ge), 6));
  check_report(gradcheck(ge, randn(40, 30, 7, 2.0), fwd_of(ge), bwd_of(ge), 8, 100));
  CHECK_THROWS_AS(relu.backward(Mat<double>::Zero(1, 1)), std::invalid_argument);
  ReLU<double> fresh;
  CHECK_THROWS_AS(fresh.backward(Mat<double>::Zero(1, 1)), std::logic_error);
}

TEST_CASE("ReLU, Tanh, Gelu: forward values", "[nn][activation]") {
  Mat<double> x(1, 4);
  x << -2.0, -0.5, 0.0, 3.0;
  ReLU<double> relu;
  Tanh<double> th;
  Gelu<double> ge;
  const Mat<double> r = relu.forward(x), t = th.forward(x), g = ge.forward(x);
  for (Index j = 0; j < 4; ++j) {
    const double v = x(0, j);
    CHECK(r(0, j) == std::max(v, 0.0));
    CHECK(t(0, j) == Approx(std::tanh(v)).epsilon(1e-15));
    // GPT-2's "gelu_new": 0.5 x (1 + tanh(sqrt(2/pi) (x + 0.044715 x^3))); close to x Phi(x).
    const double exact = 0.5 * v * (1.0 + std::erf(v / std::sqrt(2.0)));
    CHECK(g(0, j) == Approx(exact).margin(1e-3));
  }
}

TEST_CASE("LayerNorm: backward matches finite differences; two backwards double", "[nn][ln]") {
  LayerNorm<double> ln(4, 1e-5);
  ln.weight() = randn(1, 4, 11);
  ln.bias() = randn(1, 4, 12);
  check_report(gradcheck(ln, randn(6, 4, 13), fwd_of(ln), bwd_of(ln), 14));
  LayerNorm<double> big(24, 1e-3);
  big.weight() = randn(1, 24, 15);
  check_report(gradcheck(big, randn(10, 24, 16, 3.0), fwd_of(big), bwd_of(big), 17, 100));
  CHECK(double_backward_error(ln, randn(6, 4, 18), fwd_of(ln), bwd_of(ln), 19) < 1e-12);
}

TEST_CASE("LayerNorm: normalises rows with PyTorch semantics", "[nn][ln]") {
  LayerNorm<double> ln(5, 1e-5);
  const Mat<double> x = randn(3, 5, 21, 4.0);
  const Mat<double> y = ln.forward(x);
  for (Index i = 0; i < 3; ++i) {
    const double mu = x.row(i).mean();
    const double var = (x.row(i).array() - mu).square().mean();
    for (Index j = 0; j < 5; ++j)
      CHECK(y(i, j) == Approx((x(i, j) - mu) / std::sqrt(var + 1e-5)).epsilon(1e-13));
  }
  CHECK_THROWS_AS(LayerNorm<double>(4, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(ln.forward(Mat<double>::Zero(2, 4)), std::invalid_argument);
}

namespace {
// Central-difference check of a loss gradient w.r.t. its input matrix.
template <class LossFn>
double loss_gradcheck(Mat<double> z, LossFn&& loss, double h = 1e-6) {
  Mat<double> g;
  loss(z, g);
  const Mat<double> ana = g;
  Mat<double> scratch;
  double worst = 0;
  for (Index i = 0; i < z.size(); ++i) {
    const double keep = z.data()[i];
    z.data()[i] = keep + h;
    const double up = loss(z, scratch);
    z.data()[i] = keep - h;
    const double dn = loss(z, scratch);
    z.data()[i] = keep;
    worst = std::max(worst, synthrl::test::rel_err((up - dn) / (2 * h), ana.data()[i]));
  }
  return worst;
}
}  // namespace

TEST_CASE("mse_loss: value and gradient, with and without a row mask", "[nn][loss]") {
  const Mat<double> p = randn(5, 3, 1), t = randn(5, 3, 2);
  Mat<double> dp;
  CHECK(mse_loss<double>(p, t, dp) == Approx((p - t).squaredNorm() / 15.0).epsilon(1e-14));
  CHECK(loss_gradcheck(p, [&](const Mat<double>& z, Mat<double>& g) {
          return mse_loss<double>(z, t, g);
        }) < kTol);
  Vec<double> m(5);
  m << 1, 0, 1, 1, 0;
  const double want =
      ((p - t).row(0).squaredNorm() + (p - t).row(2).squaredNorm() + (p - t).row(3).squaredNorm()) /
      9.0;
  CHECK(mse_loss<double>(p, t, m, dp) == Approx(want).epsilon(1e-14));
  CHECK(dp.row(1).isZero(0.0));
  CHECK(dp.row(4).isZero(0.0));
  CHECK(loss_gradcheck(p, [&](const Mat<double>& z, Mat<double>& g) {
          return mse_loss<double>(z, t, m, g);
        }) < kTol);
  CHECK_THROWS_AS(mse_loss<double>(p, t, Vec<double>::Zero(5), dp), std::invalid_argument);
  CHECK_THROWS_AS(mse_loss<double>(p, t, Vec<double>::Constant(5, 0.5), dp), std::invalid_argument);
  CHECK_THROWS_AS(mse_loss<double>(p, Mat<double>::Zero(5, 2), dp), std::invalid_argument);
}

TEST_CASE("cross_entropy: value, gradient and ignore_index", "[nn][loss]") {
  const Mat<double> z = randn(6, 5, 3, 2.0);
  const std::vector<std::int32_t> y{0, 4, -100, 2, 2, 1};
  Mat<double> dz;
  const double loss = cross_entropy<double>(z, y, dz);
  double want = 0;
  int k = 0;
  for (Index i = 0; i < 6; ++i) {
    if (y[static_cast<std::size_t>(i)] < 0) continue;
    want += std::log(z.row(i).array().exp().sum()) - z(i, y[static_cast<std::size_t>(i)]);
    ++k;
  }
  CHECK(loss == Approx(want / k).epsilon(1e-13));
  CHECK(dz.row(2).isZero(0.0));
  CHECK(std::abs(dz.sum()) < 1e-15 * 6);
  CHECK(loss_gradcheck(z, [&](const Mat<double>& in, Mat<double>& g) {
          return cross_entropy<double>(in, y, g);
        }) < kTol);
  // Large logits stay finite (max subtraction).
  Mat<double> big = z * 1000.0;
  CHECK(std::isfinite(cross_entropy<double>(big, y, dz)));
  const std::vector<std::int32_t> bad{0, 5, 0, 0, 0, 0};
  CHECK_THROWS_AS(cross_entropy<double>(z, bad, dz), std::out_of_range);
  const std::vector<std::int32_t> none(6, -100);
  CHECK_THROWS_AS(cross_entropy<double>(z, none, dz), std::invalid_argument);
  const std::vector<std::int32_t> short_y{0, 1};
  CHECK_THROWS_AS(cross_entropy<double>(z, short_y, dz), std::invalid_argument);
}
