#pragma once
/// @file nn/gpt_block.hpp
/// Pre-LN GPT-2 transformer block (HF `GPT2Block`).
///
///   forward (x: (B*T, C)):
///     a   = attn(ln_1(x))                      (B*T, C)   causal_self_attention.hpp
///     h   = x + a                              (B*T, C)   cache
///     f   = c_fc(ln_2(h))                      (B*T, n_inner)
///     g   = act(f)                             relu (fused into c_fc's product) or gelu
///     m   = dropout(c_proj(g))                 (B*T, C)   resid_pdrop
///     y   = h + m
///   backward (dy):
///     dh  = dy + ln_2.backward(c_fc.backward(act.backward(c_proj.backward(dropout.backward(dy)))))
///     dx  = dh + ln_1.backward(attn.backward(dh))

#include <concepts>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/causal_self_attention.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// One GPT-2 block. Parameters (HF names): ln_1.{weight,bias}, attn.c_attn.*, attn.c_proj.*,
/// ln_2.*, mlp.c_fc.{weight (n_inner, C), bias}, mlp.c_proj.{weight (C, n_inner), bias}.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class GptBlock {
 public:
  GptBlock() = default;
  /// Zero-initialised linear weights, LayerNorms (1, 0).
  explicit GptBlock(const GptConfig& cfg)
      : act_(cfg.activation),
        ln_1_(cfg.n_embd, cfg.layer_norm_epsilon),
        attn_(cfg),
        ln_2_(cfg.n_embd, cfg.layer_norm_epsilon),
        c_fc_(cfg.n_embd, cfg.inner()),
        c_proj_(cfg.inner(), cfg.n_embd),
        drop_(cfg.resid_pdrop) {}
  /// GPT-2 init (init.hpp): N(0, 0.02), c_proj N(0, 0.02/sqrt(2 n_layer)), zero biases.
  GptBlock(const GptConfig& cfg, Rng& rng) : GptBlock(cfg) {
    init_gpt2(*this, cfg.n_layer, rng, cfg.initializer_range);
  }

  /// x: (B*T, C) -> (B*T, C).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L) {
    return forward_impl(x, B, L, nullptr);
  }
  /// With key_mask (B, T) of 0/1 (see causal_self_attention.hpp).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat& key_mask) {
    return forward_impl(x, B, L, &key_mask);
  }
  /// Mask pointer form (nullptr = no padding), used by GptStack.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat* key_mask) {
    return forward_impl(x, B, L, key_mask);
  }

  /// dy: (B*T, C) -> dx: (B*T, C). Adds into every parameter gradient.
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("GptBlock::backward", y_);
    check_same_shape("GptBlock::backward", "dy", dy, y_);
    const Eigen::Ref<const Mat<T>> dm =
        dropped_ ? Eigen::Ref<const Mat<T>>(drop_.backward(dy)) : dy;
    const Mat<T>& df = act_ == Activation::kGelu ? gelu_.backward(c_proj_.backward(dm))
                                                 : c_proj_.backward(dm, Fuse::kRelu);
    dh_ = dy + ln_2_.backward(c_fc_.backward(df));
    dx_ = dh_ + ln_1_.backward(attn_.backward(dh_));
    return dx_;
  }

  void zero_grad() {
    ln_1_.zero_grad();
    attn_.zero_grad();
    ln_2_.zero_grad();
    c_fc_.zero_grad();
    c_proj_.zero_grad();
  }
  template <class F>
  void visit_params(F&& f) {
    ln_1_.visit_params(prefixed(f, "ln_1."));
    attn_.visit_params(prefixed(f, "attn."));
    ln_2_.visit_params(prefixed(f, "ln_2."));
    c_fc_.visit_params(prefixed(f, "mlp.c_fc."));
    c_proj_.visit_params(prefixed(f, "mlp.c_proj."));
  }

  /// Dropout mode (dropout.hpp).
  void train(Rng& rng, SequenceLane lane = {}) { train_all(rng, lane, attn_, drop_); }
  void eval() { eval_all(attn_, drop_); }

  CausalSelfAttention<T>& attn() { return attn_; }
  LayerNorm<T>& ln_1() { return ln_1_; }
  LayerNorm<T>& ln_2() { return ln_2_; }
  Linear<T>& c_fc() { return c_fc_; }
  Linear<T>& c_proj() { return c_proj_; }

 private:
  const Mat<T>& forward_impl(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat* mask) {
    check_cols("GptBlock::forward", "x", x, ln_1_.weight().cols());
    const Mat<T>& a =
        mask ? attn_.forward(ln_1_.forward(x), B, L, *mask) : attn_.forward(ln_1_.forward(x), B, L);
    h_ = x + a;
    const Mat<T>& z = ln_2_.forward(h_);
    const Mat<T>& g = act_ == Activation::kGelu ? gelu_.forward(c_fc_.forward_borrowed(z))
                                                : c_fc_.forward_borrowed(z, Fuse::kRelu);
    const Mat<T>& m = c_proj_.forward_borrowed(g);
    dropped_ = drop_.active();
    y_ = h_ + (dropped_ ? drop_.forward(m) : m);
    return y_;
  }

  Activation act_ = Activation::kRelu;
  LayerNorm<T> ln_1_;
  CausalSelfAttention<T> attn_;
  LayerNorm<T> ln_2_;
  Linear<T> c_fc_, c_proj_;
  Gelu<T> gelu_;
  Dropout<T> drop_;
  bool dropped_ = false;  // dropout applied in the last forward
  Mat<T> h_, y_;          // (B*T, C)
  Mat<T> dh_, dx_;        // (B*T, C)
};

}  // namespace synthrl
