#pragma once
// Allocation counting for the no-allocation tests. Include FIRST, in exactly one translation unit
// per executable: it replaces the global operator new (tests/support/alloc_counter.hpp) and
// compiles Eigen with EIGEN_RUNTIME_NO_MALLOC, with eigen_assert redefined to count failures
// (instead of vanishing under NDEBUG), so a forbidden Eigen allocation shows up in Release builds.
#include <atomic>

#include "../support/alloc_counter.hpp"

namespace {
std::atomic<long> g_eigen_failures{0};
}  // namespace

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                            \
  do {                                             \
    if (!static_cast<bool>(x)) ++g_eigen_failures; \
  } while (false)

#include "synthrl/core/types.hpp"

namespace {
struct Counted {
  long news = 0, eigen = 0;
};
// Runs `step` with allocation forbidden and returns what it tried to allocate.
template <class F>
Counted counted(F&& step) {
  const long n0 = alloc_counter::count(), e0 = g_eigen_failures.load();
  Eigen::internal::set_is_malloc_allowed(false);
  step();
  Eigen::internal::set_is_malloc_allowed(true);
  return {alloc_counter::count() - n0, g_eigen_failures.load() - e0};
}
}  // namespace
