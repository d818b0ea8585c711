// step() and clip_grad_norm() allocate nothing once constructed: counted through a replaced
// global operator new and Eigen's runtime malloc check.
#define EIGEN_RUNTIME_NO_MALLOC
#include <catch2/catch.hpp>

#include "../support/alloc_counter.hpp"
#include "optim_test_util.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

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

  const long start = alloc_counter::count();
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
  CHECK(alloc_counter::count() - start == 0);
  CHECK_FALSE(m.w.isApprox(before));  // the steps did work
}
