// The ReLU MLP: the reference (nn/mlp.hpp) against central differences, and the fast blocked,
// fused version (nn/fused_mlp.hpp) against the reference: outputs and every gradient, in double.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "gradcheck.hpp"
#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/mlp.hpp"

using namespace synthrl;
using synthrl::test::double_backward_error;
using synthrl::test::gradcheck;
using synthrl::test::randn;

namespace {

// Inputs bounded away from 0 (ReLU kinks).
Mat<double> away_from_zero(Index r, Index c, std::uint64_t seed) {
  Mat<double> x = randn(r, c, seed);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = (x.data()[i] >= 0 ? 1.0 : -1.0) * (0.1 + std::abs(x.data()[i]));
  return x;
}

void check_report(const synthrl::test::GradReport& rep) {
  REQUIRE_FALSE(rep.worst.empty());
  for (const auto& [name, err] : rep.worst) {
    INFO("tensor " << name);
    CHECK(err < 1e-6);
  }
}

double max_abs(const Mat<double>& a, const Mat<double>& b) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  return a.size() == 0 ? 0.0 : (a - b).cwiseAbs().maxCoeff();
}

// Every parameter gradient of the two networks agrees within tol.
void check_same_grads(Mlp<double>& ref, FusedMlp<double>& net, double tol) {
  for (std::size_t k = 0; k <= ref.num_hidden(); ++k) {
    CAPTURE(k);
    CHECK(max_abs(net.layer(k).weight_grad(), ref.layer(k).weight_grad()) < tol);
    CHECK(max_abs(net.layer(k).bias_grad(), ref.layer(k).bias_grad()) < tol);
  }
}

}  // namespace

TEST_CASE("Mlp: backward matches finite differences; parameter names", "[nn][mlp]") {
  Rng rng(5);
  Mlp<double> mlp(4, {6, 5}, 3, rng);
  const auto fwd = [&](const Mat<double>& x) -> const Mat<double>& { return mlp.forward(x); };
  const auto bwd = [&](const Mat<double>& dy) -> Mat<double> { return mlp.backward(dy); };
  check_report(gradcheck(mlp, away_from_zero(6, 4, 1), fwd, bwd, 2));
  Mlp<double> big(20, {32, 24}, 7, rng);
  const auto fwd_big = [&](const Mat<double>& x) -> const Mat<double>& { return big.forward(x); };
  const auto bwd_big = [&](const Mat<double>& dy) -> Mat<double> { return big.backward(dy); };
  check_report(gradcheck(big, away_from_zero(16, 20, 3), fwd_big, bwd_big, 4, 100));
  CHECK(double_backward_error(mlp, randn(6, 4, 5), fwd, bwd, 6) < 1e-12);

  std::vector<std::string> names;
  mlp.visit_params([&](std::string_view n, auto&, auto&) { names.emplace_back(n); });
  CHECK(names == std::vector<std::string>{"fc0.weight", "fc0.bias", "fc1.weight", "fc1.bias",
                                          "fc2.weight", "fc2.bias"});
  names.clear();
  mlp.visit_params([&](std::string_view n, auto&, auto&) { names.emplace_back(n); }, "head.");
  CHECK(names.back() == "head.bias");
  CHECK_THROWS_AS(Mlp<double>(4, {}, 3, rng), std::invalid_argument);
  CHECK_THROWS_AS(mlp.forward(Mat<double>::Zero(2, 5)), std::invalid_argument);
  CHECK_THROWS_AS(Mlp<double>(std::vector<Linear<double>>{Linear<double>(4, 5, rng),
                                                          Linear<double>(6, 2, rng)}),
                  std::invalid_argument);
}

TEST_CASE("FusedMlp: outputs and every gradient equal the reference Mlp", "[nn][mlp]") {
  // 600 rows = two full 256-row blocks and a partial one (the first hidden layer recomputed in
  // backward), 200 rows = one block (kept); parameter gradients from the first 88% of the rows,
  // the input gradient of the second half of the rows and of columns [4, 7).
  const std::vector<Index> shallow{9}, deep{9, 11, 5};
  for (const Index N : {200, 600}) {
    const Index g = N * 53 / 60, dx_row0 = N / 2, dx_col0 = 4;
    for (const Index out : {1, 3}) {
      for (const auto* hidden : {&shallow, &deep}) {
        CAPTURE(N, out, hidden->size());
        Rng r0(21), r1(21), rng(22);
        Mlp<double> ref(7, *hidden, out, r0);
        FusedMlp<double> net(7, *hidden, out, r1);
        std::vector<std::string> ref_names, net_names;
        ref.visit_params([&](std::string_view n, auto& v, auto&) {
          ref_names.emplace_back(n);
          CHECK(v.size() > 0);
        });
        net.visit_params([&](std::string_view n, auto&, auto&) { net_names.emplace_back(n); });
        CHECK(ref_names == net_names);
        for (std::size_t k = 0; k <= hidden->size(); ++k)
          REQUIRE(ref.layer(k).weight() == net.layer(k).weight());
        Mat<double> x(N, 7), dy(N, out), dy2(N, 3), W(3, hidden->back());
        rng.fill_normal(x, 0.0, 1.0);
        rng.fill_normal(dy, 0.0, 1.0);
        rng.fill_normal(dy2, 0.0, 1.0);
        rng.fill_normal(W, 0.0, 1.0);

        // forward + row-selective backward
        ref.zero_grad();
        net.zero_grad();
        CHECK(max_abs(net.forward(x), ref.forward(x)) < 1e-12);
        ref.backward(dy, g, dx_row0, dx_col0);
        net.backward(dy, g, dx_row0, dx_col0);
        check_same_grads(ref, net, 1e-10);
        REQUIRE(net.input_grad().rows() == N - dx_row0);
        CHECK(max_abs(net.input_grad(), ref.input_grad()) < 1e-10);
        // every row into the parameter gradients, all of dx (the plain backward)
        ref.zero_grad();
        net.zero_grad();
        net.backward(dy, N, 0, 0);
        CHECK(max_abs(net.input_grad(), ref.backward(dy)) < 1e-10);
        check_same_grads(ref, net, 1e-10);

        // predict: the forward values without the caches
        Mat<double> y, work[2];
        net.predict(x, y, work);
        CHECK(max_abs(y, ref.output()) < 1e-12);

        // features, then a head W on them: dh = dy2 W inside the product
        ref.zero_grad();
        net.zero_grad();
        CHECK(max_abs(net.forward_features(x), ref.forward_features(x)) < 1e-12);
        ref.backward_through(dy2, W, g, dx_row0, dx_col0);
        net.backward_through(dy2, W, g, dx_row0, dx_col0);
        check_same_grads(ref, net, 1e-10);
        CHECK(max_abs(net.input_grad(), ref.input_grad()) < 1e-10);
        // features with dL/dh given
        const Mat<double> dh = dy2 * W;
        ref.zero_grad();
        net.zero_grad();
        ref.forward_features(x);
        net.forward_features(x);
        ref.backward_features(dh, N, 0, 0);
        net.backward_features(dh, N, 0, 0);
        check_same_grads(ref, net, 1e-10);
        CHECK(max_abs(net.input_grad(), ref.input_grad()) < 1e-10);
      }
    }
  }
}
