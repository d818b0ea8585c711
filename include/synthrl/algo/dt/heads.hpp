#pragma once
/// @file algo/dt/heads.hpp
/// Action heads of the Decision Transformer, applied to the transformer outputs at the state
/// tokens h (N, C), N = B*K.
///
/// `TiedActionHead` (the paper's `--share_input_output_proj`): no parameters of its own,
///   forward:  p = tanh(h W_a)         W_a = embed_action.weight  (C, A)      p: (N, A)
///   backward: dz = dp * (1 - p^2)     (from tanh)
///             dW_a += h^T dz          (added into embed_action's weight gradient)
///             dh = dz W_a^T           (overwritten)
///
/// `LinearActionHead` (the baseline DT): predict_action = Linear(C, A) then tanh,
///   forward:  p = tanh(h W^T + b);    backward through tanh, then the Linear layer.
///   Parameters predict_action.{weight (A, C), bias (1, A)}.

#include <concepts>

#include "synthrl/algo/dt/tokens.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// tanh(h W_a) with W_a tied to the action embedding's weight.
template <std::floating_point T>
class TiedActionHead {
 public:
  static constexpr bool kTied = true;
  static constexpr const char* kName = "tied";
  TiedActionHead() = default;
  TiedActionHead(Index /*C*/, Index /*A*/, Rng& /*rng*/) {}

  template <class Tokens>
  const Mat<T>& forward(Tokens& tokens, Eigen::Ref<const Mat<T>> h) {
    const Mat<T>& W = tokens.embed_action().weight();  // (C, A)
    check_cols("TiedActionHead::forward", "h", h, W.rows());
    h_ = h;
    p_.noalias() = h_ * W;
    p_ = p_.array().tanh();
    return p_;
  }
  template <class Tokens>
  const Mat<T>& backward(Tokens& tokens, Eigen::Ref<const Mat<T>> dp) {
    require_forwarded("TiedActionHead::backward", p_);
    check_same_shape("TiedActionHead::backward", "dp", dp, p_);
    dz_ = dp.array() * (T(1) - p_.array().square());
    tokens.embed_action().weight_grad().noalias() += h_.transpose() * dz_;
    dh_.noalias() = dz_ * tokens.embed_action().weight().transpose();
    return dh_;
  }
  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

 private:
  Mat<T> h_;       // (N, C)
  Mat<T> p_, dz_;  // (N, A)
  Mat<T> dh_;      // (N, C)
};

/// tanh(Linear(C, A)(h)) with its own parameters.
template <std::floating_point T>
class LinearActionHead {
 public:
  static constexpr bool kTied = false;
  static constexpr const char* kName = "linear";
  LinearActionHead() = default;
  LinearActionHead(Index C, Index A, Rng& rng) : fc_(C, A, rng) {}

  template <class Tokens>
  const Mat<T>& forward(Tokens&, Eigen::Ref<const Mat<T>> h) {
    p_ = fc_.forward(h).array().tanh();
    return p_;
  }
  template <class Tokens>
  const Mat<T>& backward(Tokens&, Eigen::Ref<const Mat<T>> dp) {
    require_forwarded("LinearActionHead::backward", p_);
    check_same_shape("LinearActionHead::backward", "dp", dp, p_);
    dz_ = dp.array() * (T(1) - p_.array().square());
    return fc_.backward(dz_);
  }
  void zero_grad() { fc_.zero_grad(); }
  template <class F>
  void visit_params(F&& f) {
    fc_.visit_params(prefixed(f, "predict_action."));
  }
  Linear<T>& linear() { return fc_; }

 private:
  Linear<T> fc_;
  Mat<T> p_, dz_;  // (N, A)
};

/// An action-head policy: a class template over the scalar type, built from (C, A, rng), with
/// forward(tokens, h (N, C)) -> p (N, A) and backward(tokens, dp) -> dh (N, C) taking the token
/// module (for weight tying), and its parameters for the optimiser (visit_params). A user head
/// is any template with these members (tests/dt/test_dt_head.cpp has two).
template <template <class> class H, class T>
concept DtActionHead = std::floating_point<T> &&
    std::constructible_from<H<T>, Index, Index, Rng&>&& requires(H<T>& h, DtTokens<T>& tok,
                                                                 const Mat<T>& x) {
  { h.forward(tok, x) } -> std::same_as<const Mat<T>&>;
  { h.backward(tok, x) } -> std::same_as<const Mat<T>&>;
  h.zero_grad();
  h.visit_params([](const auto&, auto&, auto&) {});
  { H<T>::kTied } -> std::convertible_to<bool>;
};

}  // namespace synthrl
