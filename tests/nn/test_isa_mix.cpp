// One program, two instruction sets: FusedMlp<float> in this translation unit (the build's
// flags) and in isa_mix_generic.cpp (no AVX-512) has one layout, and both compute the same
// values; the AVX-512 kernel is chosen from the CPU, not from either unit's flags.
#include <catch2/catch.hpp>

#include "isa_mix.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/nn/fused_mlp.hpp"

using namespace synthrl;

TEST_CASE("FusedMlp: translation units with and without AVX-512 flags agree", "[nn][isa]") {
  CHECK(sizeof(FusedMlp<float>) == test::generic_fused_mlp_size());
  Rng rng(3);
  Mat<float> x(600, 7), dy(600, 3);
  rng.fill_normal(x, 0.0, 1.0);
  rng.fill_normal(dy, 0.0, 1.0);
  Rng init(11);
  FusedMlp<float> net(7, {300, 40}, 3, init);
  const Mat<float> y = net.forward(x);
  net.backward(dy, x.rows(), 0, 0);
  const Mat<float> generic = test::generic_fused_mlp(x, dy, 11);
  const auto close = [](const Mat<float>& a, const Mat<float>& b) {
    return ((a - b).cwiseAbs().array() <= 1e-5f * (1.0f + b.cwiseAbs().array())).all();
  };
  CHECK(close(generic.leftCols(3), y));
  CHECK(close(generic.rightCols(7), net.input_grad()));
}
