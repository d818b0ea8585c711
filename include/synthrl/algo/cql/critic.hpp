#pragma once
/// @file algo/cql/critic.hpp
/// CQL critic Q(s, a) with the forward-dynamics pre-training head (docs/reference.md section 5):
///
///   x = concat(s, a)                        (N, S + A)
///   h = relu(W1 relu(W0 x + b0) + b1)       (N, H)     "fc0", "fc1" (PyTorch default init)
///   Q(s, a)      = h w_q^T + b_q            (N, 1)     "last_fc_layer"      xavier(0.01), b = 0
///   s'_hat(s, a) = h W_n^T + b_n            (N, S)     "hidden_to_next_obs" xavier(0.01), b = 0
///
/// Both heads read the same features; CQL fine-tuning uses only Q, pre-training only s'_hat.
/// Backward formulas are in nn/fused_mlp.hpp, nn/mlp.hpp; the next-obs head adds
///   dW_n += ds'^T h,  db_n += sum ds',  dh = ds' W_n (formed inside FusedMlp::backward_through).

#include <concepts>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/nn/detail/gemm.hpp"
#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/linear.hpp"

namespace synthrl {

/// Q network of CQL with an extra next-observation head for pre-training.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class CqlCritic {
 public:
  CqlCritic() = default;
  CqlCritic(Index obs_dim, Index act_dim, const std::vector<Index>& hidden, Rng& rng)
      : obs_dim_(obs_dim), act_dim_(act_dim) {
    require(obs_dim >= 1, "CqlCritic::CqlCritic", "obs_dim", obs_dim, ">= 1");
    require(act_dim >= 1, "CqlCritic::CqlCritic", "act_dim", act_dim, ">= 1");
    net_ = FusedMlp<T>(obs_dim + act_dim, hidden, 1, rng);
    init_xavier_uniform(net_.head().weight(), 0.01, rng);
    net_.head().bias().setZero();
    next_obs_ = Linear<T>(net_.feature_dim(), obs_dim);
    init_xavier_uniform(next_obs_.weight(), 0.01, rng);
  }

  Index obs_dim() const { return obs_dim_; }
  Index act_dim() const { return act_dim_; }
  Index input_dim() const { return obs_dim_ + act_dim_; }
  FusedMlp<T>& net() { return net_; }
  const FusedMlp<T>& net() const { return net_; }
  Linear<T>& next_obs_head() { return next_obs_; }

  /// Lanes: a LaneHelp side lets forward and backward hand pieces to the other lane (same
  /// bits; nn/fused_mlp.hpp). nullptr: this lane only.
  using Side = detail::LaneHelp::Side;

  /// x = concat(s, a): (N, S + A) -> Q: (N, 1). Caches for backward.
  const Mat<T>& forward(const Eigen::Ref<const Mat<T>>& x, Side* side = nullptr) {
    return net_.forward(x, side);
  }
  /// dQ: (N, 1). Parameter gradients from rows [0, grad_rows); dQ/da for rows [dx_row0, N)
  /// in action_grad() ((N - dx_row0, A)).
  void backward(const Eigen::Ref<const Mat<T>>& dq, Index grad_rows, Index dx_row0,
                Side* side = nullptr) {
    net_.backward(dq, grad_rows, dx_row0, obs_dim_, side);
  }
  const Mat<T>& action_grad() const { return net_.input_grad(); }

  /// Q without caching (targets).
  void predict(const Eigen::Ref<const Mat<T>>& x, Mat<T>& q) const { net_.predict(x, q, work_); }

  /// Forward-dynamics head: x (N, S + A) -> s'_hat (N, S). Caches for backward_next_obs.
  const Mat<T>& forward_next_obs(const Eigen::Ref<const Mat<T>>& x, Side* side = nullptr) {
    const Mat<T>& h = net_.forward_features(x, side);
    pred_.resize(h.rows(), obs_dim_);
    detail::gemm(ws_, pred_, h, next_obs_.weight().transpose(), T(1), false,
                 detail::BiasAdd<T>{next_obs_.bias().data()});
    return pred_;
  }
  /// d s'_hat: (N, S). Adds into the hidden layers' and the next-obs head's gradients.
  void backward_next_obs(const Eigen::Ref<const Mat<T>>& dpred, Side* side = nullptr) {
    require_forwarded("CqlCritic::backward_next_obs", pred_);
    check_same_shape("CqlCritic::backward_next_obs", "dpred", dpred, pred_);
    const Mat<T>& h = net_.features();
    detail::gemm(ws_, next_obs_.weight_grad(), dpred.transpose(), h, T(1), true);
    for (Index r = 0; r < dpred.rows(); ++r) next_obs_.bias_grad() += dpred.row(r);
    net_.backward_through(dpred, next_obs_.weight(), h.rows(), h.rows(), 0, side);
  }

  void zero_grad() {
    net_.zero_grad();
    next_obs_.zero_grad();
  }
  /// "fc0.weight", "fc0.bias", ..., "last_fc_layer.*", "hidden_to_next_obs.*".
  template <class F>
  void visit_params(F&& f) {
    net_.visit_params(f, "last_fc_layer.");
    next_obs_.visit_params(prefixed(f, "hidden_to_next_obs."));
  }
  /// Q head only (the parameters pre-training never touches).
  template <class F>
  void visit_q_head(F&& f) {
    net_.head().visit_params(prefixed(f, "last_fc_layer."));
  }

 private:
  Index obs_dim_ = 0, act_dim_ = 0;
  FusedMlp<T> net_;
  Linear<T> next_obs_;
  Mat<T> pred_;             // (N, S)
  mutable Mat<T> work_[2];  // predict() scratch (N, H)
  detail::GemmWorkspace<T> ws_;
};

}  // namespace synthrl
