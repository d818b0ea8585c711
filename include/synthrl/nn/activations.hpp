#pragma once
/// @file nn/activations.hpp
/// Element-wise activations (no parameters). x, y, dx: (N, C).
///
///   ReLU   y = max(x, 0)                       cache y    dx = dy * [y > 0]
///   Tanh   y = tanh(x)                         cache y    dx = dy * (1 - y^2)
///   Gelu   (GPT-2 tanh approximation, arXiv:1606.08415)
///          u = k (x + 0.044715 x^3), k = sqrt(2/pi)
///          y = 0.5 x (1 + tanh(u))             cache x    dx = dy * (0.5 (1 + t)
///                                                              + 0.5 x (1 - t^2) k (1 + 3*0.044715 x^2)),
///                                                         t = tanh(u)

#include <cmath>
#include <concepts>
#include <numbers>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Which activation a block or MLP uses (runtime switch).
enum class Activation { kNone, kRelu, kGelu, kTanh };

/// y = max(x, 0). Cache: y.
template <std::floating_point T>
class ReLU {
 public:
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    y_ = x.cwiseMax(T(0));
    return y_;
  }
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("ReLU::backward", y_);
    check_same_shape("ReLU::backward", "dy", dy, y_);
    dx_ = (y_.array() > T(0)).select(dy.array(), T(0));
    return dx_;
  }
  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

 private:
  Mat<T> y_, dx_;  // (N, C)
};

/// y = tanh(x). Cache: y.
template <std::floating_point T>
class Tanh {
 public:
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    y_ = x.array().tanh();
    return y_;
  }
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("Tanh::backward", y_);
    check_same_shape("Tanh::backward", "dy", dy, y_);
    dx_ = dy.array() * (T(1) - y_.array().square());
    return dx_;
  }
  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

 private:
  Mat<T> y_, dx_;  // (N, C)
};

/// GPT-2's tanh-approximated GELU. Cache: x.
template <std::floating_point T>
class Gelu {
 public:
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    x_ = x;
    y_.resize(x.rows(), x.cols());
    const Index n = x_.size();
    const T* xs = x_.data();
    T* ys = y_.data();
    for (Index i = 0; i < n; ++i) {
      const T v = xs[i];
      ys[i] = T(0.5) * v * (T(1) + std::tanh(kK * (v + kA * v * v * v)));
    }
    return y_;
  }
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded("Gelu::backward", x_);
    check_same_shape("Gelu::backward", "dy", dy, x_);
    dx_.resize(x_.rows(), x_.cols());
    for (Index r = 0; r < x_.rows(); ++r)
      for (Index c = 0; c < x_.cols(); ++c) {
        const T v = x_(r, c);
        const T t = std::tanh(kK * (v + kA * v * v * v));
        const T grad =
            T(0.5) * (T(1) + t) + T(0.5) * v * (T(1) - t * t) * kK * (T(1) + T(3) * kA * v * v);
        dx_(r, c) = dy(r, c) * grad;
      }
    return dx_;
  }
  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

 private:
  static constexpr T kK = static_cast<T>(0.79788456080286535587989211986876);  // sqrt(2/pi)
  static constexpr T kA = static_cast<T>(0.044715);
  Mat<T> x_, y_, dx_;  // (N, C)
};

}  // namespace synthrl
