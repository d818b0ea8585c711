#pragma once
/// @file nn/losses.hpp
/// Losses that return the value and write the gradient w.r.t. their input in one pass.
///
///   mse_loss:       L = 1/(N C) sum_ij (p_ij - t_ij)^2         dp = 2 (p - t) / (N C)
///   masked mse:     L = 1/(M C) sum_ij m_i (p_ij - t_ij)^2     dp = 2 m_i (p - t) / (M C),
///                   M = sum_i m_i  (m_i in {0, 1}: DT's "unpadded positions x act_dim")
///   cross_entropy:  L = 1/K sum_{i: y_i != ignore} (logsumexp(z_i) - z_{i,y_i}),
///                   K = #non-ignored rows;  dz_i = (softmax(z_i) - onehot(y_i)) / K,
///                   0 for ignored rows.  z: (N, V) logits, y: (N) int32 targets.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Mean squared error over all elements. pred, target: (N, C). Writes dpred (N, C).
template <std::floating_point T>
T mse_loss(Eigen::Ref<const Mat<T>> pred, Eigen::Ref<const Mat<T>> target, Mat<T>& dpred) {
  check_same_shape("mse_loss", "target", target, pred);
  require(pred.size() > 0, "mse_loss", "pred size", pred.size(), ">= 1");
  dpred = pred - target;
  const T loss = dpred.squaredNorm() / static_cast<T>(pred.size());
  dpred *= T(2) / static_cast<T>(pred.size());
  return loss;
}

/// Mean squared error over the rows with row_mask = 1 (mask (N) of 0/1). Writes dpred (N, C).
/// Throws InvalidArgument if no row is unmasked.
template <std::floating_point T>
T mse_loss(Eigen::Ref<const Mat<T>> pred, Eigen::Ref<const Mat<T>> target,
           Eigen::Ref<const Vec<T>> row_mask, Mat<T>& dpred) {
  check_same_shape("mse_loss", "target", target, pred);
  require(row_mask.size() == pred.rows(), "mse_loss", "row_mask size", row_mask.size(),
          pred.rows());
  T m = 0;
  for (Index i = 0; i < row_mask.size(); ++i) {
    const T v = row_mask(i);
    if (v != T(0) && v != T(1)) fail<InvalidArgument>("mse_loss", "row_mask entry", v, "0 or 1");
    m += v;
  }
  require(m > T(0), "mse_loss", "unmasked rows", m, ">= 1");
  const T denom = m * static_cast<T>(pred.cols());
  dpred.resize(pred.rows(), pred.cols());
  T loss = 0;
  for (Index i = 0; i < pred.rows(); ++i) {
    if (row_mask(i) == T(0)) {
      dpred.row(i).setZero();
      continue;
    }
    dpred.row(i) = pred.row(i) - target.row(i);
    loss += dpred.row(i).squaredNorm();
  }
  dpred *= T(2) / denom;
  return loss / denom;
}

/// Mean cross-entropy of logits (N, V) against int32 targets (N), skipping `ignore_index`.
/// Writes dlogits (N, V). Targets outside [0, V) (other than ignore_index) throw OutOfRange;
/// all rows ignored throws InvalidArgument.
template <std::floating_point T>
T cross_entropy(Eigen::Ref<const Mat<T>> logits, std::span<const std::int32_t> targets,
                Mat<T>& dlogits, std::int32_t ignore_index = -100) {
  const Index N = logits.rows(), V = logits.cols();
  require(static_cast<Index>(targets.size()) == N, "cross_entropy", "targets size", targets.size(),
          N);
  require(V >= 1, "cross_entropy", "vocabulary size", V, ">= 1");
  Index K = 0;
  for (Index i = 0; i < N; ++i) {
    const std::int32_t y = targets[static_cast<std::size_t>(i)];
    if (y == ignore_index) continue;
    if (y < 0 || y >= V)
      fail<OutOfRange>("cross_entropy", "target at row " + std::to_string(i), y,
                       "[0, " + std::to_string(V) + ") or ignore_index");
    ++K;
  }
  require(K > 0, "cross_entropy", "non-ignored targets", K, ">= 1");
  dlogits.resize(N, V);
  const T inv_k = T(1) / static_cast<T>(K);
  double loss = 0;  // accumulate in double: N can be 64k tokens
  for (Index i = 0; i < N; ++i) {
    const std::int32_t y = targets[static_cast<std::size_t>(i)];
    if (y == ignore_index) {
      dlogits.row(i).setZero();
      continue;
    }
    const T mx = logits.row(i).maxCoeff();
    dlogits.row(i) = (logits.row(i).array() - mx).exp();
    const T sum = dlogits.row(i).sum();
    loss += static_cast<double>(std::log(sum) + mx - logits(i, y));
    dlogits.row(i) *= inv_k / sum;
    dlogits(i, y) -= inv_k;
  }
  return static_cast<T>(loss / static_cast<double>(K));
}

/// Overload for a token matrix (row-major order matches the logits rows).
template <std::floating_point T>
T cross_entropy(Eigen::Ref<const Mat<T>> logits, const TokenMat& targets, Mat<T>& dlogits,
                std::int32_t ignore_index = -100) {
  return cross_entropy<T>(
      logits,
      std::span<const std::int32_t>(targets.data(), static_cast<std::size_t>(targets.size())),
      dlogits, ignore_index);
}

}  // namespace synthrl
