// The layers with OpenMP (synthrl::openmp): 2 threads give the 1-thread results (to 1e-12
// relative: Eigen's threaded GEMM may block its sums differently), repeated runs at a fixed
// thread count are bit-identical, and backward still matches finite differences.
#include <catch2/catch.hpp>

#include <vector>

#include "gradcheck.hpp"
#include "synthrl/nn/gpt.hpp"

using namespace synthrl;
using synthrl::test::gradcheck;
using synthrl::test::randn;

namespace {
struct Run {
  Mat<double> y, dx;
  std::vector<Mat<double>> grads;
};

Run run_stack(int threads, const Mat<double>& x, const TokenMat& mask) {
  Eigen::setNbThreads(threads);
  GptConfig cfg;
  cfg.n_embd = 16;
  cfg.n_head = 4;
  cfg.n_layer = 2;
  cfg.attn_pdrop = 0.1;
  cfg.resid_pdrop = 0.1;
  cfg.initializer_range = 0.3;
  Rng init(1), noise(2);
  GptStack<double> gpt(cfg, init);
  gpt.train(noise);
  Run r;
  r.y = gpt.forward(x, 6, 70, mask);
  r.dx = gpt.backward(x);
  gpt.visit_params([&](std::string_view, auto&, auto& g) {
    r.grads.emplace_back(Eigen::Map<const Mat<double>>(g.data(), g.rows(), g.cols()));
  });
  Eigen::setNbThreads(0);
  return r;
}

double rel(const Mat<double>& a, const Mat<double>& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}
}  // namespace

TEST_CASE("GptStack threads: 2 threads match 1 thread; fixed thread count is deterministic",
          "[nn][threads]") {
  const Mat<double> x = randn(6 * 70, 16, 3);
  TokenMat mask = TokenMat::Ones(6, 70);
  for (Index t = 0; t < 9; ++t) mask(1, t) = 0;
  const Run one = run_stack(1, x, mask), two = run_stack(2, x, mask), again = run_stack(2, x, mask);
  CHECK(rel(two.y, one.y) < 1e-12);
  CHECK(rel(two.dx, one.dx) < 1e-12);
  REQUIRE(two.grads.size() == one.grads.size());
  for (std::size_t k = 0; k < one.grads.size(); ++k) CHECK(rel(two.grads[k], one.grads[k]) < 1e-12);
  CHECK(again.y == two.y);
  CHECK(again.dx == two.dx);
}

TEST_CASE("CausalSelfAttention threads: backward matches finite differences with 2 threads",
          "[nn][threads]") {
  Eigen::setNbThreads(2);
  GptConfig cfg;
  cfg.n_embd = 8;
  cfg.n_head = 2;
  cfg.n_layer = 1;
  cfg.attn_pdrop = cfg.resid_pdrop = 0.0;
  cfg.initializer_range = 0.4;
  Rng rng(4);
  CausalSelfAttention<double> att(cfg, rng);
  TokenMat mask = TokenMat::Ones(3, 5);
  mask(0, 0) = mask(0, 1) = 0;
  auto rep = gradcheck(
      att, randn(15, 8, 5),
      [&](const Mat<double>& in) -> const Mat<double>& { return att.forward(in, 3, 5, mask); },
      [&](const Mat<double>& dy) -> Mat<double> { return att.backward(dy); }, 6, 200);
  for (const auto& [name, err] : rep.worst) {
    INFO(name);
    CHECK(err < 1e-6);
  }
  Eigen::setNbThreads(0);
}
