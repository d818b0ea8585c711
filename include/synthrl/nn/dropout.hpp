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
///
/// Lanes (data parallelism over sequences): every tensor a model drops out is sequence-major,
/// i.e. the same number of elements per sequence. A lane that owns sequences [b0, b0 + own) of
/// a batch of b0 + own + after skips the b0 * (size / own) draws of the sequences before it and
/// the after * (size / own) draws after it, so each element gets the draw it gets without lanes
/// and every lane's Rng ends where the single-lane Rng ends.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <string>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// The sequences of a batch one lane works on: `before` | `own` | `after` (counts).
struct SequenceLane {
  Index before = 0, own = 1, after = 0;
};

/// Dropout with probability p in [0, 1).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Dropout {
 public:
  explicit Dropout(double p = 0.0) : p_(p) {
    require(p >= 0.0 && p < 1.0, "Dropout::Dropout", "p", p, "in [0, 1)");
  }

  /// Training mode with noise from `rng` (borrowed, not owned), for the sequences of `lane`.
  void train(Rng& rng, SequenceLane lane = {}) {
    if (lane.before < 0 || lane.own < 1 || lane.after < 0)
      fail<InvalidArgument>("Dropout::train", "lane (before, own, after)",
                            "(" + std::to_string(lane.before) + ", " + std::to_string(lane.own) + ", " +
                                std::to_string(lane.after) + ")",
                            "before >= 0, own >= 1, after >= 0");
    rng_ = &rng;
    lane_ = lane;
  }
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
    const Index n = mask_.size();
    if (n % lane_.own != 0)
      fail<InvalidArgument>("Dropout::forward", "elements", n,
                            "a multiple of the lane's " + std::to_string(lane_.own) + " sequences");
    const auto per = static_cast<std::uint64_t>(n / lane_.own);
    const T scale = static_cast<T>(1.0 / (1.0 - p_));
    // u >= p  <=>  (bits >> 11) >= ceil(p * 2^53): the uniform's 53-bit integer, no conversion.
    const auto threshold = static_cast<std::uint64_t>(std::ceil(p_ * 9007199254740992.0));
    if (lane_.before > 0) rng_->discard(static_cast<std::uint64_t>(lane_.before) * per);
    y_.resize(x.rows(), x.cols());
    T* m = mask_.data();
    T* y = y_.data();
    const Index cols = x.cols();
    const bool flat = x.outerStride() == cols;
    std::uint64_t bits[256];
    for (Index i0 = 0; i0 < n; i0 += 256) {  // draws in bulk, mask and product in one pass
      const Index len = std::min<Index>(256, n - i0);
      rng_->fill_bits(bits, static_cast<std::size_t>(len));
      for (Index j = 0; j < len; ++j) {
        const Index i = i0 + j;
        m[i] = (bits[j] >> 11) >= threshold ? scale : T(0);
        y[i] = (flat ? x.data()[i] : x(i / cols, i % cols)) * m[i];
      }
    }
    if (lane_.after > 0) rng_->discard(static_cast<std::uint64_t>(lane_.after) * per);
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
  SequenceLane lane_;
  bool used_mask_ = false;
  Mat<T> mask_, y_, dx_;  // (N, C)
};

}  // namespace synthrl
