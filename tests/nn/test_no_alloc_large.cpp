// No allocation at the paper's shapes (GEMM packing buffers above Eigen's 128 KB stack limit
// are kept by detail::GemmWorkspace). Slow in Debug builds, hence its own executable.
#include "alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <utility>

#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/losses.hpp"

using namespace synthrl;

TEST_CASE("No allocation: CQL, DT and pre-training shapes (GEMM buffers are kept)", "[nn][alloc]") {
  Rng rng(1);
  FusedMlp<float> mlp(17, {256, 256}, 1, rng);  // CQL critic, batch 256
  Mat<float> x = Mat<float>::Random(256, 17), t = Mat<float>::Random(256, 1), dy;
  auto step = [&] {
    mlp.zero_grad();
    mse_loss<float>(mlp.forward(x), t, dy);
    mlp.backward(dy, 256, 0, 0);
  };
  step();
  const Counted c = counted(step);
  CHECK(c.news == 0);
  CHECK(c.eigen == 0);
  GptConfig cfg;  // C = 128, 3 layers, 1 head, n_inner 512
  GptStack<float> gpt(cfg, rng);
  for (const auto& [B, T] : {std::pair<Index, Index>{64, 60}, {2, 1024}}) {
    INFO("B = " << B << ", T = " << T);
    const Mat<float> xg = Mat<float>::Random(B * T, 128);
    auto s2 = [&] {
      gpt.forward(xg, B, T);
      gpt.backward(xg);
    };
    s2();
    const Counted c2 = counted(s2);
    CHECK(c2.news == 0);
    CHECK(c2.eigen == 0);
  }
}
