#pragma once
/// @file nn/causal_self_attention.hpp
/// Multi-head causal self-attention with HF GPT-2 structure (arXiv:1706.03762; GPT-2):
/// fused projection `c_attn` C -> 3C, output projection `c_proj` C -> C.
///
///   forward (x: (B*T, C), per sequence b and head h, D = C / H, scale = 1/sqrt(D)):
///     qkv = c_attn(x)                                       (B*T, 3C)  [q | k | v]
///     S_ij = scale q_i . k_j + pad_j      for j <= i        (T, T) per (b, h)
///            pad_j = 0 if key_mask(b, j) = 1, else -inf (see "Masking" below)
///     P_i  = softmax_j<=i S_ij,  P_ij = 0 for j > i           cache: P (B*H*T, T)
///     Pd   = attn_dropout(P)   (causal form, dropout.hpp)    cache: its mask
///     Y_h  = Pd V_h                                           (B*T, C) heads side by side
///     out  = resid_dropout(c_proj(Y))                         (B*T, C)
///   backward (dout):
///     dY   = c_proj.backward(resid_dropout.backward(dout))
///     dPd  = dY_h V_h^T;  dV_h = Pd^T dY_h                   (from Y_h = Pd V_h)
///     dP   = attn_dropout.backward(dPd)
///     dS_ij = P_ij (dP_ij - sum_k P_ik dP_ik)  for j <= i     (softmax; 0 above the diagonal)
///     dQ_h = scale dS K_h;  dK_h = scale dS^T Q_h           (from S = scale Q K^T)
///     dx   = c_attn.backward(dqkv)
///
/// Masking: future keys (j > i) are excluded exactly (probability 0, gradient 0), so outputs
/// at position t never depend on tokens after t. HF GPT-2 adds -10000 to the scores of padded
/// keys; in floating point that gives them probability 0 whenever the query also sees an
/// unpadded key, and cancels (a uniform shift) when all its visible keys are padded. We compute
/// exactly that without the large offset: padded keys are excluded (-inf) for queries that see
/// a real key, and a fully padded query row takes a plain softmax over its past (padded) keys,
/// so it stays finite and its gradients are accurate. HF also lets *future* unpadded keys into
/// fully padded rows (its causal mask is a -10000 replacement, not an exclusion); those rows
/// never influence unpadded positions, so outputs and gradients at unpadded positions agree
/// with HF.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/gemm.hpp"
#include "synthrl/nn/detail/parallel.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// Causal multi-head self-attention. Parameters "c_attn.weight" (3C, C), "c_attn.bias" (1, 3C),
/// "c_proj.weight" (C, C), "c_proj.bias" (1, C); weights are (out, in), i.e. the transpose of
/// HF's Conv1D storage.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class CausalSelfAttention {
 public:
  CausalSelfAttention() = default;
  /// Zero-initialised weights (to be loaded).
  explicit CausalSelfAttention(const GptConfig& cfg)
      : C_(cfg.n_embd),
        H_(cfg.n_head),
        c_attn_(cfg.n_embd, 3 * cfg.n_embd),
        c_proj_(cfg.n_embd, cfg.n_embd),
        attn_drop_(cfg.attn_pdrop),
        resid_drop_(cfg.resid_pdrop) {
    cfg.validate("CausalSelfAttention::CausalSelfAttention");
  }
  /// GPT-2 init (see init.hpp) with cfg.n_layer scaling c_proj.
  CausalSelfAttention(const GptConfig& cfg, Rng& rng) : CausalSelfAttention(cfg) {
    init_gpt2(*this, cfg.n_layer, rng, cfg.initializer_range);
  }

  /// x: (B*T, C) -> (B*T, C), causal attention within each of the B sequences.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L) {
    return forward_impl(x, B, L, nullptr);
  }
  /// As above with key_mask (B, T): 1 = real token, 0 = padding.
  const Mat<T>& forward(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat& key_mask) {
    return forward_impl(x, B, L, &key_mask);
  }

  /// dout: (B*T, C) -> dx: (B*T, C). Adds into c_attn and c_proj gradients.
  const Mat<T>& backward(Eigen::Ref<const Mat<T>> dout) {
    require_forwarded("CausalSelfAttention::backward", att_);
    check_shape("CausalSelfAttention::backward", "dout", dout, B_ * T_, C_);
    // Dropout layers that were inactive in forward are skipped (no copies).
    const Eigen::Ref<const Mat<T>> dproj =
        resid_dropped_ ? Eigen::Ref<const Mat<T>>(resid_drop_.backward(dout)) : dout;
    const Mat<T>& dY = c_proj_.backward(dproj);  // (B*T, C)
    dqkv_.resize(B_ * T_, 3 * C_);
    [[maybe_unused]] const int threads = prepare_scratch();
    const Index items = B_ * H_;
    SYNTHRL_PARALLEL_FOR_IF(threads > 1 && items > 1, threads)
    for (Index bh = 0; bh < items; ++bh) backward_item(bh, dY, scratch_[detail::thread_index()]);
    return c_attn_.backward(dqkv_);
  }

  void zero_grad() {
    c_attn_.zero_grad();
    c_proj_.zero_grad();
  }
  template <class F>
  void visit_params(F&& f) {
    c_attn_.visit_params(prefixed(f, "c_attn."));
    c_proj_.visit_params(prefixed(f, "c_proj."));
  }

  /// Dropout mode (see dropout.hpp): train(rng) borrows rng, eval() is deterministic.
  void train(Rng& rng, SequenceLane lane = {}) { train_all(rng, lane, attn_drop_, resid_drop_); }
  void eval() { eval_all(attn_drop_, resid_drop_); }

  Linear<T>& c_attn() { return c_attn_; }
  Linear<T>& c_proj() { return c_proj_; }
  /// Attention probabilities of the last forward, before dropout: (B*H*T, T), row
  /// (b*H + h)*T + i holds query i of sequence b, head h.
  const Mat<T>& probabilities() const { return att_; }

 private:
  /// Query rows per causal block: rows [r0, r0 + kBlock) multiply keys [0, r0 + kBlock) only.
  /// Zero beyond the blocks: entries (i, j >= block_end(i)) of att_ are never written once the
  /// matrix has its shape (it is zeroed then), so each pass clears only the entries (i, j),
  /// i < j < block_end(i), which the block's product wrote (at T = 1024 a 1/16 of the upper
  /// triangle; the rest is never touched again).
  static constexpr Index kBlock = 64;
  Index block_end(Index i) const { return std::min(T_, (i / kBlock + 1) * kBlock); }
  using Stride = Eigen::OuterStride<>;
  using Strided = Eigen::Map<Mat<T>, 0, Stride>;
  using CStrided = Eigen::Map<const Mat<T>, 0, Stride>;

  /// Per-thread buffers of the (sequence, head) loops.
  struct Scratch {
    detail::GemmWorkspace<T> ws;  // GEMM packing buffers
    Mat<T> dP;                    // (kBlock, T) dPd, then dS, of one block of query rows
    RowVec<T> pad, keep;          // (1, T) key mask: additive (0 / -inf), factor (1 / 0)
  };

  // Sizes one Scratch per loop thread (allocates only when the thread count grows).
  int prepare_scratch() {
    const int threads = detail::loop_threads();
    if (scratch_.size() < static_cast<std::size_t>(threads))
      scratch_.resize(static_cast<std::size_t>(threads));
    return threads;
  }

  // Views of one (sequence b, head h) item: rows [b*T, (b+1)*T), columns of head h.
  CStrided head_of(const Mat<T>& m, Index b, Index h, Index part) const {
    const Index C = C_, D = C_ / H_, W = m.cols();
    return CStrided(m.data() + b * T_ * W + part * C + h * D, T_, D, Stride(W));
  }
  Strided head_of(Mat<T>& m, Index b, Index h, Index part) {
    const Index C = C_, D = C_ / H_, W = m.cols();
    return Strided(m.data() + b * T_ * W + part * C + h * D, T_, D, Stride(W));
  }

  // Scores and softmax of item bh = b*H + h into att_ rows [bh*T, (bh+1)*T).
  void scores_item(Index bh, const Mat<T>& qkv, const TokenMat* mask, Scratch& sc) {
    const Index b = bh / H_, h = bh % H_, L = T_;
    const T scale = T(1) / std::sqrt(static_cast<T>(C_ / H_));
    const CStrided q = head_of(qkv, b, h, 0), k = head_of(qkv, b, h, 1);
    // first_real: the first unpadded key. Queries i >= first_real see a real key, so padded
    // keys get probability exactly 0 (what -10000 gives after exp underflow); queries
    // i < first_real see only padded keys, where HF's uniform -10000 shift cancels.
    Index first_real = 0;
    if (mask) {
      sc.pad.resize(L);
      sc.keep.resize(L);
      while (first_real < L && (*mask)(b, first_real) == 0) ++first_real;
      for (Index j = 0; j < L; ++j) {
        const bool padded = (*mask)(b, j) == 0;
        sc.pad(j) = padded ? -std::numeric_limits<T>::infinity() : T(0);
        sc.keep(j) = padded ? T(0) : T(1);
      }
    }
    auto S = att_.middleRows(bh * L, L);  // (T, T)
    // Causal blocking: query rows [i0, i1) only need keys [0, i1).
    for (Index i0 = 0; i0 < L; i0 += kBlock) {
      const Index i1 = std::min(L, i0 + kBlock);
      detail::gemm(sc.ws, S.block(i0, 0, i1 - i0, i1), q.middleRows(i0, i1 - i0),
                   k.topRows(i1).transpose(), T(1), false);
    }
    for (Index i = 0; i < L; ++i) {
      auto s = S.row(i).head(i + 1).array();
      if (mask && i >= first_real) {
        s = s * scale + sc.pad.head(i + 1).array();
        const T mx = s.maxCoeff();
        // Vectorised exp maps -inf to a tiny positive number; keep makes it exactly 0.
        s = (s - mx).exp() * sc.keep.head(i + 1).array();
      } else {
        s *= scale;
        const T mx = s.maxCoeff();
        s = (s - mx).exp();
      }
      s /= s.sum();
      S.row(i).segment(i + 1, block_end(i) - i - 1).setZero();  // the product wrote them
    }
  }

  // Y_h = Pd V_h for item bh.
  void values_item(Index bh, const Mat<T>& qkv, const Mat<T>& Pd, Scratch& sc) {
    const Index b = bh / H_, h = bh % H_, L = T_;
    const CStrided v = head_of(qkv, b, h, 2);
    Strided y = head_of(Y_, b, h, 0);
    for (Index i0 = 0; i0 < L; i0 += kBlock) {
      const Index i1 = std::min(L, i0 + kBlock);
      detail::gemm(sc.ws, y.middleRows(i0, i1 - i0), Pd.block(bh * L + i0, 0, i1 - i0, i1),
                   v.topRows(i1), T(1), false);
    }
  }

  // Backward of item bh into the q, k, v columns of dqkv_.
  void backward_item(Index bh, const Mat<T>& dY, Scratch& sc) {
    const Index b = bh / H_, h = bh % H_, L = T_, a0 = bh * L;
    const T scale = T(1) / std::sqrt(static_cast<T>(C_ / H_));
    const Mat<T>& qkv = c_attn_.output();                          // (B*T, 3C)
    const Mat<T>& Pd = att_dropped_ ? attn_drop_.output() : att_;  // (B*H*T, T)
    const CStrided q = head_of(qkv, b, h, 0), k = head_of(qkv, b, h, 1), v = head_of(qkv, b, h, 2),
                   dy = head_of(dY, b, h, 0);
    Strided dq = head_of(dqkv_, b, h, 0), dk = head_of(dqkv_, b, h, 1),
            dv = head_of(dqkv_, b, h, 2);
    const auto p = att_.middleRows(a0, L);
    if (sc.dP.rows() != kBlock || sc.dP.cols() != L) sc.dP.resize(kBlock, L);
    dv.setZero();
    dk.setZero();
    // One pass over blocks of query rows [i0, i1) (keys [0, i1)): the block's dPd and dS stay
    // in cache (kBlock x T) between their products. dV and dK add the blocks in row order.
    for (Index i0 = 0; i0 < L; i0 += kBlock) {
      const Index i1 = std::min(L, i0 + kBlock), n = i1 - i0;
      auto ds = sc.dP.topLeftCorner(n, i1);
      detail::gemm(sc.ws, dv.topRows(i1), Pd.block(a0 + i0, 0, n, i1).transpose(),
                   dy.middleRows(i0, n), T(1), true);
      detail::gemm(sc.ws, ds, dy.middleRows(i0, n), v.topRows(i1).transpose(), T(1), false);
      for (Index r = 0; r < n; ++r) {
        const Index i = i0 + r;
        auto dpi = ds.row(r).head(i + 1);
        if (att_dropped_) dpi.array() *= attn_drop_.mask().row(a0 + i).head(i + 1).array();
        const auto pi = p.row(i).head(i + 1);
        const T dot = pi.dot(dpi);
        dpi.array() = scale * pi.array() * (dpi.array() - dot);
        ds.row(r).segment(i + 1, i1 - i - 1).setZero();  // above the diagonal: dS = 0
      }
      detail::gemm(sc.ws, dq.middleRows(i0, n), ds, k.topRows(i1), T(1), false);
      detail::gemm(sc.ws, dk.topRows(i1), ds.transpose(), q.middleRows(i0, n), T(1), true);
    }
  }

  const Mat<T>& forward_impl(Eigen::Ref<const Mat<T>> x, Index B, Index L, const TokenMat* mask) {
    constexpr const char* kWhere = "CausalSelfAttention::forward";
    require(B >= 1, kWhere, "B", B, ">= 1");
    require(L >= 1, kWhere, "T", L, ">= 1");
    check_shape(kWhere, "x", x, B * L, C_);
    if (mask) {
      check_shape(kWhere, "key_mask", *mask, B, L);
      for (Index i = 0; i < mask->size(); ++i)
        if (mask->data()[i] != 0 && mask->data()[i] != 1)
          fail<InvalidArgument>(kWhere, "key_mask entry", mask->data()[i], "0 or 1");
    }
    B_ = B;
    T_ = L;
    const Mat<T>& qkv = c_attn_.forward(x);  // (B*T, 3C)
    if (att_.rows() != B * H_ * L || att_.cols() != L) att_.setZero(B * H_ * L, L);
    Y_.resize(B * L, C_);
    [[maybe_unused]] const int threads = prepare_scratch();
    const Index items = B * H_;
    SYNTHRL_PARALLEL_FOR_IF(threads > 1 && items > 1, threads)
    for (Index bh = 0; bh < items; ++bh)
      scores_item(bh, qkv, mask, scratch_[detail::thread_index()]);
    att_dropped_ = attn_drop_.active();
    const Mat<T>& Pd = att_dropped_ ? attn_drop_.forward_causal(att_) : att_;  // (B*H*T, T)
    SYNTHRL_PARALLEL_FOR_IF(threads > 1 && items > 1, threads)
    for (Index bh = 0; bh < items; ++bh) values_item(bh, qkv, Pd, scratch_[detail::thread_index()]);
    resid_dropped_ = resid_drop_.active();
    const Mat<T>& out = c_proj_.forward_borrowed(Y_);
    return resid_dropped_ ? resid_drop_.forward(out) : out;
  }

  Index C_ = 0, H_ = 1, B_ = 0, T_ = 0;
  bool att_dropped_ = false, resid_dropped_ = false;  // dropout applied in the last forward
  Linear<T> c_attn_, c_proj_;
  Dropout<T> attn_drop_, resid_drop_;
  Mat<T> att_;                    // (B*H*T, T) softmax probabilities (0 above the diagonal)
  Mat<T> Y_;                      // (B*T, C) attention output before c_proj
  Mat<T> dqkv_;                   // (B*T, 3C)
  std::vector<Scratch> scratch_;  // one per loop thread
};

}  // namespace synthrl
