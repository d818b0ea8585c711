#pragma once
/// @file nn/mlp.hpp
/// Multi-layer perceptron built from a sizes list {in, h1, ..., out}:
///
///   h_0 = x;  h_{k+1} = relu(h_k W_k^T + b_k)  for hidden layers;
///   y = act_out(h_L W_L^T + b_L)               (act_out: none, tanh or relu)
///   backward runs the layers in reverse (see linear.hpp, activations.hpp).
///
/// Parameter names follow a PyTorch `nn.Sequential` of Linear/ReLU modules: "0.weight",
/// "0.bias", "2.weight", ... (activations take the odd indices).

#include <concepts>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// ReLU MLP with an optional output activation; PyTorch default init for every Linear.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Mlp {
 public:
  Mlp() = default;
  /// sizes = {in, hidden..., out} (at least 2 entries). out_act: kNone, kRelu or kTanh.
  Mlp(const std::vector<Index>& sizes, Rng& rng, Activation out_act = Activation::kNone)
      : out_act_(out_act) {
    require(sizes.size() >= 2, "Mlp::Mlp", "sizes length", sizes.size(), ">= 2");
    require(out_act != Activation::kGelu, "Mlp::Mlp", "output activation", "gelu",
            "none, relu or tanh");
    for (std::size_t k = 0; k + 1 < sizes.size(); ++k)
      layers_.emplace_back(sizes[k], sizes[k + 1], rng);
    relus_.resize(layers_.size() - 1);
  }

  /// x: (N, sizes.front()) -> y: (N, sizes.back()).
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x) {
    check_cols("Mlp::forward", "x", x, in_features());
    const Mat<T>* h = &layers_[0].forward(x);
    for (std::size_t k = 1; k < layers_.size(); ++k)
      h = &layers_[k].forward(relus_[k - 1].forward(*h));
    switch (out_act_) {
      case Activation::kRelu:
        return out_relu_.forward(*h);
      case Activation::kTanh:
        return out_tanh_.forward(*h);
      default:
        return *h;
    }
  }

  /// dy: (N, out) -> dx: (N, in). Adds into every layer's gradients.
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dy) {
    if (out_act_ == Activation::kRelu) return backward_from(out_relu_.backward(dy));
    if (out_act_ == Activation::kTanh) return backward_from(out_tanh_.backward(dy));
    return backward_from(dy);
  }

  void zero_grad() {
    for (auto& l : layers_) l.zero_grad();
  }
  template <class F>
  void visit_params(F&& f) {
    for (std::size_t k = 0; k < layers_.size(); ++k) {
      const std::string prefix = std::to_string(2 * k) + ".";
      layers_[k].visit_params(prefixed(f, prefix));
    }
  }

  Index in_features() const { return layers_.front().in_features(); }
  Index out_features() const { return layers_.back().out_features(); }
  std::size_t num_layers() const { return layers_.size(); }
  Linear<T>& layer(std::size_t k) { return layers_.at(k); }
  Linear<T>& last() { return layers_.back(); }

 private:
  const Mat<T>& backward_from(Eigen::Ref<const Mat<T>> dy) {
    const Mat<T>* g = &layers_.back().backward(dy);
    for (std::size_t k = layers_.size() - 1; k-- > 0;)
      g = &layers_[k].backward(relus_[k].backward(*g));
    return *g;
  }

  std::vector<Linear<T>> layers_;
  std::vector<ReLU<T>> relus_;  // hidden activations (layers_.size() - 1)
  Activation out_act_ = Activation::kNone;
  ReLU<T> out_relu_;
  Tanh<T> out_tanh_;
};

}  // namespace synthrl
