#pragma once
/// @file nn/dropout.hpp
/// Inverted dropout (arXiv:1207.0580), PyTorch semantics.
///
///   train:    m_ij = [u_ij >= p] / (1 - p), u_ij ~ U[0, 1) from the caller's Rng (row-major
///             draw order, one 53-bit uniform per element);  y = x * m;  cache: m
///             dx = dy * m
///   eval, or p = 0:  y = x, dx = dy (no random numbers are drawn)
///
/// Mode: modules start in eval mode. `train(rng)` switches to training and borrows `rng`
/// (the caller keeps it alive and checkpoints it); `eval()` switches back.

#include <concepts>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Dropout with probability p in [0, 1).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Dropout {
 public:
  explicit Dropout(double p = 0.0) : p_(p) {
    require(p >= 0.0 && p < 1.0, "Dropout::Dropout", "p", p, "in [0, 1)");
  }

  /// Training mode with noise from `rng` (borrowed, not owned).
  void train(Rng& rng) { rng_ = &rng; }
  /// Evaluation mode: identity.
  void eval() { rng_ = nullptr; }
  bool training() const { return rng_ != nullptr; }
  bool active() const { return rng_ != nullptr && p_ > 0.0; }
  double p() const { return p_; }

  /// x: (N, C) -> y: (N, C).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    if (!active()) {
      y_ = x;
      used_mask_ = false;
      return y_;
    }
    mask_.resize(x.rows(), x.cols());
    const T scale = static_cast<T>(1.0 / (1.0 - p_));
    T* m = mask_.data();
    for (Index i = 0; i < mask_.size(); ++i) m[i] = rng_->uniform() >= p_ ? scale : T(0);
    y_ = x.cwiseProduct(mask_);
    used_mask_ = true;
    return y_;
  }

  /// dy: (N, C) -> dx: (N, C).
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("Dropout::backward", y_);
    check_same_shape("Dropout::backward", "dy", dy, y_);
    if (used_mask_)
      dx_ = dy.cwiseProduct(mask_);
    else
      dx_ = dy;
    return dx_;
  }

  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

  /// Mask of the last training forward (0 or 1/(1-p)); valid when used_mask().
  const Mat<T>& mask() const { return mask_; }
  /// Output of the last forward (N, C).
  const Mat<T>& output() const { return y_; }
  /// Whether the last forward applied a mask (training mode and p > 0).
  bool used_mask() const { return used_mask_; }

 private:
  double p_ = 0.0;
  Rng* rng_ = nullptr;
  bool used_mask_ = false;
  Mat<T> mask_, y_, dx_;  // (N, C)
};

}  // namespace synthrl
