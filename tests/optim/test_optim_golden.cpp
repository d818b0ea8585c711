// Golden trajectories from tools/gen_optim_golden.py (torch 1.13 Adam/AdamW, transformers-style
// AdamW in numpy, LambdaLR schedules, clip_grad_norm_).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "optim_test_util.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

using namespace synthrl;
using optim_test::Golden;

namespace {

const char* const kCases[] = {"adam",
                              "adam_l2_cosine",
                              "adamw_torch",
                              "adamw_torch_mask_clip",
                              "adamw_hf_linear",
                              "adamw_hf_accelerate",
                              "adamw_dt_repeat",
                              "adam_repeat_interleaved",
                              "adamw_hf_repeat"};

LrSchedule make_schedule(const Golden& g) {
  LrSchedule s = LrSchedule::constant();
  const auto arg = [&](std::size_t i) { return static_cast<std::int64_t>(g.sched_args.at(i)); };
  if (g.sched_kind == "warmup_constant")
    s = LrSchedule::warmup_constant(arg(0));
  else if (g.sched_kind == "linear_warmup_decay")
    s = LrSchedule::linear_warmup_decay(arg(0), arg(1));
  else if (g.sched_kind == "cosine_warmup")
    s = LrSchedule::cosine_warmup(arg(0), arg(1), g.sched_args.at(2));
  else
    REQUIRE(g.sched_kind == "constant");
  return s.stepped_per_update(g.per_update);
}

// Relative error with the denominator floored at 0.1, the scale of these parameters (they
// start in [-0.6, 0.6]): a 1-ulp difference on an entry crossing zero is not a 1e-6 mismatch.
double rel_err(double got, double want) {
  return std::abs(got - want) / std::max(std::abs(want), 0.1);
}

// Runs one golden case in T; returns the worst relative parameter error.
template <class T>
double run_case(const Golden& g) {
  optim_test::TinyModule<T> mod;
  std::vector<ParamRef<T>> unique = collect_params<T>(mod);
  REQUIRE(unique.size() == g.params.size());
  for (std::size_t q = 0; q < unique.size(); ++q) {
    REQUIRE(unique[q].name == g.params[q].name);
    REQUIRE(unique[q].rows == g.params[q].rows);
    REQUIRE(unique[q].cols == g.params[q].cols);
    REQUIRE(static_cast<std::size_t>(unique[q].size()) == g.params[q].init.size());
    for (Index j = 0; j < unique[q].size(); ++j)
      unique[q].value[j] = static_cast<T>(g.params[q].init[static_cast<std::size_t>(j)]);
  }
  std::vector<ParamRef<T>> list;
  for (std::size_t q : g.order) list.push_back(unique.at(q));
  DecayFilter filter;
  if (g.decay == "weights")
    filter = [](std::string_view n) {
      return n.size() >= 7 && n.substr(n.size() - 7) == ".weight";
    };
  else
    REQUIRE(g.decay == "all");

  const LrSchedule sched = make_schedule(g);
  auto run = [&](auto& opt) {
    double worst = 0.0;
    for (int k = 0; k < g.steps; ++k) {
      apply_schedule(opt, sched, g.lr, k);
      CHECK(opt.lr() ==
            Approx(g.lrs.at(static_cast<std::size_t>(k))).epsilon(1e-15).margin(1e-300));
      optim_test::set_grads(unique, k);
      if (g.has_clip) {
        // The update list (repeats included) must clip like torch on the distinct tensors.
        const T norm = clip_grad_norm(opt.params(), g.clip);
        const double tol = std::is_same_v<T, float> ? 1e-6 : 1e-12;
        CHECK(rel_err(norm, g.norms.at(static_cast<std::size_t>(k))) < tol);
      }
      opt.step();
      for (std::size_t q = 0; q < unique.size(); ++q) {
        const auto& want = g.after.at(static_cast<std::size_t>(k)).at(q);
        REQUIRE(want.size() == static_cast<std::size_t>(unique[q].size()));
        for (Index j = 0; j < unique[q].size(); ++j)
          worst = std::max(worst, rel_err(unique[q].value[j], want[static_cast<std::size_t>(j)]));
      }
    }
    CHECK(opt.steps() == g.steps);
    return worst;
  };
  if (g.optimizer == "adam") {
    Adam<T> opt(list, AdamConfig{g.lr, g.beta1, g.beta2, g.eps, g.wd}, filter);
    return run(opt);
  }
  const AdamWVariant var =
      g.optimizer == "adamw_hf" ? AdamWVariant::HuggingFace : AdamWVariant::Torch;
  REQUIRE((g.optimizer == "adamw_hf" || g.optimizer == "adamw_torch"));
  AdamW<T> opt(list, AdamWConfig{g.lr, g.beta1, g.beta2, g.eps, g.wd, var}, filter);
  return run(opt);
}

std::string golden_path(const std::string& name, const char* dtype) {
  return std::string(SYNTHRL_TEST_DATA_DIR) + "/optim/" + name + "_" + dtype + ".txt";
}

}  // namespace

TEST_CASE("Adam/AdamW: 20-step trajectories match torch 1.13 and transformers in double",
          "[optim][golden]") {
  for (const char* name : kCases) {
    DYNAMIC_SECTION(name) {
      const Golden g = optim_test::read_golden(golden_path(name, "float64"));
      REQUIRE(g.name == name);
      REQUIRE(g.dtype == "float64");
      REQUIRE(g.steps == 20);
      const double worst = run_case<double>(g);
      INFO("worst relative error " << worst);
      CHECK(worst < 1e-12);
    }
  }
}

TEST_CASE("Adam/AdamW: 20-step trajectories match torch 1.13 and transformers in float",
          "[optim][golden]") {
  for (const char* name : kCases) {
    DYNAMIC_SECTION(name) {
      const Golden g = optim_test::read_golden(golden_path(name, "float32"));
      REQUIRE(g.name == name);
      REQUIRE(g.dtype == "float32");
      const double worst = run_case<float>(g);
      INFO("worst relative error " << worst);
      CHECK(worst < 1e-6);
    }
  }
}
