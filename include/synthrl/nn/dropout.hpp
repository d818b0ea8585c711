#pragma once
/// @file nn/dropout.hpp
/// Inverted dropout (arXiv:1207.0580), PyTorch semantics.
///
///   train:    m_ij = [u_ij >= p] / (1 - p);  y = x * m;  cache: m
///             dx = dy * m
///   eval, or p = 0:  y = x, dx = dy (no random numbers are drawn)
/// Draws (from the caller's Rng, rows in order): a row of w entries takes ceil(w / 2) 64-bit
/// draws; entry j uses the low (j even) or high (j odd) 32 bits b of draw j / 2, kept when
/// b >= ceil(p 2^32) (u = b 2^-32). forward_causal is for attention probabilities, (S*T, T) in
/// blocks of T rows that are zero above the diagonal: row i of a block draws for its first
/// i + 1 entries only, the others are dropped (m = 0, y = 0); backward is the same.
///
/// Mode: modules start in eval mode. `train(rng)` switches to training and borrows `rng`
/// (the caller keeps it alive and checkpoints it); `eval()` switches back.
///
/// Lanes (data parallelism over sequences): every tensor a model drops out is sequence-major,
/// i.e. the same number of rows per sequence. A lane that owns sequences [b0, b0 + own) of
/// a batch of b0 + own + after skips the draws of the b0 sequences before it and of the `after`
/// sequences after it, so each element gets the draw it gets without lanes and every lane's
/// Rng ends where the single-lane Rng ends.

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

/// Training mode for every part (each has `train(rng, lane)`), noise from `rng` (borrowed).
template <class... Parts>
void train_all(Rng& rng, SequenceLane lane, Parts&... parts) {
  (parts.train(rng, lane), ...);
}
/// Evaluation mode for every part.
template <class... Parts>
void eval_all(Parts&... parts) {
  (parts.eval(), ...);
}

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
                            "(" + std::to_string(lane.before) + ", " + std::to_string(lane.own) +
                                ", " + std::to_string(lane.after) + ")",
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
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) { return forward_impl(x, 0); }
  /// x: (S*T, T) attention probabilities, zero above each block's diagonal -> y: (S*T, T).
  const Mat<T>& forward_causal(Eigen::Ref<const Mat<T>> x) { return forward_impl(x, x.cols()); }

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
  // block = 0: every row has x.cols() entries; block = T: row r has min(r % T + 1, T).
  const Mat<T>& forward_impl(Eigen::Ref<const Mat<T>> x, Index block) {
    constexpr const char* kWhere = "Dropout::forward";
    if (!active()) {
      y_ = x;
      used_mask_ = false;
      zero_tails_ = 0;
      return y_;
    }
    const Index R = x.rows(), C = x.cols();
    if (R % lane_.own != 0)
      fail<InvalidArgument>(kWhere, "rows", R,
                            "a multiple of the lane's " + std::to_string(lane_.own) + " sequences");
    if (block > 0 && (R / lane_.own) % block != 0)
      fail<InvalidArgument>(kWhere, "rows per sequence", R / lane_.own,
                            "a multiple of the causal block " + std::to_string(block));
    const auto width = [&](Index r) { return block > 0 ? std::min(C, r % block + 1) : C; };
    std::uint64_t per = 0;  // draws of one sequence
    for (Index r = 0; r < R / lane_.own; ++r) per += static_cast<std::uint64_t>(width(r) + 1) / 2;
    const T scale = static_cast<T>(1.0 / (1.0 - p_));
    const auto threshold = static_cast<std::uint64_t>(std::ceil(p_ * 4294967296.0));  // p 2^32
    if (lane_.before > 0) rng_->discard(static_cast<std::uint64_t>(lane_.before) * per);
    // Entries right of each row's width are zero; the last causal forward of this shape left
    // them so (nothing else writes mask_ or y_ but forward), so they need not be written again.
    const bool tails_zero = block > 0 && zero_tails_ == block && mask_.rows() == R &&
                            mask_.cols() == C && y_.rows() == R && y_.cols() == C;
    mask_.resize(R, C);
    y_.resize(R, C);
    std::uint64_t bits[256];
    for (Index r = 0; r < R; ++r) {  // draws in bulk, mask and product in one pass
      const Index w = width(r);
      const T* xr = x.row(r).data();
      T* m = mask_.row(r).data();
      T* y = y_.row(r).data();
      for (Index j0 = 0; j0 < w; j0 += 512) {
        const Index len = std::min<Index>(512, w - j0);
        rng_->fill_bits(bits, static_cast<std::size_t>(len + 1) / 2);
        for (Index j = 0; j < len; ++j) {
          const std::uint64_t b = (bits[j >> 1] >> (32 * (j & 1))) & 0xFFFFFFFFu;
          m[j0 + j] = b >= threshold ? scale : T(0);
          y[j0 + j] = xr[j0 + j] * m[j0 + j];
        }
      }
      if (!tails_zero) {
        std::fill(m + w, m + C, T(0));
        std::fill(y + w, y + C, T(0));
      }
    }
    zero_tails_ = block;
    if (lane_.after > 0) rng_->discard(static_cast<std::uint64_t>(lane_.after) * per);
    used_mask_ = true;
    return y_;
  }

  double p_ = 0.0;
  Rng* rng_ = nullptr;
  SequenceLane lane_;
  bool used_mask_ = false;
  Index zero_tails_ = 0;  // block of the last forward when its tails are zero (0: not known)
  Mat<T> mask_, y_, dx_;  // (N, C)
};

}  // namespace synthrl
