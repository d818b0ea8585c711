#pragma once
/// @file nn/embedding.hpp
/// Lookup table (PyTorch `nn.Embedding`), int32 ids.
///
///   forward:  y_i = W[id_i]            ids: (N), W: (V, C), y: (N, C); cache: ids
///   backward: dW[id_i] += dy_i         (rows accumulate when an id repeats; no input gradient)

#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/init.hpp"

namespace synthrl {

/// Embedding(V, C) with parameter "weight" (V, C); PyTorch default init N(0, 1).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Embedding {
 public:
  Embedding() = default;
  /// Zero-initialised table.
  Embedding(Index V, Index C) { resize(V, C); }
  /// PyTorch default init: W ~ N(0, 1).
  Embedding(Index V, Index C, Rng& rng) {
    resize(V, C);
    init_normal(W_, 0.0, 1.0, rng);
  }

  /// ids: (N) in [0, V) -> y: (N, C). Throws OutOfRange on a bad id.
  const Mat<T>& forward(std::span<const std::int32_t> ids) {
    const Index N = static_cast<Index>(ids.size());
    for (Index i = 0; i < N; ++i) {
      const std::int32_t id = ids[static_cast<std::size_t>(i)];
      if (id < 0 || id >= W_.rows())
        fail<OutOfRange>("Embedding::forward", "id at position " + std::to_string(i), id,
                         "[0, " + std::to_string(W_.rows()) + ")");
    }
    ids_.resize(ids.size());
    y_.resize(N, W_.cols());
    for (Index i = 0; i < N; ++i) {
      ids_[static_cast<std::size_t>(i)] = ids[static_cast<std::size_t>(i)];
      y_.row(i) = W_.row(ids_[static_cast<std::size_t>(i)]);
    }
    forwarded_ = true;
    return y_;
  }
  /// Token matrix (B, L) -> (B*L, C), row-major order.
  const Mat<T>& forward(const TokenMat& ids) {
    return forward(std::span<const std::int32_t>(ids.data(), static_cast<std::size_t>(ids.size())));
  }

  /// dy: (N, C). Adds dy rows into dW at the cached ids.
  void backward(Eigen::Ref<const Mat<T>> dy) {
    if (!forwarded_) fail<LogicError>("Embedding::backward", "backward() called before forward()");
    check_same_shape("Embedding::backward", "dy", dy, y_);
    for (Index i = 0; i < dy.rows(); ++i) dW_.row(ids_[static_cast<std::size_t>(i)]) += dy.row(i);
  }

  void zero_grad() { dW_.setZero(); }
  template <class F>
  void visit_params(F&& f) {
    f("weight", W_, dW_);
  }

  Index num_embeddings() const { return W_.rows(); }
  Index embedding_dim() const { return W_.cols(); }
  Mat<T>& weight() { return W_; }
  const Mat<T>& weight() const { return W_; }
  Mat<T>& weight_grad() { return dW_; }

 private:
  void resize(Index V, Index C) {
    require(V >= 1, "Embedding::Embedding", "V", V, ">= 1");
    require(C >= 1, "Embedding::Embedding", "C", C, ">= 1");
    W_.setZero(V, C);
    dW_.setZero(V, C);
  }

  Mat<T> W_, dW_;                  // (V, C)
  std::vector<std::int32_t> ids_;  // (N)
  Mat<T> y_;                       // (N, C)
  bool forwarded_ = false;
};

}  // namespace synthrl
