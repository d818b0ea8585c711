// step() and clip_grad_norm() allocate nothing once constructed: counted through a replaced
// global operator new and Eigen's runtime malloc check.
#define EIGEN_RUNTIME_NO_MALLOC
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "optim_test_util.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

namespace {
std::atomic<long> g_allocs{0};
}

namespace {
void* counted_alloc(std::size_t n) noexcept {
  ++g_allocs;
  return std::malloc(n == 0 ? 1 : n);
}
}  // namespace

// Every non-aligned form is replaced, so no block crosses between our malloc/free and the
// sanitizer's allocator.
void* operator new(std::size_t n) {
  if (void* p = counted_alloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (void* p = counted_alloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace synthrl;

TEST_CASE("Adam/AdamW: step, schedules and clipping allocate nothing", "[optim]") {
  optim_test::TinyModule<float> m;
  auto ps = collect_params<float>(m);
  optim_test::set_init(ps);
  std::vector<ParamRef<float>> list = {ps[0], ps[1], ps[2], ps[2]};
  Adam<float> adam(list, AdamConfig{1e-2, 0.9, 0.999, 1e-8, 0.1});
  AdamW<float> tw(list, AdamWConfig{1e-2});
  AdamW<float> hf(list, AdamWConfig{1e-2, 0.9, 0.999, 1e-6, 0.01, AdamWVariant::HuggingFace});
  const LrSchedule sched = LrSchedule::linear_warmup_decay(3, 10).stepped_per_update(2);
  optim_test::set_grads(ps, 0);
  adam.step();  // warm-up
  const Mat<float> before = m.w;

  const long start = g_allocs.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 1; k < 4; ++k) {
    optim_test::set_grads(ps, k);
    clip_grad_norm(list, 0.5);
    apply_schedule(tw, sched, 1e-2, k);
    adam.step();
    tw.step();
    hf.step();
    tw.zero_grad();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(g_allocs.load() - start == 0);
  CHECK_FALSE(m.w.isApprox(before));  // the steps did work
}
