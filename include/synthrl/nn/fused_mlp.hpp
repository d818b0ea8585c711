#pragma once
/// @file nn/fused_mlp.hpp
/// The fast ReLU MLP: the network of nn/mlp.hpp (same constructor, parameters, names and
/// values up to summation order; tests/nn/test_mlp.cpp holds the two equal), with blocked,
/// fused passes and a row-selective backward, so one forward pass over many row blocks can
/// serve losses whose parameter gradients must not mix. It runs the CQL critics and actor.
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
/// Both passes walk the rows in blocks of kBlockRows through every layer, so a block's
/// activations and gradients stay in the core's cache between layers (a critic's 2816 x 256
/// activations do not); each element is computed as in one product over all rows.
/// Given a lane side (detail::LaneHelp::Side), forward offers every other row block to the
/// other lane, and backward offers each layer's weight gradient dW_k while this lane computes
/// dz_{k-1} (or dx): the pieces write disjoint data (rows of h_k; dW_k versus dz, db and dx),
/// so the result is that of one lane, bit for bit, whichever lane runs them.

#include <algorithm>
#include <concepts>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/lane_help.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/gemm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/mlp.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// ReLU MLP in -> hidden... -> out with blocked, fused passes (see the file comment).
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class FusedMlp : public MlpLayers<T> {
  using MlpLayers<T>::layers_;

 public:
  using MlpLayers<T>::feature_dim;
  using MlpLayers<T>::in_features;
  using MlpLayers<T>::out_features;

  /// Rows per block of the forward and backward passes (256 x 256 floats = 256 KB per buffer);
  /// a multiple of the GEMM's K block, so the weight gradients add exactly as in one product
  /// over all rows.
  static constexpr Index kBlockRows = 256;

  FusedMlp() = default;
  /// in -> hidden... (ReLU) -> out; PyTorch default init for every layer.
  FusedMlp(Index in, const std::vector<Index>& hidden, Index out, Rng& rng)
      : MlpLayers<T>(mlp_layers<T>(in, hidden, out, rng, "FusedMlp::FusedMlp")) {
    h_.resize(hidden.size());
    dzb_.resize(hidden.size());
  }

  /// Side: detail::LaneHelp::Side that may run row blocks on the other lane (nullptr: this lane).
  using Side = detail::LaneHelp::Side;

  /// Hidden layers only: x (N, in) -> features h_L (N, H_L). Caches for backward_features.
  const Mat<T>& forward_features(const Eigen::Ref<const Mat<T>>& x, Side* side = nullptr) {
    forward_blocks(x, side, [](Index, Index) {});
    return h_.back();
  }

  /// x (N, in) -> y (N, out). Caches for backward.
  const Mat<T>& forward(const Eigen::Ref<const Mat<T>>& x, Side* side = nullptr) {
    const Linear<T>& L = layers_.back();
    y_.resize(x.rows(), L.out_features());
    const Mat<T>& h = h_.back();
    forward_blocks(x, side, [&](Index r0, Index n) {
      y_.middleRows(r0, n).noalias() = h.middleRows(r0, n) * L.weight().transpose();
      y_.middleRows(r0, n).rowwise() += L.bias();
    });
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
               detail::GemmWorkspace<T>& ws) const {
    check_cols("FusedMlp::predict", "x", x, in_features());
    const Mat<T>* h = nullptr;
    for (std::size_t k = 0; k + 1 < layers_.size(); ++k) {
      const Linear<T>& L = layers_[k];
      Mat<T>& out = work[k % 2];
      out.resize(x.rows(), L.out_features());
      const detail::BiasRelu<T> bias_relu{L.bias().data()};
      if (h == nullptr)
        detail::gemm(ws, out, x, L.weight().transpose(), T(1), false, bias_relu);
      else
        detail::gemm(ws, out, *h, L.weight().transpose(), T(1), false, bias_relu);
      h = &out;
    }
    const Linear<T>& L = layers_.back();
    y.resize(x.rows(), L.out_features());
    y.noalias() = *h * L.weight().transpose();
    y.rowwise() += L.bias();
  }

  /// See the file comment. dy (N, out). grad_rows = g; input gradient for rows [dx_row0, N)
  /// and columns [dx_col0, in) goes to input_grad() ((N - dx_row0, in - dx_col0)); pass
  /// dx_row0 = N to skip it. side: see the file comment (nullptr: this lane only).
  void backward(const Eigen::Ref<const Mat<T>>& dy, Index grad_rows, Index dx_row0, Index dx_col0,
                Side* side = nullptr) {
    require_forwarded("FusedMlp::backward", y_);
    check_same_shape("FusedMlp::backward", "dy", dy, y_);
    check_rows("FusedMlp::backward", grad_rows, dx_row0, dx_col0);
    Linear<T>& L = layers_.back();
    if (L.out_features() == 1) {
      backward_blocks(
          grad_rows, dx_row0, dx_col0, side,
          [&](Index r0, Index n, Index gb, BlockMap& dz) { scalar_head_block(dy, r0, n, gb, dz); });
      return;
    }
    const Mat<T>& hL = h_.back();
    L.weight_grad().noalias() += dy.topRows(grad_rows).transpose() * hL.topRows(grad_rows);
    add_row_sums(dy, grad_rows, L.bias_grad());
    backward_through(dy, L.weight(), grad_rows, dx_row0, dx_col0, side);
  }

  /// Back-propagates dh (N, H_L) = dL/d(features) through the hidden layers.
  void backward_features(const Eigen::Ref<const Mat<T>>& dh, Index grad_rows, Index dx_row0,
                         Index dx_col0, Side* side = nullptr) {
    require_forwarded("FusedMlp::backward_features", x_);
    check_shape("FusedMlp::backward_features", "dh", dh, x_.rows(), feature_dim());
    check_rows("FusedMlp::backward_features", grad_rows, dx_row0, dx_col0);
    backward_blocks(grad_rows, dx_row0, dx_col0, side,
                    [&](Index r0, Index n, Index gb, BlockMap& dz) {
                      dz = dh.middleRows(r0, n);
                      top_gate(r0, gb).apply(dz);
                    });
  }

  /// Back-propagates dh = dy W (dy (N, m), W (m, H_L): a head on the features) through the
  /// hidden layers, with dh formed inside the product (no copy, no extra pass).
  void backward_through(const Eigen::Ref<const Mat<T>>& dy, const Mat<T>& W, Index grad_rows,
                        Index dx_row0, Index dx_col0, Side* side = nullptr) {
    require_forwarded("FusedMlp::backward_through", x_);
    check_shape("FusedMlp::backward_through", "dy", dy, x_.rows(), W.rows());
    check_cols("FusedMlp::backward_through", "W", W, feature_dim());
    check_rows("FusedMlp::backward_through", grad_rows, dx_row0, dx_col0);
    backward_blocks(grad_rows, dx_row0, dx_col0, side,
                    [&](Index r0, Index n, Index gb, BlockMap& dz) {
                      detail::gemm(ws_, dz, dy.middleRows(r0, n), W, T(1), false, top_gate(r0, gb));
                    });
  }

  const Mat<T>& input_grad() const { return dx_; }
  const Mat<T>& output() const { return y_; }
  const Mat<T>& features() const { return h_.back(); }

 private:
  // acc += sum of the first g rows of m (contiguous row adds; a column-wise sum of a
  // row-major matrix would walk it with a stride).
  template <class M>
  static void add_row_sums(const M& m, Index g, RowVec<T>& acc) {
    for (Index r = 0; r < g; ++r) acc += m.row(r);
  }

  void check_rows(const char* where, Index grad_rows, Index dx_row0, Index dx_col0) const {
    const Index N = x_.rows();
    require(grad_rows >= 0 && grad_rows <= N, where, "grad_rows", grad_rows, "in [0, N]");
    require(dx_row0 >= 0 && dx_row0 <= N, where, "dx_row0", dx_row0, "in [0, N]");
    require(dx_col0 >= 0 && dx_col0 < in_features(), where, "dx_col0", dx_col0, "in [0, in)");
  }

  // Hidden layers kBlockRows rows at a time (a block's activations stay in cache from one
  // layer to the next; each element's sum is the same as in one product over all rows), then
  // `head(r0, n)` on the block's features. Blocks go in pairs, the second offered to the other
  // lane (with its own packing and h_0 buffers).
  template <class Head>
  void forward_blocks(const Eigen::Ref<const Mat<T>>& x, Side* side, Head&& head) {
    check_cols("FusedMlp::forward", "x", x, in_features());
    x_ = x;
    const Index N = x_.rows();
    recompute_h0_ = h_.size() > 1 && N > kBlockRows;
    for (std::size_t k = 0; k < h_.size(); ++k)
      if (keeps(k)) h_[k].resize(N, layers_[k].out_features());
    const auto block = [&](Index r0, Index n, detail::GemmWorkspace<T>& ws, Mat<T>& h0) {
      for (std::size_t k = 0; k < h_.size(); ++k) layer_forward(k, r0, n, ws, h0);
      head(r0, n);
    };
    for (Index r0 = 0; r0 < N;) {
      const Index n = std::min(kBlockRows, N - r0), r1 = r0 + n;
      if (side == nullptr || r1 == N) {
        block(r0, n, ws_, h0_);
        r0 = r1;
        continue;
      }
      const Index n1 = std::min(kBlockRows, N - r1);
      side->split([&] { block(r0, n, ws_, h0_); }, [&] { block(r1, n1, ws_side_, h0_side_); });
      r0 = r1 + n1;
    }
  }

  // h_0 is not kept when deeper layers exist and there are several blocks: the backward pass
  // recomputes it block by block from x (a thin product, K = in), which costs less than its
  // round trip through memory (N x H_0 floats written, then read back). h0_ holds the current
  // block's h_0. One block stays in cache anyway, so it is kept.
  bool keeps(std::size_t k) const { return k > 0 || !recompute_h0_; }

  // Rows [r0, r0 + n) of h_k (k < number of hidden layers) or, for k = -1, of x. A h_0 that
  // is not kept is the current block's, in `h0` (block_of).
  Eigen::Map<const Mat<T>> rows_of(std::ptrdiff_t k, Index r0, Index n, const Mat<T>& h0) const {
    if (k < 0) return {x_.data() + r0 * x_.cols(), n, x_.cols()};
    const std::size_t u = static_cast<std::size_t>(k);
    if (!keeps(u)) return {h0.data(), n, h0.cols()};
    return {h_[u].data() + r0 * h_[u].cols(), n, h_[u].cols()};
  }

  // h_k = relu(h_{k-1} W_k^T + b_k) for block rows [r0, r0 + n), packing in ws (h_0 in h0 when
  // not kept).
  void layer_forward(std::size_t k, Index r0, Index n, detail::GemmWorkspace<T>& ws, Mat<T>& h0) {
    const Linear<T>& L = layers_[k];
    const auto in = rows_of(static_cast<std::ptrdiff_t>(k) - 1, r0, n, h0);
    const detail::BiasRelu<T> bias_relu{L.bias().data()};
    if (keeps(k)) {
      detail::gemm(ws, h_[k].middleRows(r0, n), in, L.weight().transpose(), T(1), false, bias_relu);
    } else {
      detail::gemm(ws, block_of(h0, n, L.out_features()), in, L.weight().transpose(), T(1), false,
                   bias_relu);
    }
  }

  // The first n rows of `buf` as an (n, cols) matrix. buf only grows, so the blocks of every
  // pass reuse it (no allocation once warm, whatever the last block's size).
  using BlockMap = Eigen::Map<Mat<T>>;
  static BlockMap block_of(Mat<T>& buf, Index n, Index cols) {
    if (buf.cols() != cols || buf.rows() < n) buf.resize(n, cols);
    return {buf.data(), n, cols};
  }

  // ReLU gate of the top hidden layer for block rows [r0, r0 + n), adding rows [0, gb) of
  // the block into that layer's bias gradient.
  detail::ReluGateSum<T> top_gate(Index r0, Index gb) {
    const Mat<T>& hL = h_.back();
    T* db = layers_[layers_.size() - 2].bias_grad().data();
    return {{hL.data() + r0 * hL.cols(), hL.cols()}, db, gb};
  }

  // Scalar head y = h_L w^T + b on block rows r = r0 + i (i < n) of h_L (N, H):
  //   dz[i] = [h_L[r] > 0] dy_r w;  for i < gb: dw += dy_r h_L[r], db += dy_r, db_L += dz[i].
  void scalar_head_block(const Eigen::Ref<const Mat<T>>& dy, Index r0, Index n, Index gb,
                         BlockMap& dz) {
    Linear<T>& L = layers_.back();
    const Mat<T>& hL = h_.back();
    const auto w = L.weight().row(0).array();
    auto dw = L.weight_grad().row(0).array();
    auto db_l = layers_[layers_.size() - 2].bias_grad().array();
    T& db = L.bias_grad()(0);
    for (Index i = 0; i < n; ++i) {
      const T c = dy(r0 + i, 0);
      const auto h = hL.row(r0 + i).array();
      auto d = dz.row(i).array();
      d = (h > T(0)).select(c * w, T(0));
      if (i >= gb) continue;
      db += c;
      dw += c * h;
      db_l += d;
    }
  }

  // Back-propagation through the hidden layers, kBlockRows rows at a time (each block's
  // gradients stay in cache from one layer to the next). `top(r0, n, gb, dz)` writes dL/dz of
  // the top hidden layer for block rows [r0, r0 + n) into dz (n, H_L), already through its ReLU
  // and with rows [0, gb) added into its bias gradient. Rows needed: [0, g) for the parameter
  // gradients and [dx_row0, N) for dx; blocks start at multiples of kBlockRows, so each weight
  // gradient adds its rows in the order (and the K blocks) of one product over rows [0, g).
  template <class Top>
  void backward_blocks(Index grad_rows, Index dx_row0, Index dx_col0, Side* side, Top&& top) {
    const Index N = x_.rows(), g = grad_rows;
    const Index end = dx_row0 < N ? N : g;
    const Index nc = in_features() - dx_col0;
    dx_.resize(N - dx_row0, nc);
    for (Index r0 = 0; r0 < end; r0 += kBlockRows) {
      const Index n = std::min(kBlockRows, end - r0), gb = std::clamp<Index>(g - r0, 0, n);
      const Index lo = std::max(r0, dx_row0), m = r0 + n - lo;  // dx rows of this block
      if (!keeps(0)) layer_forward(0, r0, n, ws_, h0_);
      BlockMap top_dz = block_of(dzb_.back(), n, layers_[h_.size() - 1].out_features());
      top(r0, n, gb, top_dz);
      for (std::size_t kk = h_.size(); kk-- > 0;) {
        const BlockMap dz = block_of(dzb_[kk], n, layers_[kk].out_features());  // dL/dz_kk
        // dW_kk += rows [0, gb) of dz_kk^T h_{kk-1} (x for kk = 0).
        const auto weight_grad = [&](detail::GemmWorkspace<T>& ws) {
          if (gb > 0)
            detail::gemm(ws, layers_[kk].weight_grad(), dz.topRows(gb).transpose(),
                         rows_of(static_cast<std::ptrdiff_t>(kk) - 1, r0, gb, h0_), T(1), true);
        };
        // dz_{kk-1} = (dz_kk W_kk) * [h_{kk-1} > 0], db_{kk-1} += its rows [0, gb); for kk = 0
        // the input gradient of the block's rows [lo, r0 + n).
        const auto below = [&] {
          if (kk > 0) {
            const Index width = layers_[kk - 1].out_features();
            const auto h = rows_of(static_cast<std::ptrdiff_t>(kk) - 1, r0, n, h0_);
            detail::gemm(
                ws_, block_of(dzb_[kk - 1], n, width), dz, layers_[kk].weight(), T(1), false,
                detail::ReluGateSum<T>{{h.data(), width}, layers_[kk - 1].bias_grad().data(), gb});
          } else if (m > 0) {
            detail::gemm(ws_, dx_.middleRows(lo - dx_row0, m), dz.middleRows(lo - r0, m),
                         layers_[0].weight().rightCols(nc), T(1), false);
          }
        };
        if (side != nullptr && gb > 0 && (kk > 0 || m > 0)) {
          side->split(below, [&] { weight_grad(ws_side_); });
        } else {
          weight_grad(ws_);
          below();
        }
      }
    }
  }

  Mat<T> x_;                             // (N, in)
  std::vector<Mat<T>> h_;                // h_[k]: (N, H_k) post-ReLU (h_[0] unless recompute_h0_)
  Mat<T> h0_, h0_side_;                  // (n, H_0) h_0 of the current block when recompute_h0_
  bool recompute_h0_ = false;            // h_0 recomputed per block in backward (set by forward)
  std::vector<Mat<T>> dzb_;              // dzb_[k]: (n, H_k) gradient before ReLU of one row block
  Mat<T> y_;                             // (N, out)
  Mat<T> dx_;                            // (N - dx_row0, in - dx_col0)
  mutable detail::GemmWorkspace<T> ws_;  // packing buffers of the products (predict is const)
  detail::GemmWorkspace<T> ws_side_;     // those of the pieces offered to the other lane
};

}  // namespace synthrl
