#pragma once
/// @file nn/detail/gemm_epilogue.hpp
/// Element-wise steps fused into a matrix product's store, applied to each output element
/// once its full sum is known (dst (M, N) row-major):
///   NoEpilogue      y
///   BiasAdd         y = y + b_j                     b (N)     affine layer forward
///   BiasRelu        y = max(y + b_j, 0)            b (N)     ReLU layer forward
///   ReluGate        y = h_ij > 0 ? y : 0            h (M, N)  ReLU backward through output h
///   ReluGateSum     ReluGate, then acc_j += y_ij for rows i < g, in row order (bias gradient)
/// Each has a matrix form (`apply`, used by Eigen's path) and a 16-lane form (`apply16`, used
/// by the AVX-512 kernel and compiled for AVX-512F by attribute, nn/detail/avx512.hpp) with the
/// same arithmetic, so both paths give the same bits.

#include <Eigen/Core>
#include <algorithm>

#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/avx512.hpp"

namespace synthrl::detail {

struct NoEpilogue {
  static constexpr bool kActive = false;
  template <class D>
  void apply(D&) const {}
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  SYNTHRL_AVX512_TARGET __m512 apply16(Index, Index, __m512 v, __mmask16) const { return v; }
#endif
};

template <class T>
struct BiasAdd {
  static constexpr bool kActive = true;
  const T* bias;  // (N)
  template <class D>
  void apply(D& dst) const {
    const Eigen::Map<const Eigen::Matrix<T, 1, Eigen::Dynamic>> b(bias, dst.cols());
    dst.rowwise() += b;
  }
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  SYNTHRL_AVX512_TARGET __m512 apply16(Index, Index j, __m512 v, __mmask16 m) const {
    return _mm512_add_ps(v, _mm512_maskz_loadu_ps(m, bias + j));
  }
#endif
};

template <class T>
struct BiasRelu {
  static constexpr bool kActive = true;
  const T* bias;  // (N)
  template <class D>
  void apply(D& dst) const {
    const Eigen::Map<const Eigen::Array<T, 1, Eigen::Dynamic>> b(bias, dst.cols());
    dst.array() = (dst.array().rowwise() + b).cwiseMax(T(0));
  }
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  // max(0, x) returns x when x is NaN, as Eigen's cwiseMax does.
  SYNTHRL_AVX512_TARGET __m512 apply16(Index, Index j, __m512 v, __mmask16 m) const {
    return _mm512_max_ps(_mm512_setzero_ps(), _mm512_add_ps(v, _mm512_maskz_loadu_ps(m, bias + j)));
  }
#endif
};

template <class T>
struct ReluGate {
  static constexpr bool kActive = true;
  const T* h;  // (M, N) with row stride ldh
  Index ldh;
  template <class D>
  void apply(D& dst) const {
    const Eigen::Map<const Mat<T>, 0, Eigen::OuterStride<>> hm(h, dst.rows(), dst.cols(),
                                                               Eigen::OuterStride<>(ldh));
    dst = (hm.array() > T(0)).select(dst.array(), T(0));
  }
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  SYNTHRL_AVX512_TARGET __m512 apply16(Index i, Index j, __m512 v, __mmask16 m) const {
    const __m512 hv = _mm512_maskz_loadu_ps(m, h + i * ldh + j);
    return _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(hv, _mm512_setzero_ps(), _CMP_GT_OQ), v);
  }
#endif
};

template <class T>
struct ReluGateSum {
  static constexpr bool kActive = true;
  ReluGate<T> gate;
  T* acc;   // (N) accumulated into
  Index g;  // rows [0, g) are summed
  template <class D>
  void apply(D& dst) const {
    gate.apply(dst);
    Eigen::Map<Eigen::Matrix<T, 1, Eigen::Dynamic>> a(acc, dst.cols());
    for (Index r = 0; r < std::min<Index>(g, dst.rows()); ++r) a += dst.row(r);
  }
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  // The kernel stores each column's rows in increasing order, so the sum runs in row order.
  SYNTHRL_AVX512_TARGET __m512 apply16(Index i, Index j, __m512 v, __mmask16 m) const {
    v = gate.apply16(i, j, v, m);
    if (i < g)
      _mm512_mask_storeu_ps(acc + j, m, _mm512_add_ps(_mm512_maskz_loadu_ps(m, acc + j), v));
    return v;
  }
#endif
};

}  // namespace synthrl::detail
