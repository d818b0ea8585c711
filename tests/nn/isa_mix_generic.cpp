// Compiled without AVX-512 flags (tests/nn/CMakeLists.txt); see isa_mix.hpp.
#include <cstdint>

#include "isa_mix.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/nn/fused_mlp.hpp"

#if defined(__AVX512F__)
#error "isa_mix_generic.cpp must be compiled without AVX-512"
#endif

namespace synthrl::test {

Mat<float> generic_fused_mlp(const Mat<float>& x, const Mat<float>& dy, std::uint64_t seed) {
  Rng rng(seed);
  FusedMlp<float> net(7, {300, 40}, 3, rng);
  Mat<float> out(x.rows(), 3 + 7);
  out.leftCols(3) = net.forward(x);
  net.backward(dy, x.rows(), 0, 0);
  out.rightCols(7) = net.input_grad();
  return out;
}

std::size_t generic_fused_mlp_size() { return sizeof(FusedMlp<float>); }

}  // namespace synthrl::test
