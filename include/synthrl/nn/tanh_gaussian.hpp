#pragma once
/// @file nn/tanh_gaussian.hpp
/// Tanh-squashed diagonal Gaussian policy head (SAC, arXiv:1801.01290, appendix C).
/// Inputs per row i and action dim j (all (N, A)): mean mu, log_std l (clamped here to
/// [lo, hi] = [-20, 2] unless disabled), and the caller's standard-normal noise eps.
///
///   forward:  l' = clamp(l, lo, hi);  s = exp(l');  x = mu + s eps;  a = tanh(x)   (N, A)
///             log_prob_i = sum_j [ -eps^2/2 - l' - log(2 pi)/2 ] - sum_j c(x)          (N)
///             c(x) = log(1 - tanh(x)^2) = 2 (log 2 - x - softplus(-2x))   (stable form)
///             cache: eps, s, a, clamp mask
///   backward(da, dlogp):
///             dx   = da (1 - a^2) + dlogp * 2 a          (dc/dx = -2 tanh(x))
///             dmu  = dx
///             dl'  = dx s eps - dlogp                    (from x = mu + s eps and -l')
///             dl   = dl' * [lo <= l <= hi]               (clamp passes the gradient inside)
/// Writing log N(x; mu, s) as a function of eps is exact for x = mu + s eps, so the Gaussian
/// term contributes no gradient to mu (as with torch's rsample + log_prob).

#include <cmath>
#include <concepts>
#include <limits>
#include <numbers>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Reparameterised tanh-Gaussian sample, log-probability and their backward.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class TanhGaussian {
 public:
  /// Clamp bounds for log_std; pass clamp = false when the caller already clamped.
  explicit TanhGaussian(bool clamp = true, double lo = -20.0, double hi = 2.0)
      : clamp_(clamp), lo_(static_cast<T>(lo)), hi_(static_cast<T>(hi)) {
    require(lo < hi, "TanhGaussian::TanhGaussian", "clamp range [lo, hi]", lo, "lo < hi");
  }

  /// mean, log_std, eps: (N, A). Returns the action a = tanh(mean + exp(log_std) eps) (N, A);
  /// log_prob() holds the per-row log-probability (N).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> mean, Eigen::Ref<const Mat<T>> log_std,
                        Eigen::Ref<const Mat<T>> eps) {
    check_same_shape("TanhGaussian::forward", "log_std", log_std, mean);
    check_same_shape("TanhGaussian::forward", "eps", eps, mean);
    const Index N = mean.rows(), A = mean.cols();
    eps_ = eps;
    a_.resize(N, A);
    logp_.resize(N);
    const T half_log_2pi = static_cast<T>(0.5 * std::log(2.0 * std::numbers::pi));
    const T log2 = static_cast<T>(std::numbers::ln2);
    // Element-wise in Eigen's vectorised exp/tanh/log1p; term(i, j) is row i's j-th summand.
    const auto ls = log_std.array();
    if (clamp_) {
      pass_ = ((ls >= lo_) && (ls <= hi_)).template cast<T>();
      term_ = ls.max(lo_).min(hi_);
    } else {
      pass_.setOnes(N, A);
      term_ = ls;
    }
    std_ = term_.array().exp();
    x_ = mean.array() + std_.array() * eps_.array();
    a_ = x_.array().tanh();
    // softplus(-2x) = max(-2x, 0) + log1p(exp(-|2x|))
    sp_ = (T(-2) * x_.array()).max(T(0)) + (T(-2) * x_.array().abs()).exp().log1p();
    term_ = -T(0.5) * eps_.array().square() - term_.array() - half_log_2pi -
            T(2) * (log2 - x_.array() - sp_.array());
    for (Index i = 0; i < N; ++i) {
      T lp = 0;
      for (Index j = 0; j < A; ++j) lp += term_(i, j);
      logp_(i) = lp;
    }
    return a_;
  }

  /// Per-row log-probability of the last sample (N).
  const Vec<T>& log_prob() const { return logp_; }
  /// Last action (N, A).
  const Mat<T>& action() const { return a_; }

  /// da: (N, A) gradient w.r.t. the action, dlogp: (N) w.r.t. log_prob. Overwrites
  /// mean_grad() and log_std_grad() (both (N, A)).
  void backward(Eigen::Ref<const Mat<T>> da, Eigen::Ref<const Vec<T>> dlogp) {
    require_forwarded("TanhGaussian::backward", a_);
    check_same_shape("TanhGaussian::backward", "da", da, a_);
    require(dlogp.size() == a_.rows(), "TanhGaussian::backward", "dlogp size", dlogp.size(),
            a_.rows());
    const Index N = a_.rows(), A = a_.cols();
    dmean_.resize(N, A);
    dlog_std_.resize(N, A);
    for (Index i = 0; i < N; ++i) {
      const auto a = a_.row(i).array();
      const T g = dlogp(i);
      dmean_.row(i) = da.row(i).array() * (T(1) - a * a) + g * T(2) * a;
      dlog_std_.row(i) = (dmean_.row(i).array() * std_.row(i).array() * eps_.row(i).array() - g) *
                         pass_.row(i).array();
    }
  }

  const Mat<T>& mean_grad() const { return dmean_; }
  const Mat<T>& log_std_grad() const { return dlog_std_; }

  /// softplus(z) = log(1 + e^z), computed without overflow.
  static T softplus(T z) {
    return z > T(0) ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
  }

 private:
  bool clamp_ = true;
  T lo_, hi_;
  Mat<T> eps_, std_, pass_, a_;  // (N, A)
  Mat<T> x_, sp_, term_;         // (N, A) forward scratch
  Vec<T> logp_;                  // (N)
  Mat<T> dmean_, dlog_std_;      // (N, A)
};

}  // namespace synthrl
