#pragma once
/// @file algo/dt/tokens.hpp
/// The Decision Transformer's input tokens: per step t of a window, three tokens
/// (R̂_t, s_t, a_t), each a linear embedding, interleaved into 3K rows per sample.
///
/// Forward, `LnThenTimestep` (Reid et al., arXiv:2201.12122; the paper's fine-tuning code):
///   e_R = embed_return(R̂)    e_s = embed_state(s)    e_a = embed_action(a)     (B*K, C) each
///   z   = stack(e_R, e_s, e_a)                     row b*3K + 3k + {0, 1, 2}    (B*3K, C)
///   y   = embed_ln(z) + repeat3(embed_timestep[t])                              (B*3K, C)
/// backward:
///   dtable[t] += sum of the 3 rows of dy of step t     (from + repeat3(table[t]))
///   dz = embed_ln.backward(dy)                          (from embed_ln(z))
///   unstack dz into de_R, de_s, de_a and back through the three Linear layers.
///
/// Forward, `TimestepThenLn` (kzl/decision-transformer, arXiv:2106.01345):
///   y = embed_ln(stack(e_R + τ, e_s + τ, e_a + τ)),  τ = embed_timestep[t]
/// backward: dz = embed_ln.backward(dy); dtable[t] += sum of the 3 rows of dz; unstack as above.
///
/// Parameter names: embed_timestep.weight (T_max, C), embed_return.{weight,bias},
/// embed_state.{weight,bias}, embed_action.{weight,bias}, embed_ln.{weight,bias}.

#include <concepts>
#include <cstdint>
#include <span>
#include <string>

#include "synthrl/algo/dt/batch.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/embedding.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// Embedding order of the reference fine-tuning code: LayerNorm, then the timestep embedding.
struct LnThenTimestep {
  static constexpr bool kLnFirst = true;
  static constexpr const char* kName = "ln_then_timestep";
};
/// Order of the original Decision Transformer: timestep embedding added, then LayerNorm.
struct TimestepThenLn {
  static constexpr bool kLnFirst = false;
  static constexpr const char* kName = "timestep_then_ln";
};

/// An embedding-order policy.
template <class P>
concept DtTokenOrder = requires {
  { P::kLnFirst } -> std::convertible_to<bool>;
  { P::kName } -> std::convertible_to<const char*>;
};

/// Token embedding of the Decision Transformer (see file header).
/// @tparam T float or double. @tparam Order a `DtTokenOrder`.
template <std::floating_point T, DtTokenOrder Order = LnThenTimestep>
class DtTokens {
 public:
  DtTokens() = default;
  /// PyTorch default init for the three Linear layers, LayerNorm (1, 0), timestep table N(0, 1).
  DtTokens(Index state_dim, Index act_dim, Index C, Index max_timestep, Rng& rng)
      : C_(C),
        timestep_(max_timestep, C, rng),
        ret_(1, C, rng),
        state_(state_dim, C, rng),
        action_(act_dim, C, rng),
        ln_(C) {}

  Index width() const { return C_; }
  Index state_dim() const { return state_.in_features(); }
  Index act_dim() const { return action_.in_features(); }
  Index max_timestep() const { return timestep_.num_embeddings(); }

  /// batch -> tokens (B*3K, C).
  const Mat<T>& forward(const DtBatch<T>& b) {
    constexpr const char* kWhere = "DtTokens::forward";
    check_cols(kWhere, "states", b.states, state_dim());
    check_cols(kWhere, "actions", b.actions, act_dim());
    const Index N = b.B * b.K, C = width();
    require(b.states.rows() == N && b.actions.rows() == N && b.rtg.rows() == N &&
                static_cast<Index>(b.timesteps.size()) == N,
            kWhere, "batch rows", b.states.rows(), N);
    const Mat<T>& er = ret_.forward(b.rtg);
    const Mat<T>& es = state_.forward(b.states);
    const Mat<T>& ea = action_.forward(b.actions);
    const Mat<T>& tau = timestep_.forward(std::span<const std::int32_t>(b.timesteps));  // (N, C)
    z_.resize(3 * N, C);
    for (Index i = 0; i < N; ++i) {
      if constexpr (Order::kLnFirst) {
        z_.row(3 * i) = er.row(i);
        z_.row(3 * i + 1) = es.row(i);
        z_.row(3 * i + 2) = ea.row(i);
      } else {
        z_.row(3 * i) = er.row(i) + tau.row(i);
        z_.row(3 * i + 1) = es.row(i) + tau.row(i);
        z_.row(3 * i + 2) = ea.row(i) + tau.row(i);
      }
    }
    const Mat<T>& zn = ln_.forward(z_);
    if constexpr (Order::kLnFirst) {
      y_.resize(3 * N, C);
      for (Index i = 0; i < N; ++i)
        for (Index j = 0; j < 3; ++j) y_.row(3 * i + j) = zn.row(3 * i + j) + tau.row(i);
      return y_;
    } else {
      return zn;
    }
  }

  /// dy: (B*3K, C). Adds into every parameter gradient (no input gradient).
  void backward(Eigen::Ref<const Mat<T>> dy) {
    const Index N3 = z_.rows(), C = width();
    require_forwarded("DtTokens::backward", z_);
    check_shape("DtTokens::backward", "dy", dy, N3, C);
    const Index N = N3 / 3;
    dtau_.resize(N, C);
    if constexpr (Order::kLnFirst) {
      for (Index i = 0; i < N; ++i)
        dtau_.row(i) = dy.row(3 * i) + dy.row(3 * i + 1) + dy.row(3 * i + 2);
    }
    const Mat<T>& dz = ln_.backward(dy);
    if constexpr (!Order::kLnFirst) {
      for (Index i = 0; i < N; ++i)
        dtau_.row(i) = dz.row(3 * i) + dz.row(3 * i + 1) + dz.row(3 * i + 2);
    }
    timestep_.backward(dtau_);
    de_.resize(N, C);
    for (int j = 0; j < 3; ++j) {
      for (Index i = 0; i < N; ++i) de_.row(i) = dz.row(3 * i + j);
      if (j == 0) ret_.backward(de_);
      if (j == 1) state_.backward(de_);
      if (j == 2) action_.backward(de_);
    }
  }

  void zero_grad() {
    timestep_.zero_grad();
    ret_.zero_grad();
    state_.zero_grad();
    action_.zero_grad();
    ln_.zero_grad();
  }

  template <class F>
  void visit_params(F&& f) {
    timestep_.visit_params(prefixed(f, "embed_timestep."));
    ret_.visit_params(prefixed(f, "embed_return."));
    state_.visit_params(prefixed(f, "embed_state."));
    action_.visit_params(prefixed(f, "embed_action."));
    ln_.visit_params(prefixed(f, "embed_ln."));
  }

  Embedding<T>& timestep() { return timestep_; }
  Linear<T>& embed_action() { return action_; }
  Linear<T>& embed_state() { return state_; }
  Linear<T>& embed_return() { return ret_; }
  LayerNorm<T>& embed_ln() { return ln_; }

 private:
  Index C_ = 0;
  Embedding<T> timestep_;  // (T_max, C)
  Linear<T> ret_, state_, action_;
  LayerNorm<T> ln_;
  Mat<T> z_;     // (B*3K, C) stacked (pre-LN) tokens
  Mat<T> y_;     // (B*3K, C) output (LnThenTimestep)
  Mat<T> dtau_;  // (B*K, C)
  Mat<T> de_;    // (B*K, C)
};

}  // namespace synthrl
