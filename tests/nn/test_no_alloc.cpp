// After one warm-up step at a given shape, forward + backward of a FusedMlp and a GptStack allocate
// nothing (operator new counted, Eigen's allocator forbidden; see alloc_counter.hpp).
#include "alloc_counter.hpp"

#include <catch2/catch.hpp>

#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/losses.hpp"

using namespace synthrl;

TEST_CASE("No allocation: the counters see allocations", "[nn][alloc]") {
  const Counted c = counted([] {
    Mat<float> m(64, 64);  // Eigen heap allocation while forbidden
    m.setZero();
    int* volatile p = new int(3);  // operator new (volatile: not elided)
    delete p;
  });
  CHECK(c.news == 1);
  CHECK(c.eigen >= 1);
}

TEST_CASE("No allocation: FusedMlp forward + MSE + backward after warm-up", "[nn][alloc]") {
  Rng rng(1);
  FusedMlp<float> mlp(17, {64, 64}, 6, rng);
  Mat<float> x = Mat<float>::Random(32, 17), t = Mat<float>::Random(32, 6), dy;
  auto step = [&] {
    mlp.zero_grad();
    const Mat<float>& y = mlp.forward(x);
    mse_loss<float>(y, t, dy);
    mlp.backward(dy, 32, 0, 0);
  };
  step();  // warm-up: buffers take their shapes
  const Counted c = counted(step);
  CHECK(c.news == 0);
  CHECK(c.eigen == 0);
}

TEST_CASE("No allocation: GptStack forward + backward with mask and dropout after warm-up",
          "[nn][alloc]") {
  GptConfig cfg;
  cfg.n_embd = 32;
  cfg.n_head = 2;
  cfg.n_layer = 2;
  cfg.activation = Activation::kGelu;
  Rng init(2), noise(3);
  GptStack<float> gpt(cfg, init);
  gpt.train(noise);
  const Index B = 3, T = 12;
  Mat<float> x = Mat<float>::Random(B * T, 32), dy = Mat<float>::Random(B * T, 32);
  TokenMat mask = TokenMat::Ones(B, T);
  mask(0, 0) = mask(0, 1) = 0;
  auto step = [&] {
    gpt.zero_grad();
    gpt.forward(x, B, T, mask);
    gpt.backward(dy);
  };
  step();
  const Counted c = counted(step);
  CHECK(c.news == 0);
  CHECK(c.eigen == 0);
  gpt.eval();
  step();
  const Counted c2 = counted([&] {
    gpt.forward(x, B, T);
    gpt.backward(dy);
  });
  CHECK(c2.news == 0);
  CHECK(c2.eigen == 0);
}
