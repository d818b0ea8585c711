#pragma once
/// @file nn/detail/parallel.hpp
/// OpenMP helpers for loops over independent items (sequences x heads). Without OpenMP (the
/// default; link synthrl::openmp to enable it) the loops run serially and nothing here costs.
/// The thread count follows Eigen::nbThreads(), so Eigen::setNbThreads(n) governs both the
/// matrix products and these loops. Each item is computed by one thread with the same
/// operations, so results do not depend on the thread count.

#include <Eigen/Core>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "synthrl/core/types.hpp"

#define SYNTHRL_PRAGMA(x) _Pragma(#x)
#ifdef _OPENMP
/// `for` loop over independent items, parallel when `cond` holds.
#define SYNTHRL_PARALLEL_FOR_IF(cond, threads) \
  SYNTHRL_PRAGMA(omp parallel for schedule(static) if(cond) num_threads(threads))
#else
#define SYNTHRL_PARALLEL_FOR_IF(cond, threads)
#endif

namespace synthrl::detail {

/// Threads the parallel loops may use (1 without OpenMP or inside a parallel region).
inline int loop_threads() {
#ifdef _OPENMP
  return omp_in_parallel() ? 1 : Eigen::nbThreads();
#else
  return 1;
#endif
}

/// Index of the calling thread within the current loop (0 when serial).
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

}  // namespace synthrl::detail
