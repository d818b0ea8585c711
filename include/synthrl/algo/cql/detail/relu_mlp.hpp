#pragma once
/// @file algo/cql/detail/relu_mlp.hpp
/// The ReLU MLP behind the CQL critics and actor, with a row-selective backward so one forward
/// pass over many row blocks can serve losses whose parameter gradients must not mix.
///
///   forward:  h_0 = x;  h_{k+1} = relu(h_k W_k^T + b_k)  (k < L);  y = h_L W_L^T + b_L
///             x: (N, in), h_k: (N, H_k), y: (N, out). Caches x and every h_k.
///   backward(dy, grad_rows, dx_row0, dx_col0):
///             dh_L = dy W_L;           dW_L += dy[:g]^T h_L[:g];  db_L += sum dy[:g]
///             dz_k = dh_{k+1} * [h_{k+1} > 0]                    (ReLU, from h_{k+1} = relu(z_k))
///             dW_k += dz_k[:g]^T h_k[:g];  db_k += sum dz_k[:g];  dh_k = dz_k W_k
///             dx[r0:, c0:] = dz_0[r0:] W_0[:, c0:]                (only the rows/cols asked for)
///   Only rows [0, g) add into parameter gradients; rows [g, N) still back-propagate to dx.
///   That lets the CQL policy-loss rows (whose critic-parameter gradients torch discards) share
///   the forward GEMMs with the Q-loss rows.
/// The products run through detail::gemm with bias + ReLU (forward) and the ReLU gate + the
/// bias-gradient row sums (backward) done in their stores (nn/detail/gemm_epilogue.hpp).

#include <concepts>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/gemm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl::detail {

template <std::floating_point T>
class ReluMlp {
 public:
  ReluMlp() = default;
  /// in -> hidden... (ReLU) -> out; PyTorch default init for every layer.
  ReluMlp(Index in, const std::vector<Index>& hidden, Index out, Rng& rng) {
    require(!hidden.empty(), "ReluMlp::ReluMlp", "number of hidden layers", 0, ">= 1");
    Index prev = in;
    for (Index h : hidden) {
      require(h >= 1, "ReluMlp::ReluMlp", "hidden size", h, ">= 1");
      layers_.emplace_back(prev, h, rng);
      prev = h;
    }
    layers_.emplace_back(prev, out, rng);
    h_.resize(hidden.size());
    dz_.resize(hidden.size());
  }

  Index in_features() const { return layers_.front().in_features(); }
  Index out_features() const { return layers_.back().out_features(); }
  Index feature_dim() const { return layers_.back().in_features(); }
  std::size_t num_hidden() const { return layers_.size() - 1; }
  Linear<T>& layer(std::size_t k) { return layers_[k]; }
  const Linear<T>& layer(std::size_t k) const { return layers_[k]; }
  Linear<T>& head() { return layers_.back(); }

  /// Hidden layers only: x (N, in) -> features h_L (N, H_L). Caches for backward_features.
  const Mat<T>& forward_features(const Eigen::Ref<const Mat<T>>& x) {
    check_cols("ReluMlp::forward", "x", x, in_features());
    x_ = x;
    const Mat<T>* h = &x_;
    for (std::size_t k = 0; k < h_.size(); ++k) {
      Linear<T>& L = layers_[k];
      h_[k].resize(h->rows(), L.out_features());
      gemm(ws_, h_[k], *h, L.weight().transpose(), T(1), false, BiasRelu<T>{L.bias().data()});
      h = &h_[k];
    }
    return *h;
  }

  /// x (N, in) -> y (N, out). Caches for backward.
  const Mat<T>& forward(const Eigen::Ref<const Mat<T>>& x) {
    const Mat<T>& h = forward_features(x);
    Linear<T>& L = layers_.back();
    y_.resize(h.rows(), L.out_features());
    y_.noalias() = h * L.weight().transpose();
    y_.rowwise() += L.bias();
    return y_;
  }

  /// Forward without touching the caches (target networks, evaluation): y = f(x).
  /// `work` holds two (N, H) scratch buffers.
  void predict(const Eigen::Ref<const Mat<T>>& x, Mat<T>& y, Mat<T> (&work)[2]) const {
    predict(x, y, work, ws_);
  }
  /// Same, with the caller's packing buffers: touches nothing of this network, so it may run on
  /// one thread while another runs forward/backward.
  void predict(const Eigen::Ref<const Mat<T>>& x, Mat<T>& y, Mat<T> (&work)[2],
               GemmWorkspace<T>& ws) const {
    check_cols("ReluMlp::predict", "x", x, in_features());
    const Mat<T>* h = nullptr;
    for (std::size_t k = 0; k + 1 < layers_.size(); ++k) {
      const Linear<T>& L = layers_[k];
      Mat<T>& out = work[k % 2];
      out.resize(x.rows(), L.out_features());
      const BiasRelu<T> bias_relu{L.bias().data()};
      if (h == nullptr) gemm(ws, out, x, L.weight().transpose(), T(1), false, bias_relu);
      else gemm(ws, out, *h, L.weight().transpose(), T(1), false, bias_relu);
      h = &out;
    }
    const Linear<T>& L = layers_.back();
    y.resize(x.rows(), L.out_features());
    y.noalias() = *h * L.weight().transpose();
    y.rowwise() += L.bias();
  }

  /// See the file comment. dy (N, out). grad_rows = g; input gradient for rows [dx_row0, N)
  /// and columns [dx_col0, in) goes to input_grad() ((N - dx_row0, in - dx_col0)); pass
  /// dx_row0 = N to skip it.
  void backward(const Eigen::Ref<const Mat<T>>& dy, Index grad_rows, Index dx_row0,
                Index dx_col0) {
    require_forwarded("ReluMlp::backward", y_);
    check_same_shape("ReluMlp::backward", "dy", dy, y_);
    Linear<T>& L = layers_.back();
    const Mat<T>& hL = h_.back();
    require(grad_rows >= 0 && grad_rows <= hL.rows(), "ReluMlp::backward", "grad_rows",
            grad_rows, "in [0, N]");
    const Index g = grad_rows;
    L.weight_grad().noalias() += dy.topRows(g).transpose() * hL.topRows(g);
    add_row_sums(dy, g, L.bias_grad());
    if (L.out_features() == 1) {
      // Rank-1: dz_L = [h_L > 0] dy w, one pass that also adds rows [0, g) into db_L.
      Mat<T>& dz = dz_.back();
      dz.resize(hL.rows(), hL.cols());
      const auto w = L.weight().row(0).array();
      auto& db = layers_[layers_.size() - 2].bias_grad();
      for (Index r = 0; r < hL.rows(); ++r) {
        dz.row(r) = (hL.row(r).array() > T(0)).select(dy(r, 0) * w, T(0));
        if (r < g) db += dz.row(r);
      }
      backward_hidden(grad_rows, dx_row0, dx_col0, true);
    } else {
      backward_through(dy, L.weight(), grad_rows, dx_row0, dx_col0);
    }
  }

  /// Back-propagates dh (N, H_L) = dL/d(features) through the hidden layers.
  void backward_features(const Eigen::Ref<const Mat<T>>& dh, Index grad_rows, Index dx_row0,
                         Index dx_col0) {
    require_forwarded("ReluMlp::backward_features", x_);
    check_shape("ReluMlp::backward_features", "dh", dh, x_.rows(), feature_dim());
    dz_.back() = dh;
    backward_hidden(grad_rows, dx_row0, dx_col0, false);
  }

  /// Back-propagates dh = dy W (dy (N, m), W (m, H_L): a head on the features) through the
  /// hidden layers, with dh formed inside the product (no copy, no extra pass).
  void backward_through(const Eigen::Ref<const Mat<T>>& dy, const Mat<T>& W, Index grad_rows,
                        Index dx_row0, Index dx_col0) {
    require_forwarded("ReluMlp::backward_through", x_);
    check_shape("ReluMlp::backward_through", "dy", dy, x_.rows(), W.rows());
    check_cols("ReluMlp::backward_through", "W", W, feature_dim());
    require(grad_rows >= 0 && grad_rows <= x_.rows(), "ReluMlp::backward_through", "grad_rows",
            grad_rows, "in [0, N]");  // before the product adds into the bias gradient
    const Mat<T>& hL = h_.back();
    Mat<T>& dz = dz_.back();
    dz.resize(hL.rows(), hL.cols());
    gemm(ws_, dz, dy, W, T(1), false,
         ReluGateSum<T>{{hL.data(), hL.cols()}, layers_[layers_.size() - 2].bias_grad().data(),
                        grad_rows});
    backward_hidden(grad_rows, dx_row0, dx_col0, true);
  }

  const Mat<T>& input_grad() const { return dx_; }
  const Mat<T>& output() const { return y_; }
  const Mat<T>& features() const { return h_.back(); }

  void zero_grad() {
    for (auto& L : layers_) L.zero_grad();
  }
  /// "fc0.weight", "fc0.bias", ..., then the head as `head_name`.weight/bias.
  template <class F>
  void visit_params(F&& f, std::string_view head_name = "last_fc_layer.") {
    for (std::size_t k = 0; k + 1 < layers_.size(); ++k) {
      const std::string pre = "fc" + std::to_string(k) + ".";
      layers_[k].visit_params(prefixed(f, pre));
    }
    layers_.back().visit_params(prefixed(f, head_name));
  }

 private:
  // acc += sum of the first g rows of m (contiguous row adds; a column-wise sum of a
  // row-major matrix would walk it with a stride).
  template <class M>
  static void add_row_sums(const M& m, Index g, RowVec<T>& acc) {
    for (Index r = 0; r < g; ++r) acc += m.row(r);
  }

  // Back-propagation through the hidden layers from dL/dh_L held in dz_.back() (already
  // through the top ReLU, with its bias gradient added, when `top_done`).
  void backward_hidden(Index grad_rows, Index dx_row0, Index dx_col0, bool top_done) {
    const Index N = x_.rows();
    require(grad_rows >= 0 && grad_rows <= N, "ReluMlp::backward", "grad_rows", grad_rows,
            "in [0, N]");
    require(dx_row0 >= 0 && dx_row0 <= N, "ReluMlp::backward", "dx_row0", dx_row0, "in [0, N]");
    require(dx_col0 >= 0 && dx_col0 < in_features(), "ReluMlp::backward", "dx_col0", dx_col0,
            "in [0, in)");
    const Index g = grad_rows;
    for (std::size_t kk = h_.size(); kk-- > 0;) {
      Mat<T>& dz = dz_[kk];
      const Mat<T>& hk1 = h_[kk];  // output of layer kk
      Linear<T>& L = layers_[kk];
      // dz = dh * ReLU'(z) with ReLU'(z) = [h > 0]; db += sum of rows [0, g) of dz.
      const ReluGateSum<T> relu_grad{{hk1.data(), hk1.cols()}, L.bias_grad().data(), g};
      if (kk + 1 < h_.size()) {
        dz.resize(N, hk1.cols());
        gemm(ws_, dz, dz_[kk + 1], layers_[kk + 1].weight(), T(1), false, relu_grad);
      } else if (!top_done) {
        relu_grad.apply(dz);
      }
      const Mat<T>& hin = kk == 0 ? x_ : h_[kk - 1];
      gemm(ws_, L.weight_grad(), dz.topRows(g).transpose(), hin.topRows(g), T(1), true);
    }
    const Index nr = N - dx_row0, nc = in_features() - dx_col0;
    dx_.resize(nr, nc);
    if (nr > 0)
      gemm(ws_, dx_, dz_[0].bottomRows(nr), layers_[0].weight().rightCols(nc), T(1), false);
  }

  std::vector<Linear<T>> layers_;
  Mat<T> x_;                 // (N, in)
  std::vector<Mat<T>> h_;    // h_[k]: (N, H_k) post-ReLU
  std::vector<Mat<T>> dz_;   // dz_[k]: (N, H_k) gradient before ReLU
  Mat<T> y_;                 // (N, out)
  Mat<T> dx_;                // (N - dx_row0, in - dx_col0)
  mutable GemmWorkspace<T> ws_;  // packing buffers of the products (predict is const)
};

}  // namespace synthrl::detail
