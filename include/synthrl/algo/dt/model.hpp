#pragma once
/// @file algo/dt/model.hpp
/// Decision Transformer (Chen et al., arXiv:2106.01345) in the variant of the paper's
/// fine-tuning code (docs/reference.md sections 2.2 and 3).
///
///   x  = tokens(batch)                       (B*3K, C)   see algo/dt/tokens.hpp
///   h  = transformer(dropout_embd(x), key mask = repeat3(batch.mask))   (B*3K, C)
///        GPT-2 blocks + ln_f (nn/gpt.hpp); no position embedding
///   hs = h[rows 3k + 1]                      (B*K, C)    outputs at the state tokens
///   p  = head(hs)                            (B*K, A)    see algo/dt/heads.hpp
/// backward: dhs = head.backward(dp); dh = scatter(dhs) into the state rows (zeros elsewhere);
///           dx = dropout.backward(transformer.backward(dh)); tokens.backward(dx).
///
/// Parameter names: transformer.h.<i>.*, transformer.ln_f.*, then the token embedding
/// (embed_timestep, embed_return, embed_state, embed_action, embed_ln), then the head's own.

#include <concepts>
#include <cstdint>
#include <string>
#include <vector>

#include "synthrl/algo/dt/batch.hpp"
#include "synthrl/algo/dt/heads.hpp"
#include "synthrl/algo/dt/tokens.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// Sizes and dropout rates of a Decision Transformer (defaults: the paper's fine-tuning model:
/// C = 128, 3 layers, 1 head, relu MLP 512, dropout 0.2 residual/MLP, 0.1 attention/embedding).
struct DtModelConfig {
  Index state_dim = 0, act_dim = 0;
  Index max_timestep = 1000;  ///< rows of the timestep table (max_ep_len; P when it is wpe)
  GptConfig gpt = default_gpt();
  double embd_pdrop = 0.1;  ///< dropout on the summed tokens

  static GptConfig default_gpt() {
    GptConfig g;
    g.resid_pdrop = 0.2;
    return g;
  }
  void validate(const char* where) const {
    require(state_dim >= 1 && act_dim >= 1, where, "state/action dims",
            shape_str(state_dim, act_dim), "both >= 1");
    require(max_timestep >= 1, where, "max_timestep", max_timestep, ">= 1");
    gpt.validate(where);
    require(embd_pdrop >= 0 && embd_pdrop < 1, where, "embd_pdrop", embd_pdrop, "in [0, 1)");
  }
};

/// Decision Transformer with policy-chosen token order and action head.
/// @tparam T float or double. @tparam Order a `DtTokenOrder`. @tparam Head an action head
/// template (`DtActionHead`).
template <std::floating_point T, DtTokenOrder Order = LnThenTimestep,
          template <class> class Head = TiedActionHead>
requires DtActionHead<Head, T>
class DecisionTransformer {
 public:
  using Scalar = T;
  using Tokens = DtTokens<T, Order>;
  static constexpr bool kTiedHead = Head<T>::kTied;

  /// Fresh model: HF GPT-2 init for the transformer, PyTorch defaults for the embeddings and
  /// the head, timestep table N(0, 1) (the baseline DT of the paper).
  DecisionTransformer(const DtModelConfig& cfg, Rng& rng)
      : cfg_((cfg.validate("DecisionTransformer::DecisionTransformer"), cfg)),
        stack_(cfg.gpt, rng),
        tokens_(cfg.state_dim, cfg.act_dim, cfg.gpt.n_embd, cfg.max_timestep, rng),
        head_(cfg.gpt.n_embd, cfg.act_dim, rng),
        drop_(cfg.embd_pdrop) {}

  const DtModelConfig& config() const { return cfg_; }

  /// Dropout mode; `lane`: the sequences this replica works on (nn/dropout.hpp).
  void train(Rng& rng, SequenceLane lane = {}) { train_all(rng, lane, drop_, stack_); }
  void eval() { eval_all(drop_, stack_); }

  /// Predicted actions at every step of the batch: (B*K, A), tanh-bounded.
  const Mat<T>& forward(const DtBatch<T>& batch) {
    constexpr const char* kWhere = "DecisionTransformer::forward";
    require(batch.B >= 1 && batch.K >= 1, kWhere, "batch shape", shape_str(batch.B, batch.K),
            "(>= 1, >= 1)");
    for (std::int32_t t : batch.timesteps)
      if (t < 0 || t >= cfg_.max_timestep)
        fail<OutOfRange>(kWhere, "timestep", t, "[0, " + std::to_string(cfg_.max_timestep) + ")");
    const Index N = batch.B * batch.K;
    require(batch.mask.size() == N, kWhere, "mask size", batch.mask.size(), N);
    const Mat<T>& x = tokens_.forward(batch);
    mask3_.resize(batch.B, 3 * batch.K);
    for (Index i = 0; i < N; ++i)
      for (Index j = 0; j < 3; ++j) mask3_.data()[3 * i + j] = batch.mask(i) != T(0) ? 1 : 0;
    const Mat<T>& h = stack_.forward(drop_.forward(x), batch.B, 3 * batch.K, mask3_);
    hs_.resize(N, cfg_.gpt.n_embd);
    for (Index i = 0; i < N; ++i) hs_.row(i) = h.row(3 * i + 1);
    return head_.forward(tokens_, hs_);
  }

  /// dpred: (B*K, A). Adds into every parameter gradient.
  void backward(Eigen::Ref<const Mat<T>> dpred) {
    const Mat<T>& dhs = head_.backward(tokens_, dpred);
    const Index N = dhs.rows();
    dh_.setZero(3 * N, cfg_.gpt.n_embd);
    for (Index i = 0; i < N; ++i) dh_.row(3 * i + 1) = dhs.row(i);
    tokens_.backward(drop_.backward(stack_.backward(dh_)));
  }

  void zero_grad() { zero_grads(*this); }

  template <class F>
  void visit_params(F&& f) {
    stack_.visit_params(prefixed(f, "transformer."));
    tokens_.visit_params(f);
    head_.visit_params(f);
  }

  GptStack<T>& transformer() { return stack_; }
  Tokens& tokens() { return tokens_; }
  Head<T>& head() { return head_; }

 private:
  DtModelConfig cfg_;
  GptStack<T> stack_;
  Tokens tokens_;
  Head<T> head_;
  Dropout<T> drop_;
  TokenMat mask3_;  // (B, 3K) key mask, 1 = real step
  Mat<T> hs_;       // (B*K, C)
  Mat<T> dh_;       // (B*3K, C)
};

/// The paper's DT+Synthetic model (timestep table = pre-trained wpe, tied action head).
template <std::floating_point T>
using PretrainedDt = DecisionTransformer<T, LnThenTimestep, TiedActionHead>;
/// The paper's baseline DT (own timestep table, Linear + tanh action head).
template <std::floating_point T>
using BaselineDt = DecisionTransformer<T, LnThenTimestep, LinearActionHead>;

}  // namespace synthrl
