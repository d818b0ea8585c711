#pragma once
// Counting global operator new for allocation tests and benchmarks. Include in exactly ONE
// translation unit per program: it replaces every non-aligned form of the global operator
// new/delete (so no block crosses between this malloc/free and a sanitizer's allocator).
//   alloc_counter::count()  -> operator new calls so far in this program
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace alloc_counter {
inline std::atomic<long> g_count{0};
/// operator new calls (every form) so far.
inline long count() { return g_count.load(std::memory_order_relaxed); }
inline void* allocate(std::size_t n) noexcept {
  g_count.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
}  // namespace alloc_counter

// GCC 12 flags free() of a block from the replaced operator new once both are inlined
// (-Wmismatched-new-delete); they are a matching pair by construction.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (void* p = alloc_counter::allocate(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = alloc_counter::allocate(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return alloc_counter::allocate(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return alloc_counter::allocate(n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop
