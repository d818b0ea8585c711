#pragma once
/// @file nn/gpt_lm.hpp
/// GPT-2 language model (Radford et al. 2019) as used for the paper's synthetic pre-training
/// (docs/reference.md section 2.1): token table wte (V, C), learned positions wpe (P, C), a
/// `GptStack` (pre-LN blocks + ln_f) and an LM head tied to wte.
///
///   forward:  x  = wte[tok] + wpe[pos]            tok: (B, T) ids, pos = 0..T-1    x: (B*T, C)
///             h  = stack(dropout_embd(x))      (blocks + ln_f: nn/gpt.hpp) h: (B*T, C) z  = h
///             wte^T                                                     z: (B*T, V)
///   loss (next token): L = mean over b, t < T-1 of CE(z[b, t], tok[b, t+1])
///   loss (targets):    L = mean over b, t of CE(z[b, t], y[b, t])  (Identity / Mapping tasks)
///   backward: dz = (softmax(z) - onehot) / K                         (from the cross-entropy)
///             dwte += dz^T h  (head),  dh = dz wte                   (from z = h wte^T)
///             dx = dropout.backward(stack.backward(dh))
///             dwte[tok] += dx, dwpe[pos] += dx                       (from the two lookups)
///
/// The logits are computed one sequence at a time ((T, V) at once), so memory does not grow with
/// B*T*V. Parameter names follow HF's GPT2Model: wte.weight, wpe.weight, h.<i>.*, ln_f.*.

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/embedding.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/losses.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// Sizes of the GPT LM (defaults: the paper's pre-training model: V = 100, P = 1024, C = 128,
/// 3 layers, 1 head, relu MLP 512, dropouts 0.1).
struct GptLmConfig {
  Index vocab = 100;        ///< V
  Index positions = 1024;   ///< P, the longest context
  GptConfig gpt{};          ///< the transformer
  double embd_pdrop = 0.1;  ///< dropout on wte + wpe

  void validate(const char* where) const {
    require(vocab >= 1, where, "vocab", vocab, ">= 1");
    require(positions >= 1, where, "positions", positions, ">= 1");
    gpt.validate(where);
    require(embd_pdrop >= 0 && embd_pdrop < 1, where, "embd_pdrop", embd_pdrop, "in [0, 1)");
    const long double embeddings = (static_cast<long double>(vocab) + positions) * gpt.n_embd;
    require(embeddings <= GptConfig::kMaxParameters, where,
            "embedding parameters ((vocab + positions) x n_embd)", static_cast<double>(embeddings),
            "<= 2^30");
  }
};

/// The GPT-2 LM with tied head and hand-written backward.
/// @tparam T float or double.
template <std::floating_point T>
class GptLm {
 public:
  /// HF GPT-2 init: weights N(0, 0.02), residual projections N(0, 0.02 / sqrt(2 layers)),
  /// biases 0, LayerNorm (1, 0); wte and wpe N(0, 0.02).
  GptLm(const GptLmConfig& cfg, Rng& rng)
      : cfg_((cfg.validate("GptLm::GptLm"), cfg)),
        wte_(cfg.vocab, cfg.gpt.n_embd),
        wpe_(cfg.positions, cfg.gpt.n_embd),
        drop_(cfg.embd_pdrop),
        stack_(cfg.gpt) {
    init_gpt2(*this, cfg.gpt.n_layer, rng, cfg.gpt.initializer_range);
  }

  const GptLmConfig& config() const { return cfg_; }

  /// Dropout mode; `lane`: the sequences this replica works on (nn/dropout.hpp).
  void train(Rng& rng, SequenceLane lane = {}) { train_all(rng, lane, drop_, stack_); }
  void eval() { eval_all(drop_, stack_); }

  /// Hidden states for tokens (B, T): (B*T, C). Throws OutOfRange on ids outside [0, V) and
  /// InvalidArgument when T exceeds the context P.
  const Mat<T>& hidden(const TokenMat& tokens) {
    constexpr const char* kWhere = "GptLm::forward";
    const Index B = tokens.rows(), L = tokens.cols();
    require(B >= 1 && L >= 1, kWhere, "tokens shape", shape_str(B, L), "(>= 1, >= 1)");
    if (L > cfg_.positions)
      fail<InvalidArgument>(kWhere, "sequence length", L,
                            "<= the model's context " + std::to_string(cfg_.positions));
    const Mat<T>& te = wte_.forward(tokens);  // (B*T, C), checks ids
    pos_.resize(static_cast<std::size_t>(B * L));
    for (Index b = 0; b < B; ++b)
      for (Index t = 0; t < L; ++t)
        pos_[static_cast<std::size_t>(b * L + t)] = static_cast<std::int32_t>(t);
    const Mat<T>& pe = wpe_.forward(std::span<const std::int32_t>(pos_));
    x_ = te + pe;
    B_ = B;
    L_ = L;
    return stack_.forward(drop_.forward(x_), B, L);
  }

  /// Logits (B*T, V) for tokens (B, T) (whole batch at once; for tests and small models).
  const Mat<T>& forward(const TokenMat& tokens) {
    const Mat<T>& h = hidden(tokens);
    logits_.noalias() = h * wte_.weight().transpose();
    return logits_;
  }

  /// Mean cross-entropy; with `targets` (B, T) every position t is trained to emit
  /// targets(b, t), without them position t < T-1 is trained to emit tokens(b, t+1).
  /// With `backward` the gradients are added into every parameter.
  /// `batch_sequences` (>= B; 0 = B): the mean is taken as if over that many sequences, so a
  /// replica working on part of a batch returns (and differentiates) its share of the batch mean.
  T loss(const TokenMat& tokens, const TokenMat* targets = nullptr, bool backward = true,
         Index batch_sequences = 0) {
    require(batch_sequences == 0 || batch_sequences >= tokens.rows(), "GptLm::loss",
            "batch_sequences", batch_sequences, "0 or >= " + std::to_string(tokens.rows()));
    const Mat<T>& h = hidden(tokens);
    const Index B = B_, L = L_, V = cfg_.vocab, C = cfg_.gpt.n_embd;
    if (targets) {
      check_shape("GptLm::loss", "targets", *targets, B, L);
    } else {
      require(L >= 2, "GptLm::loss", "sequence length", L, ">= 2 for next-token prediction");
    }
    const Index per_seq = targets ? L : L - 1;
    const Index Bn = batch_sequences > 0 ? batch_sequences : B;
    const T inv = T(1) / static_cast<T>(Bn * per_seq);
    dh_.resize(B * L, C);
    double total = 0.0;
    for (Index b = 0; b < B; ++b) {
      auto hb = h.middleRows(b * L, L);                // (T, C)
      zb_.noalias() = hb * wte_.weight().transpose();  // (T, V)
      dzb_.resize(L, V);
      for (Index t = 0; t < L; ++t) {
        std::int32_t y;
        if (targets) {
          y = (*targets)(b, t);
        } else if (t + 1 < L) {
          y = tokens(b, t + 1);
        } else {
          dzb_.row(t).setZero();
          continue;
        }
        if (y < 0 || y >= V)
          fail<OutOfRange>("GptLm::loss",
                           "target at (" + std::to_string(b) + ", " + std::to_string(t) + ")", y,
                           "[0, " + std::to_string(V) + ")");
        const T mx = zb_.row(t).maxCoeff();
        dzb_.row(t) = (zb_.row(t).array() - mx).exp();
        const T sum = dzb_.row(t).sum();
        total += static_cast<double>(std::log(sum) + mx - zb_(t, y));
        dzb_.row(t) *= inv / sum;
        dzb_(t, y) -= inv;
      }
      if (backward) {
        wte_.weight_grad().noalias() += dzb_.transpose() * hb;      // (V, C)
        dh_.middleRows(b * L, L).noalias() = dzb_ * wte_.weight();  // (T, C)
      }
    }
    if (backward) {
      const Mat<T>& dx = drop_.backward(stack_.backward(dh_));
      wte_.backward(dx);
      wpe_.backward(dx);
    }
    return static_cast<T>(total / static_cast<double>(Bn * per_seq));
  }

  void zero_grad() { zero_grads(*this); }

  template <class F>
  void visit_params(F&& f) {
    wte_.visit_params(prefixed(f, "wte."));
    wpe_.visit_params(prefixed(f, "wpe."));
    stack_.visit_params(f);
  }

  Embedding<T>& wte() { return wte_; }
  Embedding<T>& wpe() { return wpe_; }
  GptStack<T>& stack() { return stack_; }

 private:
  GptLmConfig cfg_;
  Embedding<T> wte_, wpe_;  // (V, C), (P, C)
  Dropout<T> drop_;
  GptStack<T> stack_;
  std::vector<std::int32_t> pos_;  // (B*T)
  Index B_ = 0, L_ = 0;
  Mat<T> x_;         // (B*T, C) summed embeddings
  Mat<T> logits_;    // (B*T, V)
  Mat<T> zb_, dzb_;  // (T, V) one sequence's logits and their gradient
  Mat<T> dh_;        // (B*T, C)
};

}  // namespace synthrl
