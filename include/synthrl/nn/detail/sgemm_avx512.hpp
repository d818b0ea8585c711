#pragma once
/// @file nn/detail/sgemm_avx512.hpp
/// Single-precision GEMM for AVX-512 CPUs:  C (M, N) = epi(alpha A B)  or  epi(C + alpha A B)
/// (epi: an element-wise step of gemm_epilogue.hpp applied in the store), C row-major; A (M, K)
/// and B (K, N) any unit-stride layout (row- or column-major views).
///
/// Blocking (BLIS style) around a 12 x 32 register tile held in 24 zmm accumulators:
///   for each K block of kKc (pc):  for each N block of kNc (jc):
///     pack B[pc, jc] into 32-column panels (k-major, zero-padded on the right)
///     for each M block of kMc rows (ic), each 12-row tile and each 32-column B panel:
///       tile = sum_k A[tile rows, k] B[k, panel]
///     row-major A: tiles outer, panels inner (the 12 rows of A stay in L1, the B block in L2, and
///       C is stored row group by row group, left to right: a sequential store stream, which
///       matters when K is small and C large, e.g. 1.3-1.6x on 3840 x 128 x 512 with C not cached);
///     column-major A: panels outer, tiles inner (the B panel stays in L1, packed A from L2).
/// Each C element adds its products in increasing k inside a K block and adds the blocks in
/// order, so results do not depend on M or N, nor on how callers split rows between threads.
/// A row-major A is read where it lies (12 row pointers; the first panel's tile prefetches its
/// rows a few lines ahead, the second panel's the next 12 rows, so a group's rows are on their
/// way while the previous group computes: 1.05-1.1x when A is not cached; the tile at a block's
/// bottom edge is copied once into a zero-padded panel); a column-major A is packed
/// per M block into 12-row panels (k-major, 16 floats per k), as B is. The epilogue runs once per
/// element, in the last K block, and visits each column's rows in increasing order.
/// The kernel alone (cache-resident tiles) runs at 87-90% of the FMA peak; whole products at
/// the layer shapes 60-75% (Eigen's: 50-65%).

/// Every function is compiled for AVX-512F by attribute and called only on CPUs that have it
/// (nn/detail/avx512.hpp says why: no definition depends on the translation unit's flags).

#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>

#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/avx512.hpp"
#include "synthrl/nn/detail/gemm_epilogue.hpp"

namespace synthrl::detail::sgemm {

inline constexpr Index kMr = 12, kNr = 32, kKc = 256, kNc = 512, kMc = 480;
inline constexpr Index kPa = 16;  // floats per k in a packed A panel (12 used)

/// Element (i, j) of a matrix at p[i * rs + j * cs]; rs == 1 or cs == 1.
struct View {
  const float* p;
  Index rs, cs;
};

/// Float scratch aligned to 64 bytes (the kernel's aligned loads), whatever alignment Eigen has
/// in the translation unit (16 bytes without AVX flags). resize() does not keep the contents.
class AlignedFloats {
 public:
  AlignedFloats() = default;
  AlignedFloats(const AlignedFloats& o) { *this = o; }
  AlignedFloats& operator=(const AlignedFloats& o) {
    if (this != &o) {
      resize(o.n_);
      std::copy(o.data(), o.data() + o.n_, data());
    }
    return *this;
  }
  Index size() const { return n_; }
  float* data() { return p_.get(); }
  const float* data() const { return p_.get(); }
  void resize(Index n) {
    if (n == n_) return;
    p_.reset(n > 0 ? static_cast<float*>(::operator new (
                         static_cast<std::size_t>(n) * sizeof(float), std::align_val_t{kAlign}))
                   : nullptr);
    n_ = n;
  }

 private:
  static constexpr std::size_t kAlign = 64;
  struct Free {
    void operator()(float* p) const { ::operator delete (p, std::align_val_t{kAlign}); }
  };
  std::unique_ptr<float[], Free> p_;
  Index n_ = 0;
};

/// Grow-only packing buffers.
struct Buffers {
  AlignedFloats b;     // (kc, nc) as 32-column panels
  AlignedFloats a;     // (mc, kc) of a column-major A as 12-row panels (16 floats per k)
  AlignedFloats edge;  // (kKc, kMr) bottom-edge tile of a row-major A
  AlignedFloats ct;    // (N, M) transposed C of a narrow product
  void reserve(Index kc, Index nc, Index mc) {
    const Index nb = kc * ((nc + kNr - 1) / kNr) * kNr, na = kc * ((mc + kMr - 1) / kMr) * kPa;
    if (b.size() < nb) b.resize(nb);
    if (a.size() < na) a.resize(na);
    if (edge.size() < kKc * kMr) edge.resize(kKc * kMr);
  }
};

#if defined(SYNTHRL_HAVE_AVX512_KERNEL)

/// First w lanes of a 16-lane mask (w clamped to [0, 16]).
SYNTHRL_AVX512_TARGET inline __mmask16 lanes(Index w) {
  return w >= 16 ? __mmask16(0xFFFF) : (w <= 0 ? __mmask16(0) : __mmask16((1u << w) - 1u));
}

/// Lanes of 64-bit pairs: the even (lo) or odd (hi) pairs of a and b interleaved.
SYNTHRL_AVX512_TARGET inline __m512 unpack_lo64(__m512 a, __m512 b) {
  return _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(a), _mm512_castps_pd(b)));
}
SYNTHRL_AVX512_TARGET inline __m512 unpack_hi64(__m512 a, __m512 b) {
  return _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(a), _mm512_castps_pd(b)));
}

/// In-register transpose of a 16 x 16 block: r[i] lane j <- r[j] lane i.
SYNTHRL_AVX512_TARGET inline void transpose16(__m512 r[16]) {
  __m512 t[16];
  for (int i = 0; i < 16; i += 2) {  // 2 x 2 blocks of floats
    t[i] = _mm512_unpacklo_ps(r[i], r[i + 1]);
    t[i + 1] = _mm512_unpackhi_ps(r[i], r[i + 1]);
  }
  for (int i = 0; i < 16; i += 4) {  // 4 x 4 blocks
    r[i] = unpack_lo64(t[i], t[i + 2]);
    r[i + 1] = unpack_hi64(t[i], t[i + 2]);
    r[i + 2] = unpack_lo64(t[i + 1], t[i + 3]);
    r[i + 3] = unpack_hi64(t[i + 1], t[i + 3]);
  }
  for (int h = 0; h < 16; h += 8)  // 128-bit lanes, then 256-bit halves
    for (int i = 0; i < 4; ++i) {
      t[h + i] = _mm512_shuffle_f32x4(r[h + i], r[h + i + 4], 0x88);
      t[h + i + 4] = _mm512_shuffle_f32x4(r[h + i], r[h + i + 4], 0xdd);
    }
  for (int i = 0; i < 8; ++i) {
    r[i] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0x88);
    r[i + 8] = _mm512_shuffle_f32x4(t[i], t[i + 8], 0xdd);
  }
}

/// B rows [k0, k0 + kc), columns [j0, j0 + nc) -> panels: panel q, row k at dst + (q kc + k) 32.
/// Rows of B contiguous: two 16-float loads per k. Columns contiguous (B = X^T): 16 columns x
/// 16 k are loaded along the columns and transposed in registers.
SYNTHRL_AVX512_TARGET inline void pack_b(const View& B, Index k0, Index kc, Index j0, Index nc,
                                         float* dst) {
  for (Index q = 0; q * kNr < nc; ++q) {
    const Index jj = j0 + q * kNr, w = std::min(kNr, nc - q * kNr);
    float* d = dst + q * kc * kNr;
    if (B.cs == 1) {
      const __mmask16 m0 = lanes(w), m1 = lanes(w - 16);
      for (Index k = 0; k < kc; ++k) {
        const float* s = B.p + (k0 + k) * B.rs + jj;
        _mm512_store_ps(d + k * kNr, _mm512_maskz_loadu_ps(m0, s));
        _mm512_store_ps(d + k * kNr + 16, _mm512_maskz_loadu_ps(m1, s + 16));
      }
      continue;
    }
    for (Index h = 0; h < 2; ++h) {  // columns [16 h, 16 h + 16) of the panel
      const Index wh = std::clamp<Index>(w - 16 * h, 0, 16);
      for (Index k = 0; k < kc; k += 16) {
        const Index kk = std::min<Index>(16, kc - k);
        const __mmask16 mk = lanes(kk);
        __m512 r[16];
        for (Index j = 0; j < 16; ++j)
          r[j] = j < wh ? _mm512_maskz_loadu_ps(mk, B.p + (jj + 16 * h + j) * B.cs + k0 + k)
                        : _mm512_setzero_ps();
        transpose16(r);
        for (Index i = 0; i < kk; ++i) _mm512_store_ps(d + (k + i) * kNr + 16 * h, r[i]);
      }
    }
  }
}

/// Column-major A rows [i0, i0 + mc), K [k0, k0 + kc) -> 12-row panels padded to 16 floats
/// per k (one aligned 64-byte store each): panel t, k at dst + (t kc + k) 16; rows past mc are 0.
/// Four panels per pass over k: each k's 48 floats (3 cache lines, prefetched 8 k ahead) are
/// read once, while only four store streams are open (all panels of one k at once would collide
/// in the L1 sets). 1.1-1.2x on weight-gradient products dy^T x (dy 3840 x 512 not in L2).
SYNTHRL_AVX512_TARGET inline void pack_a(const View& A, Index i0, Index mc, Index k0, Index kc,
                                         float* dst) {
  constexpr Index kGroup = 4;  // panels per pass: 48 floats = 3 cache lines of each k
  const Index panels = (mc + kMr - 1) / kMr;
  for (Index t0 = 0; t0 < panels; t0 += kGroup) {
    const Index g = std::min(kGroup, panels - t0);
    __mmask16 m[kGroup];
    for (Index u = 0; u < g; ++u) m[u] = lanes(std::min(kMr, mc - (t0 + u) * kMr));
    const float* s = A.p + k0 * A.cs + i0 + t0 * kMr;
    float* d = dst + t0 * kc * kPa;
    for (Index k = 0; k < kc; ++k) {
      const float* sk = s + k * A.cs;
      const char* ahead = reinterpret_cast<const char*>(sk + 8 * A.cs);
      _mm_prefetch(ahead, _MM_HINT_T0);
      _mm_prefetch(ahead + 64, _MM_HINT_T0);
      _mm_prefetch(ahead + 128, _MM_HINT_T0);
      for (Index u = 0; u < g; ++u)
        _mm512_store_ps(d + (u * kc + k) * kPa, _mm512_maskz_loadu_ps(m[u], sk + u * kMr));
    }
  }
}

/// acc (12 x 32) = sum_k A(r, k) Bp(k, :) over k < kc. Row-major A: A(r, k) at a[r lda + k];
/// column-major A: A(r, k) at a[k lda + r]; all 12 rows must be readable. Row-major A also
/// prefetches, every 16 k, the lines at pf[r lda + k] of 12 rows (pf = nullptr: none).
/// Not inlined: with 24 accumulators, b0, b1 and the broadcast in flight the loop needs 27 of
/// the 32 zmm registers, and inlined into a caller whose epilogue keeps vectors live, GCC
/// spilled b1 to the stack (one extra load per FMA).
template <bool kRowMajorA>
[[gnu::noinline]] SYNTHRL_AVX512_TARGET void accumulate(Index kc, const float* a, Index lda,
                                                        const float* bp, const float* pf,
                                                        __m512 (&acc)[kMr][2]) {
  __m512 s[kMr][2];
#pragma GCC unroll 12
  for (int r = 0; r < kMr; ++r) s[r][0] = s[r][1] = _mm512_setzero_ps();
  if constexpr (kRowMajorA) {
    // Row 3t + u at base[t] + u lda (u = 0, 1, 2): four pointers and two offsets.
    const Index l1 = lda, l2 = 2 * lda;
    const float* base[4];
#pragma GCC unroll 4
    for (int t = 0; t < 4; ++t) base[t] = a + 3 * t * lda;
    for (Index k = 0; k < kc; ++k) {
      if (pf != nullptr && (k & 15) == 0) {
#pragma GCC unroll 12
        for (int r = 0; r < kMr; ++r)
          _mm_prefetch(reinterpret_cast<const char*>(pf + r * lda + k), _MM_HINT_T0);
      }
      const __m512 b0 = _mm512_load_ps(bp + k * kNr), b1 = _mm512_load_ps(bp + k * kNr + 16);
#pragma GCC unroll 12
      for (int r = 0; r < kMr; ++r) {
        const Index o = r % 3 == 0 ? 0 : (r % 3 == 1 ? l1 : l2);
        const __m512 av = _mm512_set1_ps(base[r / 3][k + o]);
        s[r][0] = _mm512_fmadd_ps(av, b0, s[r][0]);
        s[r][1] = _mm512_fmadd_ps(av, b1, s[r][1]);
      }
    }
  } else {
    for (Index k = 0; k < kc; ++k) {
      const __m512 b0 = _mm512_load_ps(bp + k * kNr), b1 = _mm512_load_ps(bp + k * kNr + 16);
      const float* ak = a + k * lda;
#pragma GCC unroll 12
      for (int r = 0; r < kMr; ++r) {
        const __m512 av = _mm512_set1_ps(ak[r]);
        s[r][0] = _mm512_fmadd_ps(av, b0, s[r][0]);
        s[r][1] = _mm512_fmadd_ps(av, b1, s[r][1]);
      }
    }
  }
#pragma GCC unroll 12
  for (int r = 0; r < kMr; ++r) {
    acc[r][0] = s[r][0];
    acc[r][1] = s[r][1];
  }
}

/// One tile: rows [0, mr) of C (ldc) get alpha * sum_k A(r, k) Bp(k, :) (masked to m0|m1
/// columns; the sum as in accumulate()), added to C when `add`, then epi in the last K block.
template <bool kRowMajorA, class Epi>
SYNTHRL_AVX512_TARGET inline void tile(Index kc, const float* a, Index lda, const float* bp,
                                       float* c, Index ldc, Index mr, __mmask16 m0, __mmask16 m1,
                                       float alpha, bool add, const Epi& epi, Index row0,
                                       Index col0, bool last, const float* pf = nullptr) {
  __m512 acc[kMr][2];
  accumulate<kRowMajorA>(kc, a, lda, bp, pf, acc);
  const __m512 va = _mm512_set1_ps(alpha);
#pragma GCC unroll 12
  for (int r = 0; r < kMr; ++r) {
    if (r >= mr) break;
    float* cr = c + r * ldc;
    __m512 v0 = acc[r][0], v1 = acc[r][1];
    if (alpha != 1.0f) {
      v0 = _mm512_mul_ps(va, v0);
      v1 = _mm512_mul_ps(va, v1);
    }
    if (add) {
      v0 = _mm512_add_ps(_mm512_maskz_loadu_ps(m0, cr), v0);
      v1 = _mm512_add_ps(_mm512_maskz_loadu_ps(m1, cr + 16), v1);
    }
    if (Epi::kActive && last) {
      v0 = epi.apply16(row0 + r, col0, v0, m0);
      v1 = epi.apply16(row0 + r, col0 + 16, v1, m1);
    }
    _mm512_mask_storeu_ps(cr, m0, v0);
    _mm512_mask_storeu_ps(cr + 16, m1, v1);
  }
}

/// Whether a C of N < kNr columns is better computed as its transpose C^T = B^T A^T: its N
/// rows fill ceil(N / 12) 12-row tiles instead of wasting 32 - N lanes of every panel, and the
/// FMAs saved (M K (32 - 12 ceil(N / 12)) / 32) outweigh the two transposing passes (2 M N).
inline bool narrow_transposed(Index M, Index N, Index K) {
  const Index rows = (N + kMr - 1) / kMr * kMr;
  return N < kNr && M > N && K * (kNr - rows) > 2 * kNr * N;
}

template <class Epi>
SYNTHRL_AVX512_TARGET void gemm(Buffers& buf, float* C, Index ldc, Index M, Index N, Index K,
                                const View& A, const View& B, float alpha, bool accumulate,
                                const Epi& epi);

/// C (M, N) = alpha A B (+ C) through its transpose in buf.ct: the same products in the same k
/// order, so the same bits as the direct product.
SYNTHRL_AVX512_TARGET inline void gemm_transposed(Buffers& buf, float* C, Index ldc, Index M,
                                                  Index N, Index K, const View& A, const View& B,
                                                  float alpha, bool accumulate) {
  if (buf.ct.size() < M * N) buf.ct.resize(M * N);
  float* ct = buf.ct.data();  // (N, M)
  if (accumulate)
    for (Index i = 0; i < M; ++i)
      for (Index j = 0; j < N; ++j) ct[j * M + i] = C[i * ldc + j];
  gemm(buf, ct, M, N, M, K, View{B.p, B.cs, B.rs}, View{A.p, A.cs, A.rs}, alpha, accumulate,
       NoEpilogue{});
  for (Index i = 0; i < M; ++i)
    for (Index j = 0; j < N; ++j) C[i * ldc + j] = ct[j * M + i];
}

/// C (M, N; row stride ldc) = epi(alpha A B (+ C when accumulate)). K >= 1.
template <class Epi>
SYNTHRL_AVX512_TARGET void gemm(Buffers& buf, float* C, Index ldc, Index M, Index N, Index K,
                                const View& A, const View& B, float alpha, bool accumulate,
                                const Epi& epi) {
  if constexpr (!Epi::kActive) {
    if (narrow_transposed(M, N, K)) {
      gemm_transposed(buf, C, ldc, M, N, K, A, B, alpha, accumulate);
      return;
    }
  }
  const bool row_a = A.cs == 1;
  const Index lda = row_a ? A.rs : A.cs;
  for (Index pc = 0; pc < K; pc += kKc) {
    const Index kc = std::min(kKc, K - pc);
    const bool add = accumulate || pc > 0, last = pc + kc == K;
    for (Index jc = 0; jc < N; jc += kNc) {
      const Index nc = std::min(kNc, N - jc);
      buf.reserve(kc, nc, std::min(kMc, M));
      pack_b(B, pc, kc, jc, nc, buf.b.data());
      for (Index ic = 0; ic < M; ic += kMc) {
        const Index mc = std::min(kMc, M - ic);
        const Index full = mc / kMr * kMr;  // rows of whole tiles
        if (!row_a) {
          pack_a(A, ic, mc, pc, kc, buf.a.data());
        } else if (full < mc) {  // bottom edge of a row-major A: zero-padded copy, once per block
          float* ap = buf.edge.data();
          for (Index k = 0; k < kc; ++k)
            for (Index r = 0; r < kMr; ++r)
              ap[k * kMr + r] = full + r < mc ? A.p[(ic + full + r) * lda + pc + k] : 0.0f;
        }
        // Tile (i, q): rows [i, i + 12) of the block, columns of B panel q.
        const auto run = [&](Index i, Index q) SYNTHRL_AVX512_TARGET {
          const Index w = std::min(kNr, nc - q * kNr), mr = std::min(kMr, ic + mc - i);
          const __mmask16 m0 = lanes(w), m1 = lanes(w - 16);
          const float* bp = buf.b.data() + q * kc * kNr;
          float* c = C + i * ldc + jc + q * kNr;
          if (!row_a)  // packed panel
            tile<false>(kc, buf.a.data() + (i - ic) / kMr * kc * kPa, kPa, bp, c, ldc, mr, m0, m1,
                        alpha, add, epi, i, jc + q * kNr, last);
          else if (mr == kMr)  // prefetch: own next lines (first panel), next rows (second)
            tile<true>(kc, A.p + i * lda + pc, lda, bp, c, ldc, mr, m0, m1, alpha, add, epi, i,
                       jc + q * kNr, last,
                       q == 0 ? A.p + i * lda + pc + 32
                              : (q == 1 && i + kMr < M ? A.p + (i + kMr) * lda + pc : nullptr));
          else  // bottom edge, copied above
            tile<false>(kc, buf.edge.data(), kMr, bp, c, ldc, mr, m0, m1, alpha, add, epi, i,
                        jc + q * kNr, last);
        };
        if (row_a) {  // row groups outer: the 12 rows stay in L1, C is stored left to right
          for (Index i = ic; i < ic + mc; i += kMr)
            for (Index q = 0; q * kNr < nc; ++q) run(i, q);
        } else {  // panels outer: the B panel stays in L1, the packed A panels stream from L2
          for (Index q = 0; q * kNr < nc; ++q)
            for (Index i = ic; i < ic + mc; i += kMr) run(i, q);
        }
      }
    }
  }
}

#endif  // SYNTHRL_HAVE_AVX512_KERNEL

}  // namespace synthrl::detail::sgemm
