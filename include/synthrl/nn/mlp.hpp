#pragma once
/// @file nn/mlp.hpp
/// ReLU multi-layer perceptron, the plain reference (docs/style.md section 11): whole-matrix
/// products over all rows, each line the equation it implements. nn/fused_mlp.hpp is the fast
/// version of the same network (same constructor, parameters and names), tested equal to this.
///
///   forward:  h_0 = x;  h_{k+1} = relu(h_k W_k^T + b_k)  (k < L);  y = h_L W_L^T + b_L
///             x: (N, in), h_k: (N, H_k), y: (N, out). Caches x and every h_k.
///   backward(dy, g, r0, c0), each line from the forward line it differentiates:
///             y = h_L W_L^T + b_L          ->  dW_L += dy[:g]^T h_L[:g];  db_L += sum dy[:g];
///                                              dh_L = dy W_L
///             h_{k+1} = relu(z_k)          ->  dz_k = dh_{k+1} * [h_{k+1} > 0]
///             z_k = h_k W_k^T + b_k        ->  dW_k += dz_k[:g]^T h_k[:g];  db_k += sum dz_k[:g];
///                                              dh_k = dz_k W_k
///             dx = dh_0[r0:, c0:]              (rows [r0, N), columns [c0, in))
///   Only rows [0, g) add into the parameter gradients; backward(dy) is g = N, r0 = c0 = 0.
/// Parameters: "fc0.weight", "fc0.bias", ..., "fc<L-1>.*" (hidden layers), then the head
/// ("fc<L>." unless the caller names it; the CQL networks call it "last_fc_layer.").

#include <concepts>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// The layers in -> hidden... -> out, PyTorch default init, drawn from `rng` in layer order
/// (both MLPs build theirs with it, so one seed gives both the same weights).
template <std::floating_point T>
std::vector<Linear<T>> mlp_layers(Index in, const std::vector<Index>& hidden, Index out, Rng& rng,
                                  const char* where) {
  require(!hidden.empty(), where, "number of hidden layers", 0, ">= 1");
  std::vector<Linear<T>> layers;
  Index prev = in;
  for (Index h : hidden) {
    require(h >= 1, where, "hidden size", h, ">= 1");
    layers.emplace_back(prev, h, rng);
    prev = h;
  }
  layers.emplace_back(prev, out, rng);
  return layers;
}

/// The layer stack both MLPs share: sizes, layers, zero_grad and the parameter names.
template <std::floating_point T>
class MlpLayers {
 public:
  Index in_features() const { return layers_.front().in_features(); }
  Index out_features() const { return layers_.back().out_features(); }
  Index feature_dim() const { return layers_.back().in_features(); }
  std::size_t num_hidden() const { return layers_.size() - 1; }
  Linear<T>& layer(std::size_t k) { return layers_.at(k); }
  const Linear<T>& layer(std::size_t k) const { return layers_.at(k); }
  Linear<T>& head() { return layers_.back(); }

  void zero_grad() {
    for (auto& L : layers_) L.zero_grad();
  }
  /// Hands out (name, param, grad): "fc<k>." for the hidden layers, then the head as
  /// `head_name` ("fc<L>." when empty).
  template <class F>
  void visit_params(F&& f, std::string_view head_name = {}) {
    for (std::size_t k = 0; k < layers_.size(); ++k) {
      const std::string pre = k + 1 == layers_.size() && !head_name.empty()
                                  ? std::string(head_name)
                                  : "fc" + std::to_string(k) + ".";
      layers_[k].visit_params(prefixed(f, pre));
    }
  }

 protected:
  MlpLayers() = default;
  explicit MlpLayers(std::vector<Linear<T>> layers) : layers_(std::move(layers)) {}
  std::vector<Linear<T>> layers_;  // hidden layers, then the head
};

/// Plain ReLU MLP in -> hidden... -> out (see the file comment).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class Mlp : public MlpLayers<T> {
  using MlpLayers<T>::layers_;

 public:
  using MlpLayers<T>::feature_dim;
  using MlpLayers<T>::in_features;
  using MlpLayers<T>::out_features;

  Mlp() = default;
  /// in -> hidden... (ReLU) -> out; PyTorch default init for every layer.
  Mlp(Index in, const std::vector<Index>& hidden, Index out, Rng& rng)
      : Mlp(mlp_layers<T>(in, hidden, out, rng, "Mlp::Mlp")) {}
  /// From given layers (at least two; each one's input size the previous one's output size).
  explicit Mlp(std::vector<Linear<T>> layers) : MlpLayers<T>(std::move(layers)) {
    require(layers_.size() >= 2, "Mlp::Mlp", "number of layers", layers_.size(), ">= 2");
    for (std::size_t k = 1; k < layers_.size(); ++k)
      require(layers_[k].in_features() == layers_[k - 1].out_features(), "Mlp::Mlp",
              "input size of layer " + std::to_string(k), layers_[k].in_features(),
              layers_[k - 1].out_features());
    h_.resize(layers_.size() - 1);
  }

  /// x (N, in) -> h_L (N, H_L). Caches for backward_features / backward_through.
  const Mat<T>& forward_features(const Eigen::Ref<const Mat<T>>& x) {
    check_cols("Mlp::forward", "x", x, in_features());
    x_ = x;
    const Mat<T>* h = &x_;
    for (std::size_t k = 0; k < h_.size(); ++k) {
      const Linear<T>& L = layers_[k];
      h_[k].noalias() = *h * L.weight().transpose();        // z_k = h_k W_k^T
      h_[k] = (h_[k].rowwise() + L.bias()).cwiseMax(T(0));  // h_{k+1} = relu(z_k + b_k)
      h = &h_[k];
    }
    return h_.back();
  }
  /// x (N, in) -> y (N, out). Caches for backward.
  const Mat<T>& forward(const Eigen::Ref<const Mat<T>>& x) {
    const Mat<T>& h = forward_features(x);
    y_.noalias() = h * layers_.back().weight().transpose();  // y = h_L W_L^T + b_L
    y_.rowwise() += layers_.back().bias();
    return y_;
  }

  /// dy (N, out) -> dx (N, in): every row adds into the parameter gradients.
  const Mat<T>& backward(const Eigen::Ref<const Mat<T>>& dy) {
    backward(dy, dy.rows(), 0, 0);
    return dx_;
  }
  /// dy (N, out); parameter gradients from rows [0, grad_rows); input_grad() gets rows
  /// [dx_row0, N) and columns [dx_col0, in) of dx.
  void backward(const Eigen::Ref<const Mat<T>>& dy, Index grad_rows, Index dx_row0, Index dx_col0) {
    require_forwarded("Mlp::backward", y_);
    check_same_shape("Mlp::backward", "dy", dy, y_);
    check_rows("Mlp::backward", grad_rows, dx_row0, dx_col0);
    Linear<T>& L = layers_.back();
    L.weight_grad().noalias() += dy.topRows(grad_rows).transpose() * h_.back().topRows(grad_rows);
    L.bias_grad() += dy.topRows(grad_rows).colwise().sum();
    dh_.noalias() = dy * L.weight();  // dh_L = dy W_L
    hidden_backward(grad_rows, dx_row0, dx_col0);
  }
  /// dh (N, H_L) = dL/dh_L back through the hidden layers (as backward()).
  void backward_features(const Eigen::Ref<const Mat<T>>& dh, Index grad_rows, Index dx_row0,
                         Index dx_col0) {
    require_forwarded("Mlp::backward_features", x_);
    check_shape("Mlp::backward_features", "dh", dh, x_.rows(), feature_dim());
    check_rows("Mlp::backward_features", grad_rows, dx_row0, dx_col0);
    dh_ = dh;
    hidden_backward(grad_rows, dx_row0, dx_col0);
  }
  /// dh = dy W (dy (N, m), W (m, H_L): a head on the features) back through the hidden layers.
  void backward_through(const Eigen::Ref<const Mat<T>>& dy, const Mat<T>& W, Index grad_rows,
                        Index dx_row0, Index dx_col0) {
    require_forwarded("Mlp::backward_through", x_);
    check_shape("Mlp::backward_through", "dy", dy, x_.rows(), W.rows());
    check_cols("Mlp::backward_through", "W", W, feature_dim());
    check_rows("Mlp::backward_through", grad_rows, dx_row0, dx_col0);
    dh_.noalias() = dy * W;
    hidden_backward(grad_rows, dx_row0, dx_col0);
  }

  const Mat<T>& input_grad() const { return dx_; }
  const Mat<T>& output() const { return y_; }
  const Mat<T>& features() const { return h_.back(); }
  /// h_{k+1} = relu(z_k) of the last forward: (N, H_k), k < num_hidden().
  const Mat<T>& hidden(std::size_t k) const { return h_.at(k); }

 private:
  void check_rows(const char* where, Index grad_rows, Index dx_row0, Index dx_col0) const {
    const Index N = x_.rows();
    require(grad_rows >= 0 && grad_rows <= N, where, "grad_rows", grad_rows, "in [0, N]");
    require(dx_row0 >= 0 && dx_row0 <= N, where, "dx_row0", dx_row0, "in [0, N]");
    require(dx_col0 >= 0 && dx_col0 < in_features(), where, "dx_col0", dx_col0, "in [0, in)");
  }

  // From dh_ = dL/dh_L down to dx, as in the file comment.
  void hidden_backward(Index g, Index dx_row0, Index dx_col0) {
    for (std::size_t k = h_.size(); k-- > 0;) {
      Linear<T>& L = layers_[k];
      const Mat<T>& below = k > 0 ? h_[k - 1] : x_;    // h_k (x for k = 0)
      dz_ = (h_[k].array() > T(0)).select(dh_, T(0));  // dz_k
      L.weight_grad().noalias() += dz_.topRows(g).transpose() * below.topRows(g);
      L.bias_grad() += dz_.topRows(g).colwise().sum();
      dh_.noalias() = dz_ * L.weight();  // dh_k = dz_k W_k
    }
    dx_ = dh_.bottomRows(x_.rows() - dx_row0).rightCols(in_features() - dx_col0);
  }

  Mat<T> x_;               // (N, in)
  std::vector<Mat<T>> h_;  // h_[k]: (N, H_k) post-ReLU
  Mat<T> y_;               // (N, out)
  Mat<T> dh_, dz_;         // (N, H_k) of the layer being differentiated
  Mat<T> dx_;              // (N - dx_row0, in - dx_col0)
};

}  // namespace synthrl
