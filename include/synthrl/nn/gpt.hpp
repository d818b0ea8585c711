#pragma once
/// @file nn/gpt.hpp
/// GPT-2 transformer trunk (HF `GPT2Model` without the embedding tables and without the
/// embedding dropout): the caller sums token / position / modality embeddings and applies
/// embd_pdrop dropout itself, then this stack computes
///
///   forward:  h_0 = x                              (B*T, C)
///             h_{l+1} = block_l(h_l)               gpt_block.hpp
///             y = ln_f(h_L)                        (B*T, C)
///   backward: dh_L = ln_f.backward(dy); dh_l = block_l.backward(dh_{l+1}); dx = dh_0
///
/// Parameter names as HF: "h.<l>.ln_1.weight", "h.<l>.attn.c_attn.weight", ..., "ln_f.bias".

#include <concepts>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/gpt_block.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// n_layer pre-LN blocks plus the final LayerNorm `ln_f`.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class GptStack {
 public:
  GptStack() = default;
  /// Zero-initialised linear weights (for loading checkpoints).
  explicit GptStack(const GptConfig& cfg) : cfg_(cfg), ln_f_(cfg.n_embd, cfg.layer_norm_epsilon) {
    cfg.validate("GptStack::GptStack");
    h_.reserve(static_cast<std::size_t>(cfg.n_layer));
    for (Index l = 0; l < cfg.n_layer; ++l) h_.emplace_back(cfg);
  }
  /// HF GPT-2 init of every parameter (init.hpp), in visiting order.
  GptStack(const GptConfig& cfg, Rng& rng) : GptStack(cfg) {
    init_gpt2(*this, cfg.n_layer, rng, cfg.initializer_range);
  }

  /// x: (B*T, C) summed embeddings -> (B*T, C) hidden states after ln_f.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L) {
    return forward_impl(x, B, L, nullptr);
  }
  /// With key_mask (B, T): 1 = real token, 0 = padding (causal_self_attention.hpp).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat& key_mask) {
    return forward_impl(x, B, L, &key_mask);
  }

  /// dy: (B*T, C) -> dx: (B*T, C), the gradient w.r.t. the summed embeddings.
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    const Mat<T>* g = &ln_f_.backward(dy);
    for (std::size_t l = h_.size(); l-- > 0;) g = &h_[l].backward(*g);
    return *g;
  }

  void zero_grad() {
    for (auto& b : h_) b.zero_grad();
    ln_f_.zero_grad();
  }
  template <class F>
  void visit_params(F&& f) {
    for (std::size_t l = 0; l < h_.size(); ++l) {
      const std::string prefix = "h." + std::to_string(l) + ".";
      h_[l].visit_params(prefixed(f, prefix));
    }
    ln_f_.visit_params(prefixed(f, "ln_f."));
  }

  /// Dropout mode for every dropout site (dropout.hpp); `rng` is borrowed.
  void train(Rng& rng, SequenceLane lane = {}) {
    for (auto& b : h_) b.train(rng, lane);
  }
  void eval() {
    for (auto& b : h_) b.eval();
  }

  const GptConfig& config() const { return cfg_; }
  GptBlock<T>& block(std::size_t l) { return h_.at(l); }
  LayerNorm<T>& ln_f() { return ln_f_; }

 private:
  const Mat<T>& forward_impl(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat* mask) {
    constexpr const char* kWhere = "GptStack::forward";
    require(B >= 1 && L >= 1, kWhere, "B, T", shape_str(B, L), "both >= 1");
    check_shape(kWhere, "x", x, B * L, cfg_.n_embd);
    const Mat<T>* h = &h_.front().forward(x, B, L, mask);
    for (std::size_t l = 1; l < h_.size(); ++l) h = &h_[l].forward(*h, B, L, mask);
    return ln_f_.forward(*h);
  }

  GptConfig cfg_;
  std::vector<GptBlock<T>> h_;
  LayerNorm<T> ln_f_;
};

}  // namespace synthrl
