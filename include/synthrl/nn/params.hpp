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

/// Split of a parameter list for two lanes: the first entry boundary at or after half of the
/// elements such that no tensor (value buffer) is listed on both sides (params.size(): none).
template <class T>
std::size_t half_split(const std::vector<ParamRef<T>>& params) {
  Index total = 0, seen = 0;
  for (const auto& p : params) total += p.size();
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (i > 0 && 2 * seen >= total) {
      bool shared = false;
      for (std::size_t a = 0; a < i && !shared; ++a)
        for (std::size_t b = i; b < params.size() && !shared; ++b)
          shared = params[a].size() > 0 && params[a].value == params[b].value;
      if (!shared) return i;
    }
    seen += params[i].size();
  }
  return params.size();
}

/// copy_param_values and add_param_grads with the entries split over two lanes
/// (`lanes.run(f0, f1)`, e.g. detail::TwoLane) at half_split(src): element-wise, so the same
/// result as one pass.
template <class T, class Lanes>
void copy_param_values(const std::vector<ParamRef<T>>& src, const std::vector<ParamRef<T>>& dst,
                       Lanes& lanes) {
  const std::size_t cut = half_split(src);
  const auto part = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) dst[i].flat_value() = src[i].flat_value();
  };
  lanes.run([&] { part(0, cut); }, [&] { part(cut, src.size()); });
}
template <class T, class Lanes>
void add_param_grads(const std::vector<ParamRef<T>>& src, const std::vector<ParamRef<T>>& dst,
                     Lanes& lanes) {
  const std::size_t cut = half_split(dst);
  const auto part = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) dst[i].flat_grad() += src[i].flat_grad();
  };
  lanes.run([&] { part(0, cut); }, [&] { part(cut, src.size()); });
}

/// Sets every gradient of `module` to zero.
template <class Module>
void zero_grads(Module& module) {
  module.visit_params([](std::string_view, auto&, auto& grad) { grad.setZero(); });
}

}  // namespace synthrl
