#pragma once
/// @file nn/activations.hpp
/// Element-wise activations (no parameters). x, y, dx: (N, C).
///
///   ReLU   y = max(x, 0)                       cache y    dx = dy * [y > 0]
///   Tanh   y = tanh(x)                         cache y    dx = dy * (1 - y^2)
///   Gelu   (GPT-2 tanh approximation, arXiv:1606.08415)
///          u = k (x + 0.044715 x^3), k = sqrt(2/pi)
///          y = 0.5 x (1 + tanh(u))             cache x    dx = dy * (0.5 (1 + t)
///                                                              + 0.5 x (1 - t^2) k (1 + 3*0.044715
///                                                              x^2)),
///                                                         t = tanh(u)

#include <cmath>
#include <concepts>
#include <numbers>
#include <type_traits>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Which activation a block or MLP uses (runtime switch).
enum class Activation { kNone, kRelu, kGelu, kTanh };

namespace detail {
/// An activation whose derivative is a function of its output: y = Fn::value(x),
/// dx = Fn::grad(y, dy). Cache: y.
template <std::floating_point T, class Fn>
class OutputCachedActivation {
 public:
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    y_ = Fn::value(x.array());
    return y_;
  }
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    require_forwarded(Fn::kBackward, y_);
    check_same_shape(Fn::kBackward, "dy", dy, y_);
    dx_ = Fn::grad(y_.array(), dy.array());
    return dx_;
  }
  void zero_grad() {}
  template <class F>
  void visit_params(F&&) {}

 private:
  Mat<T> y_, dx_;  // (N, C)
};

template <class A>
using ScalarOf = typename std::decay_t<A>::Scalar;

struct ReluFn {
  static constexpr const char* kBackward = "ReLU::backward";
  static auto value(const auto& x) { return x.cwiseMax(ScalarOf<decltype(x)>(0)); }
  static auto grad(const auto& y, const auto& dy) {
    using S = ScalarOf<decltype(y)>;
    return (y > S(0)).select(dy, S(0));
  }
};
struct TanhFn {
  static constexpr const char* kBackward = "Tanh::backward";
  static auto value(const auto& x) { return x.tanh(); }
  static auto grad(const auto& y, const auto& dy) {
    return dy * (ScalarOf<decltype(y)>(1) - y.square());
  }
};
}  // namespace detail

/// y = max(x, 0). Cache: y.
template <std::floating_point T>
using ReLU = detail::OutputCachedActivation<T, detail::ReluFn>;

/// y = tanh(x). Cache: y.
template <std::floating_point T>
using Tanh = detail::OutputCachedActivation<T, detail::TanhFn>;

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
