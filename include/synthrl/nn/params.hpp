#pragma once
/// @file nn/params.hpp
/// How every module exposes its parameters, so optimisers, checkpoints, gradient clipping and
/// weight transfer treat any model uniformly.
///
/// A module has `template <class F> void visit_params(F&& f)` that calls
///   f(std::string_view name, Dense& value, Dense& grad)
/// once per parameter tensor (Dense is `Mat<T>` or `RowVec<T>`; value and grad have the same
/// shape). Composite modules forward to their children with `prefixed(f, "child.")`, giving
/// dotted names such as "blocks.0.attn.c_attn.weight" (PyTorch's naming).
/// `collect_params` flattens this into `ParamRef`s once (at optimiser construction), so the hot
/// path never builds names or allocates.

#include <string>
#include <string_view>
#include <vector>

#include "synthrl/core/types.hpp"

namespace synthrl {

/// A named parameter tensor and its gradient, both contiguous row-major `(rows, cols)`.
template <class T>
struct ParamRef {
  std::string name;
  T* value = nullptr;
  T* grad = nullptr;
  Index rows = 0, cols = 0;
  Index size() const { return rows * cols; }
  Eigen::Map<Vec<T>> flat_value() const { return {value, size()}; }
  Eigen::Map<Vec<T>> flat_grad() const { return {grad, size()}; }
};

/// Wraps a visitor so that names get `prefix` prepended.
template <class F>
auto prefixed(F& f, std::string_view prefix) {
  return [&f, prefix](std::string_view name, auto& value, auto& grad) {
    std::string full;
    full.reserve(prefix.size() + name.size());
    full.append(prefix).append(name);
    f(std::string_view(full), value, grad);
  };
}

/// Every parameter of `module`, in visiting order (the order is part of the checkpoint format).
template <class T, class Module>
std::vector<ParamRef<T>> collect_params(Module& module) {
  std::vector<ParamRef<T>> out;
  module.visit_params([&](std::string_view name, auto& value, auto& grad) {
    out.push_back({std::string(name), value.data(), grad.data(), value.rows(), value.cols()});
  });
  return out;
}

/// Total number of scalars in the parameters of `module`.
template <class T, class Module>
Index count_params(Module& module) {
  Index n = 0;
  module.visit_params([&](std::string_view, auto& value, auto&) { n += value.size(); });
  return n;
}

/// Replicas (data-parallel lanes): `dst` and `src` list the parameters of two models of one
/// architecture in the same order. dst values <- src values.
template <class T>
void copy_param_values(const std::vector<ParamRef<T>>& src, const std::vector<ParamRef<T>>& dst) {
  for (std::size_t i = 0; i < src.size(); ++i) dst[i].flat_value() = src[i].flat_value();
}
/// dst gradients += src gradients (same layout as copy_param_values).
template <class T>
void add_param_grads(const std::vector<ParamRef<T>>& src, const std::vector<ParamRef<T>>& dst) {
  for (std::size_t i = 0; i < src.size(); ++i) dst[i].flat_grad() += src[i].flat_grad();
}

/// Sets every gradient of `module` to zero.
template <class Module>
void zero_grads(Module& module) {
  module.visit_params([](std::string_view, auto&, auto& grad) { grad.setZero(); });
}

}  // namespace synthrl
