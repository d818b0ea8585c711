#pragma once
/// @file nn/detail/gemm.hpp
/// Matrix products that never allocate once warm:  dst = alpha * op(A) op(B)  or  dst += ...
///
/// float products on AVX-512 CPUs run synthrl's own kernel (sgemm_avx512.hpp: 1.1-1.3x Eigen's
/// speed at the layer shapes used here); other scalars and CPUs, and calls with several OpenMP
/// threads (whose float results then differ from one thread's in rounding), run Eigen's kernel
/// as follows. The kernel is chosen at run time from the CPU, never by `#ifdef __AVX512F__`, so
/// gemm() and GemmWorkspace are the same in every translation unit whatever its flags (one
/// definition; nn/detail/avx512.hpp). Either way an optional epilogue (gemm_epilogue.hpp) finishes
/// each element. Eigen's `dst.noalias() = A * B` builds its GEMM packing buffers on every call: on
/// the stack when they fit EIGEN_STACK_ALLOCATION_LIMIT (128 KB), on the heap otherwise, which
/// happens for every layer wider than ~128 at batch 256. `GemmWorkspace` owns those buffers (they
/// only grow) and `gemm()` runs Eigen's own kernel (general_matrix_matrix_product + the OpenMP
/// parallelizer) with them, so results are those of Eigen's product, bit for bit.
/// With OpenMP and several threads Eigen still gives each thread its own right-hand-side panel
/// (heap when above the stack limit); the single-threaded path allocates nothing.
///
/// Operands: row-major dense matrices, Maps/Blocks/Refs with unit inner stride, or their
/// .transpose(); no scalar multiples or other expressions.

#include <Eigen/Core>
#include <algorithm>
#include <concepts>
#include <type_traits>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/detail/avx512.hpp"
#include "synthrl/nn/detail/gemm_epilogue.hpp"
#include "synthrl/nn/detail/parallel.hpp"
#include "synthrl/nn/detail/sgemm_avx512.hpp"

namespace synthrl::detail {

/// Grow-only packing buffers, usable as Eigen's level-3 blocking object.
template <std::floating_point T>
class GemmWorkspace : public Eigen::internal::level3_blocking<T, T> {
  using Base = Eigen::internal::level3_blocking<T, T>;

 public:
  /// Blocking sizes for a product with a row-major (rows, cols) destination and inner size
  /// `depth` (Eigen's gemm_blocking_space<RowMajor> with L3 blocking).
  void configure(Index rows, Index cols, Index depth, Index threads) {
    this->m_mc = cols;  // row-major destination: Eigen computes the transposed product
    this->m_nc = rows;
    this->m_kc = depth;
    Eigen::internal::computeProductBlockingSizes<T, T, 1>(this->m_kc, this->m_mc, this->m_nc,
                                                          threads);
    size_a_ = this->m_mc * this->m_kc;
    size_b_ = this->m_kc * this->m_nc;
    this->m_blockA = nullptr;
    this->m_blockB = nullptr;
  }
  /// Called by Eigen's parallelizer (same rule as gemm_blocking_space::initParallel).
  void initParallel(Index rows, Index cols, Index depth, Index threads) {
    this->m_mc = cols;
    this->m_nc = rows;
    this->m_kc = depth;
    Index m = this->m_mc;
    Eigen::internal::computeProductBlockingSizes<T, T, 1>(this->m_kc, m, this->m_nc, threads);
    size_a_ = this->m_mc * this->m_kc;
    size_b_ = this->m_kc * this->m_nc;
    this->m_blockA = nullptr;
    this->m_blockB = nullptr;
  }
  void allocateA() {
    if (a_.size() < size_a_) a_.resize(size_a_);
    this->m_blockA = a_.data();
  }
  void allocateB() {
    if (b_.size() < size_b_) b_.resize(size_b_);
    this->m_blockB = b_.data();
  }
  void allocateAll() {
    allocateA();
    allocateB();
  }
  /// Bytes currently held.
  Index capacity_bytes() const {
    return (a_.size() + b_.size()) * Index(sizeof(T)) +
           (own_.a.size() + own_.b.size() + own_.edge.size()) * Index(sizeof(float));
  }
  /// Buffers of the AVX-512 float kernel (empty unless it runs).
  sgemm::Buffers& own() { return own_; }

 private:
  sgemm::Buffers own_;
  Index size_a_ = 0, size_b_ = 0;
  Vec<T> a_, b_;  // aligned packing buffers (grow only)
};

/// dst = epi(alpha * lhs * rhs) (accumulate = false) or dst = epi(dst + alpha * lhs * rhs)
/// (accumulate = true); epi from gemm_epilogue.hpp. dst must already have shape
/// (lhs.rows(), rhs.cols()).
template <class Dst, class Lhs, class Rhs, class T = typename Dst::Scalar, class Epi = NoEpilogue>
void gemm(GemmWorkspace<T>& ws, Dst&& dst, const Lhs& a_lhs, const Rhs& a_rhs, T alpha,
          bool accumulate, const Epi& epi = {}) {
  namespace in = Eigen::internal;
  using D = std::remove_reference_t<Dst>;
  using LhsTraits = in::blas_traits<Lhs>;
  using RhsTraits = in::blas_traits<Rhs>;
  static_assert(LhsTraits::HasUsableDirectAccess && RhsTraits::HasUsableDirectAccess,
                "gemm: operands must be plain matrices, maps or their transposes");
  static_assert(bool(D::Flags & Eigen::RowMajorBit) || D::ColsAtCompileTime == 1,
                "gemm: destination must be row-major");
  // Matrices are referenced, Transpose/Map views held by value (as in Eigen's own product).
  using LhsRef =
      typename in::add_const_on_value_type<typename LhsTraits::DirectLinearAccessType>::type;
  using RhsRef =
      typename in::add_const_on_value_type<typename RhsTraits::DirectLinearAccessType>::type;
  using LhsX = typename in::remove_all<typename LhsTraits::DirectLinearAccessType>::type;
  using RhsX = typename in::remove_all<typename RhsTraits::DirectLinearAccessType>::type;
  if (dst.rows() != a_lhs.rows() || dst.cols() != a_rhs.cols() || a_lhs.cols() != a_rhs.rows())
    fail<LogicError>("detail::gemm", "shapes dst, lhs, rhs",
                     shape_str(dst.rows(), dst.cols()) + ", " +
                         shape_str(a_lhs.rows(), a_lhs.cols()) + ", " +
                         shape_str(a_rhs.rows(), a_rhs.cols()),
                     "dst (m, n) = lhs (m, k) rhs (k, n)");
  if (dst.rows() == 0 || dst.cols() == 0 || a_lhs.cols() == 0) {
    if (!accumulate) dst.setZero();
    epi.apply(dst);
    return;
  }
  if (a_rhs.rows() + dst.rows() + dst.cols() < EIGEN_GEMM_TO_COEFFBASED_THRESHOLD ||
      dst.rows() == 1 || dst.cols() == 1) {
    if (!accumulate) dst.setZero();
    dst.noalias() += alpha * a_lhs.lazyProduct(a_rhs);  // tiny or matrix-vector: no packing
    epi.apply(dst);
    return;
  }
#if defined(SYNTHRL_HAVE_AVX512_KERNEL)
  if constexpr (std::is_same_v<T, float>) {
    if (loop_threads() == 1 && cpu_has_avx512f()) {
      const auto view = [](const auto& x) {
        using X = std::remove_cvref_t<decltype(x)>;
        eigen_assert(x.innerStride() == 1);
        if constexpr (bool(X::Flags & Eigen::RowMajorBit))
          return sgemm::View{x.data(), x.outerStride(), 1};
        else
          return sgemm::View{x.data(), 1, x.outerStride()};
      };
      sgemm::gemm(ws.own(), dst.data(), dst.outerStride(), dst.rows(), dst.cols(), a_lhs.cols(),
                  view(a_lhs), view(a_rhs), alpha, accumulate, epi);
      return;
    }
  }
#endif
  if (!accumulate) dst.setZero();
  LhsRef lhs = LhsTraits::extract(a_lhs);
  RhsRef rhs = RhsTraits::extract(a_rhs);
  using Kernel = in::general_matrix_matrix_product<
      Index, T, (LhsX::Flags & Eigen::RowMajorBit) ? Eigen::RowMajor : Eigen::ColMajor, false, T,
      (RhsX::Flags & Eigen::RowMajorBit) ? Eigen::RowMajor : Eigen::ColMajor, false,
      Eigen::RowMajor, D::InnerStrideAtCompileTime>;
  using Functor = in::gemm_functor<T, Index, Kernel, LhsX, RhsX, D, GemmWorkspace<T>>;
  ws.configure(dst.rows(), dst.cols(), lhs.cols(), 1);
  ws.allocateAll();
  in::parallelize_gemm<true>(Functor(lhs, rhs, dst, alpha, ws), a_lhs.rows(), a_rhs.cols(),
                             a_lhs.cols(), true);
  epi.apply(dst);
}

}  // namespace synthrl::detail
