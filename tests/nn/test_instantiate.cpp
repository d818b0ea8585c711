// Every nn class template and loss, explicitly instantiated for float and double, so each member
// compiles at least once; plus a float forward/backward smoke check of the GPT stack.
#include <catch2/catch.hpp>

#include "synthrl/nn/nn.hpp"

namespace synthrl {
#define SYNTHRL_NN_INSTANTIATE(T)                                                               \
  template class Linear<T>;                                                                     \
  template class detail::OutputCachedActivation<T, detail::ReluFn>; /* ReLU<T> */               \
  template class detail::OutputCachedActivation<T, detail::TanhFn>; /* Tanh<T> */               \
  template class Gelu<T>;                                                                       \
  template class LayerNorm<T>;                                                                  \
  template class Embedding<T>;                                                                  \
  template class Dropout<T>;                                                                    \
  template class CausalSelfAttention<T>;                                                        \
  template class GptBlock<T>;                                                                   \
  template class GptStack<T>;                                                                   \
  template class Mlp<T>;                                                                        \
  template class FusedMlp<T>;                                                                   \
  template class TanhGaussian<T>;                                                               \
  template T mse_loss<T>(Eigen::Ref<const Mat<T>>, Eigen::Ref<const Mat<T>>, Mat<T>&);          \
  template T mse_loss<T>(Eigen::Ref<const Mat<T>>, Eigen::Ref<const Mat<T>>,                    \
                         Eigen::Ref<const Vec<T>>, Mat<T>&);                                    \
  template T cross_entropy<T>(Eigen::Ref<const Mat<T>>, std::span<const std::int32_t>, Mat<T>&, \
                              std::int32_t);
SYNTHRL_NN_INSTANTIATE(float)
SYNTHRL_NN_INSTANTIATE(double)
#undef SYNTHRL_NN_INSTANTIATE
}  // namespace synthrl

using namespace synthrl;

TEST_CASE("GptStack<float>: agrees with GptStack<double> to float precision", "[nn][float]") {
  GptConfig cfg;
  cfg.n_embd = 16;
  cfg.n_head = 2;
  cfg.n_layer = 2;
  cfg.attn_pdrop = cfg.resid_pdrop = 0.0;
  cfg.initializer_range = 0.3;
  Rng r1(5), r2(5);
  GptStack<float> gf(cfg, r1);
  GptStack<double> gd(cfg, r2);
  Rng rx(6);
  Mat<double> x(2 * 7, 16);
  rx.fill_normal(x, 0.0, 1.0);
  const Mat<float> xf = x.cast<float>();
  const Mat<double> yd = gd.forward(x, 2, 7);
  const Mat<float> yf = gf.forward(xf, 2, 7);
  CHECK((yf.cast<double>() - yd).cwiseAbs().maxCoeff() < 1e-4);
  const Mat<double> dxd = gd.backward(x);
  const Mat<float> dxf = gf.backward(xf);
  CHECK((dxf.cast<double>() - dxd).cwiseAbs().maxCoeff() / dxd.cwiseAbs().maxCoeff() < 1e-4);
}
