#pragma once
/// @file nn/init.hpp
/// Parameter initialisers drawing from `synthrl::Rng` (row-major fill order, so the same seed
/// gives the same tensors on every platform).
///
///   PyTorch Linear default   kaiming_uniform(a=sqrt(5)) => W ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)),
///                            b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in))
///   PyTorch Embedding        W ~ N(0, 1)
///   LayerNorm                gamma = 1, beta = 0
///   xavier_uniform(gain)     W ~ U(-a, a), a = gain * sqrt(6 / (fan_in + fan_out))
///   GPT-2 (HF)               weights ~ N(0, 0.02), residual projections "c_proj.weight"
///                            ~ N(0, 0.02 / sqrt(2 n_layer)), biases 0, LayerNorm (1, 0)
/// Weights are (out, in) = (fan_out, fan_in) like PyTorch.

#include <cmath>
#include <string_view>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Fills `m` with U[lo, hi) in row-major order.
template <class Derived>
void init_uniform(Eigen::DenseBase<Derived>& m, double lo, double hi, Rng& rng) {
  using S = typename Derived::Scalar;
  for (Index i = 0; i < m.rows(); ++i)
    for (Index j = 0; j < m.cols(); ++j) m(i, j) = static_cast<S>(rng.uniform(lo, hi));
}

/// Fills `m` with N(mean, stddev) in row-major order.
template <class Derived>
void init_normal(Eigen::DenseBase<Derived>& m, double mean, double stddev, Rng& rng) {
  using S = typename Derived::Scalar;
  for (Index i = 0; i < m.rows(); ++i)
    for (Index j = 0; j < m.cols(); ++j) m(i, j) = static_cast<S>(rng.normal(mean, stddev));
}

/// PyTorch's default `nn.Linear` init: W (out, in) and b (1, out) ~ U(+-1/sqrt(in)).
template <class W, class B>
void init_linear_default(Eigen::DenseBase<W>& weight, Eigen::DenseBase<B>& bias, Rng& rng) {
  if (weight.cols() < 1)
    fail<InvalidArgument>("init_linear_default", "fan_in", weight.cols(), ">= 1");
  const double bound = 1.0 / std::sqrt(static_cast<double>(weight.cols()));
  init_uniform(weight, -bound, bound, rng);
  init_uniform(bias, -bound, bound, rng);
}

/// Xavier/Glorot uniform for a (fan_out, fan_in) weight: U(+-gain*sqrt(6/(fan_in+fan_out))).
template <class W>
void init_xavier_uniform(Eigen::DenseBase<W>& weight, double gain, Rng& rng) {
  if (weight.size() < 1)
    fail<InvalidArgument>("init_xavier_uniform", "weight size", weight.size(), ">= 1");
  const double a = gain * std::sqrt(6.0 / static_cast<double>(weight.rows() + weight.cols()));
  init_uniform(weight, -a, a, rng);
}

/// HF GPT-2 init applied to every parameter of `module` by name (see file header).
/// `n_layer` scales the residual projections ("...c_proj.weight").
template <class Module>
void init_gpt2(Module& module, Index n_layer, Rng& rng, double stddev = 0.02) {
  require(n_layer >= 1, "init_gpt2", "n_layer", n_layer, ">= 1");
  const double resid_std = stddev / std::sqrt(2.0 * static_cast<double>(n_layer));
  module.visit_params([&](std::string_view name, auto& value, auto&) {
    const auto ends = [&](std::string_view suffix) {
      return name.size() >= suffix.size() && name.substr(name.size() - suffix.size()) == suffix;
    };
    const bool is_ln = name.find("ln_") != std::string_view::npos;
    if (ends("bias")) {
      value.setZero();
    } else if (is_ln) {
      value.setOnes();
    } else if (ends("c_proj.weight")) {
      init_normal(value, 0.0, resid_std, rng);
    } else {
      init_normal(value, 0.0, stddev, rng);
    }
  });
}

}  // namespace synthrl
