#pragma once
// Allocation counting for the no-allocation tests. Include FIRST, in exactly one translation unit
// per executable: it replaces the global operator new and compiles Eigen with
// EIGEN_RUNTIME_NO_MALLOC, with eigen_assert redefined to count failures (instead of vanishing
// under NDEBUG), so a forbidden Eigen allocation shows up in Release builds too.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_news{0};
std::atomic<long> g_eigen_failures{0};
}  // namespace

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                          \
  do {                                           \
    if (!static_cast<bool>(x)) ++g_eigen_failures; \
  } while (false)

// GCC flags malloc/free inside replacement operators as mismatched; they are matched here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_news;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  ++g_news;
  return std::malloc(n ? n : 1);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop


#include "synthrl/core/types.hpp"

namespace {
struct Counted {
  long news = 0, eigen = 0;
};
// Runs `step` with allocation forbidden and returns what it tried to allocate.
template <class F>
Counted counted(F&& step) {
  const long n0 = g_news.load(), e0 = g_eigen_failures.load();
  Eigen::internal::set_is_malloc_allowed(false);
  step();
  Eigen::internal::set_is_malloc_allowed(true);
  return {g_news.load() - n0, g_eigen_failures.load() - e0};
}
}  // namespace
