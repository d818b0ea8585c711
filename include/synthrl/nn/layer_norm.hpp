#pragma once
/// @file nn/layer_norm.hpp
/// Layer normalisation over the last dimension (arXiv:1607.06450), PyTorch semantics
/// (biased variance, eps inside the square root).
///
///   forward:  mu_i   = mean_j x_ij                      x: (N, C)
///             rstd_i = 1 / sqrt(mean_j (x_ij - mu_i)^2 + eps)
///             xhat   = (x - mu) * rstd                  cache: xhat (N, C), rstd (N)
///             y      = xhat * gamma + beta              gamma, beta: (1, C)
///   backward: dgamma += sum_i dy * xhat                 (from y = xhat * gamma + beta)
///             dbeta  += sum_i dy
///             g       = dy * gamma                      (dL/dxhat)
///             dx      = rstd * (g - mean_j g - xhat * mean_j (g * xhat))

#include <cmath>
#include <concepts>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// LayerNorm(C) with parameters "weight" (gamma, init 1) and "bias" (beta, init 0).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class LayerNorm {
 public:
  LayerNorm() = default;
  explicit LayerNorm(Index C, double eps = 1e-5) : eps_(static_cast<T>(eps)) {
    require(C >= 1, "LayerNorm::LayerNorm", "C", C, ">= 1");
    check_positive("LayerNorm::LayerNorm", "eps", eps);
    g_.setOnes(C);
    b_.setZero(C);
    dg_.setZero(C);
    db_.setZero(C);
  }

  /// x: (N, C) -> y: (N, C). Caches xhat and rstd.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    check_cols("LayerNorm::forward", "x", x, g_.cols());
    const Index N = x.rows(), C = x.cols();
    xhat_.resize(N, C);
    y_.resize(N, C);
    rstd_.resize(N);
    const T inv_c = T(1) / static_cast<T>(C);
    for (Index i = 0; i < N; ++i) {
      const T mu = x.row(i).sum() * inv_c;
      xhat_.row(i) = x.row(i).array() - mu;
      const T var = xhat_.row(i).squaredNorm() * inv_c;
      const T rstd = T(1) / std::sqrt(var + eps_);
      rstd_(i) = rstd;
      xhat_.row(i) *= rstd;
      y_.row(i) = xhat_.row(i).cwiseProduct(g_) + b_;
    }
    return y_;
  }

  /// dy: (N, C) -> dx: (N, C). Adds into dgamma, dbeta.
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("LayerNorm::backward", y_);
    check_same_shape("LayerNorm::backward", "dy", dy, y_);
    const Index N = y_.rows(), C = y_.cols();
    dx_.resize(N, C);
    const T inv_c = T(1) / static_cast<T>(C);
    for (Index i = 0; i < N; ++i) {
      dg_ += dy.row(i).cwiseProduct(xhat_.row(i));
      db_ += dy.row(i);
      dx_.row(i) = dy.row(i).cwiseProduct(g_);  // g = dL/dxhat
      const T mean_g = dx_.row(i).sum() * inv_c;
      const T mean_gx = dx_.row(i).dot(xhat_.row(i)) * inv_c;
      dx_.row(i) = rstd_(i) * (dx_.row(i).array() - mean_g - xhat_.row(i).array() * mean_gx);
    }
    return dx_;
  }

  void zero_grad() {
    dg_.setZero();
    db_.setZero();
  }
  template <class F>
  void visit_params(F&& f) {
    f("weight", g_, dg_);
    f("bias", b_, db_);
  }

  RowVec<T>& weight() { return g_; }
  RowVec<T>& bias() { return b_; }
  T eps() const { return eps_; }

 private:
  T eps_ = static_cast<T>(1e-5);
  RowVec<T> g_, b_, dg_, db_;  // (1, C)
  Mat<T> xhat_, y_, dx_;       // (N, C)
  Vec<T> rstd_;                // (N)
};

}  // namespace synthrl
