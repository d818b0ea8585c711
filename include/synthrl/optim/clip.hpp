#pragma once
/// @file optim/clip.hpp
/// Global-norm gradient clipping, torch.nn.utils.clip_grad_norm_ (norm_type 2):
///
///   total = sqrt(sum over tensors of sum_j g_j^2)        (all gradients as one vector)
///   coef  = max_norm / (total + 1e-6)
///   g    *= coef                                         only if coef < 1
///
/// The sum of squares accumulates in double; total, coef and the scaling are then done in the
/// gradient type T like torch does for a T tensor. A gradient buffer listed more than once (a
/// repeated tensor, see optim/adam.hpp) is counted and scaled once, as torch does for
/// `model.parameters()`, which yields every tensor once.
/// A NaN or infinite total norm throws NumericalError naming the first non-finite tensor,
/// before any gradient is changed.

#include <cmath>
#include <concepts>
#include <limits>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/nn/params.hpp"
#include "synthrl/optim/param_module.hpp"

namespace synthrl {

namespace detail {
template <class T>
bool seen_grad_before(const std::vector<ParamRef<T>>& params, std::size_t i) {
  for (std::size_t k = 0; k < i; ++k)
    if (params[k].grad == params[i].grad && params[k].size() > 0) return true;
  return false;
}
}  // namespace detail

/// Global 2-norm of the gradients of `params` (each buffer once). Does not modify them.
/// Eight running sums (element j of a tensor into sum j mod 8, added pairwise at the end) so
/// the loop vectorises; the order is fixed, so the result is too.
template <std::floating_point T>
T grad_norm(const std::vector<ParamRef<T>>& params) {
  constexpr Index kLanes = 8;
  double ss[kLanes] = {};
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (detail::seen_grad_before(params, i)) continue;
    const T* g = params[i].grad;
    const Index n = params[i].size(), whole = n / kLanes * kLanes;
    for (Index j = 0; j < whole; j += kLanes)
      for (Index l = 0; l < kLanes; ++l) ss[l] += static_cast<double>(g[j + l]) * g[j + l];
    for (Index j = whole; j < n; ++j) ss[j - whole] += static_cast<double>(g[j]) * g[j];
  }
  const double total = ((ss[0] + ss[1]) + (ss[2] + ss[3])) + ((ss[4] + ss[5]) + (ss[6] + ss[7]));
  return static_cast<T>(std::sqrt(total));
}

/// Scales all gradients of `params` so their global 2-norm is at most about `max_norm`
/// (torch.nn.utils.clip_grad_norm_). Returns the norm before clipping. Allocates nothing.
/// @throws InvalidArgument if max_norm is not positive; NumericalError if the norm is NaN/Inf.
template <std::floating_point T>
T clip_grad_norm(const std::vector<ParamRef<T>>& params, double max_norm) {
  check_positive("clip_grad_norm", "max_norm", max_norm);
  const T total = grad_norm(params);
  if (!std::isfinite(total)) {
    std::string culprit = "(none: the sum of squares overflowed)";
    for (const auto& p : params)
      if (!p.flat_grad().allFinite()) {
        culprit = "'" + p.name + "'";
        break;
      }
    fail<NumericalError>("clip_grad_norm",
                         "total gradient norm is not finite; first non-finite "
                         "gradient " +
                             culprit,
                         total, "a finite number");
  }
  const T coef = static_cast<T>(max_norm) / (total + static_cast<T>(1e-6));
  if (coef < T(1)) {
    for (std::size_t i = 0; i < params.size(); ++i) {
      if (detail::seen_grad_before(params, i)) continue;
      T* g = params[i].grad;
      for (Index j = 0; j < params[i].size(); ++j) g[j] = g[j] * coef;
    }
  }
  return total;
}

/// Same for every parameter of `module` (collects the list, so it allocates; trainers keep a
/// `std::vector<ParamRef<T>>` and call the overload above).
template <std::floating_point T, ParamModule Module>
T clip_grad_norm(Module& module, double max_norm) {
  return clip_grad_norm(collect_params<T>(module), max_norm);
}

}  // namespace synthrl
