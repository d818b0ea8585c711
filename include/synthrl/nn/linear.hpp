#pragma once
/// @file nn/linear.hpp
/// Fully connected layer, PyTorch layout (weight (out, in)).
///
///   forward:  y = x W^T + b               x: (N, in), W: (out, in), b: (1, out), y: (N, out)
///             cache: x (a copy, or with forward_borrowed a reference to the caller's matrix)
///   backward: dW += dy^T x                (from y = x W^T)
///             db += sum_rows(dy)          (from + b)
///             dx  = dy W                  (overwritten)
/// Fused ReLUs (Fuse::kRelu), done in the products' stores with the bits of nn/activations.hpp:
///   forward(x, kRelu):   y  = max(x W^T + b, 0)      (a ReLU after the layer)
///   backward(dy, kRelu): dx = (dy W) * [x > 0]       (x came out of a ReLU: dx is the gradient
///                                                     of the ReLU's input)
/// Products run through detail::gemm (buffers kept between calls).

#include <cmath>
#include <concepts>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/gemm.hpp"
#include "synthrl/nn/init.hpp"

namespace synthrl {

/// A ReLU fused into a Linear layer's forward (after it) or backward (before it).
enum class Fuse { kNone, kRelu };

/// y = x W^T + b with hand-written backward. Parameters "weight" (out, in) and "bias" (1, out).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Linear {
 public:
  Linear() = default;
  /// Zero-initialised layer (weights set later, e.g. from a checkpoint).
  Linear(Index in, Index out, bool bias = true) { resize(in, out, bias); }
  /// PyTorch default init: W, b ~ U(+-1/sqrt(in)).
  Linear(Index in, Index out, Rng& rng, bool bias = true) {
    resize(in, out, bias);
    if (bias) {
      init_linear_default(W_, b_, rng);
    } else {
      const double bound = 1.0 / std::sqrt(static_cast<double>(in));
      init_uniform(W_, -bound, bound, rng);
    }
  }

  /// x: (N, in) -> y: (N, out). Caches a copy of x.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Fuse out = Fuse::kNone) {
    check_cols("Linear::forward", "x", x, W_.cols());
    x_ = x;
    in_.p = &x_;
    return product(x_, out);
  }
  /// As forward, but x is only referenced: it must stay alive and unchanged until backward.
  const Mat<T>& forward_borrowed(const Mat<T>& x, Fuse out = Fuse::kNone) {
    check_cols("Linear::forward_borrowed", "x", x, W_.cols());
    in_.p = &x;
    return product(x, out);
  }
  const Mat<T>& forward_borrowed(Mat<T>&&, Fuse = Fuse::kNone) = delete;  // would dangle

  /// dy: (N, out) -> dx: (N, in). Adds into dW, db. With Fuse::kRelu, dx = (dy W) * [x > 0].
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy, Fuse in = Fuse::kNone) {
    require_forwarded("Linear::backward", y_);
    if (in_.p == nullptr)
      fail<LogicError>("Linear::backward", "cached input", "none (a copied layer)",
                       "forward() on this layer first");
    check_same_shape("Linear::backward", "dy", dy, y_);
    const Mat<T>& x = *in_.p;
    detail::gemm(ws_, dW_, dy.transpose(), x, T(1), true);
    if (has_bias_)
      for (Index i = 0; i < dy.rows(); ++i) db_ += dy.row(i);
    dx_.resize(dy.rows(), W_.cols());
    if (in == Fuse::kRelu)
      detail::gemm(ws_, dx_, dy, W_, T(1), false, detail::ReluGate<T>{x.data(), x.outerStride()});
    else
      detail::gemm(ws_, dx_, dy, W_, T(1), false);
    return dx_;
  }

  void zero_grad() {
    dW_.setZero();
    db_.setZero();
  }
  template <class F>
  void visit_params(F&& f) {
    f("weight", W_, dW_);
    if (has_bias_) f("bias", b_, db_);
  }

  Index in_features() const { return W_.cols(); }
  Index out_features() const { return W_.rows(); }
  bool has_bias() const { return has_bias_; }
  Mat<T>& weight() { return W_; }
  const Mat<T>& weight() const { return W_; }
  RowVec<T>& bias() { return b_; }
  const RowVec<T>& bias() const { return b_; }
  Mat<T>& weight_grad() { return dW_; }
  RowVec<T>& bias_grad() { return db_; }
  /// Last output / input gradient.
  const Mat<T>& output() const { return y_; }
  const Mat<T>& input_grad() const { return dx_; }

 private:
  void resize(Index in, Index out, bool bias) {
    require(in >= 1, "Linear::Linear", "in", in, ">= 1");
    require(out >= 1, "Linear::Linear", "out", out, ">= 1");
    has_bias_ = bias;
    W_.setZero(out, in);
    dW_.setZero(out, in);
    b_.setZero(bias ? out : 0);
    db_.setZero(bias ? out : 0);
  }

  // y_ = x W^T + b (or its ReLU).
  const Mat<T>& product(const Mat<T>& x, Fuse out) {
    y_.resize(x.rows(), W_.rows());
    if (has_bias_ && out == Fuse::kRelu)
      detail::gemm(ws_, y_, x, W_.transpose(), T(1), false, detail::BiasRelu<T>{b_.data()});
    else if (has_bias_)
      detail::gemm(ws_, y_, x, W_.transpose(), T(1), false, detail::BiasAdd<T>{b_.data()});
    else
      detail::gemm(ws_, y_, x, W_.transpose(), T(1), false);
    if (!has_bias_ && out == Fuse::kRelu) y_ = y_.cwiseMax(T(0));
    return y_;
  }

  // The input of the last forward (x_ or the caller's matrix); a copied layer starts without.
  struct InputRef {
    const Mat<T>* p = nullptr;
    InputRef() = default;
    InputRef(const InputRef&) {}
    InputRef& operator=(const InputRef&) {
      p = nullptr;
      return *this;
    }
  };

  bool has_bias_ = true;
  Mat<T> W_, dW_;                // (out, in)
  RowVec<T> b_, db_;             // (1, out), empty without bias
  Mat<T> x_, y_, dx_;            // (N, in), (N, out), (N, in)
  InputRef in_;                  // -> x_ or a borrowed (N, in)
  detail::GemmWorkspace<T> ws_;  // GEMM packing buffers, reused
};

}  // namespace synthrl
