#pragma once
/// @file optim/schedule.hpp
/// Learning-rate schedules as pure functions of the update index k = 0, 1, 2, ...: the update
/// with index k uses lr_k = base_lr * factor(k). This is how torch's LambdaLR and transformers'
/// schedules index steps: the scheduler is created at k = 0 and stepped once after every
/// optimiser step, so the first update uses factor(0).
///
///   constant              factor(k) = 1
///   warmup_constant(W)    factor(k) = min((k + 1) / W, 1)            LambdaLR of the DT
///   fine-tuning linear_warmup_decay   factor(k) = k / max(1, W)                  for k < W
///     (W, N)                        = max(0, (N - k) / max(1, N - W)) otherwise
///                         (transformers.get_linear_schedule_with_warmup; factor(0) = 0)
///   cosine_warmup         factor(k) = k / max(1, W)                  for k < W
///     (W, N, c = 0.5)               = max(0, (1 + cos(2 pi c p)) / 2), p = (k - W) / max(1, N - W)
///                         (transformers.get_cosine_schedule_with_warmup)
///
/// Multi-process stepping (`stepped_per_update(P)`): accelerate's AcceleratedScheduler advances
/// the wrapped scheduler P = num_processes times per optimiser step (split_batches=False, the
/// default), so update k uses factor(P k). The reference DT pre-training ran on 2 processes with
/// linear_warmup_decay(10000, 80000): `stepped_per_update(2)` reproduces its effective warm-up of
/// 5000 updates and zero learning rate from update 40000 on.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"

namespace synthrl {

/// A learning-rate multiplier schedule; cheap value type, no state.
class LrSchedule {
 public:
  enum class Kind { Constant, WarmupConstant, LinearWarmupDecay, CosineWarmup };

  /// factor(k) = 1.
  static LrSchedule constant() { return LrSchedule(Kind::Constant, 0, 0, 0.0); }

  /// factor(k) = min((k + 1) / warmup, 1) (torch LambdaLR, the DT fine-tuning warm-up).
  static LrSchedule warmup_constant(std::int64_t warmup) {
    require(warmup >= 1, "LrSchedule::warmup_constant", "warmup", warmup, ">= 1");
    return LrSchedule(Kind::WarmupConstant, warmup, 0, 0.0);
  }

  /// Linear rise over `warmup` updates from 0, then linear decay to 0 at `total`
  /// (transformers.get_linear_schedule_with_warmup).
  static LrSchedule linear_warmup_decay(std::int64_t warmup, std::int64_t total) {
    require(warmup >= 0, "LrSchedule::linear_warmup_decay", "warmup", warmup, ">= 0");
    require(total >= warmup, "LrSchedule::linear_warmup_decay", "total", total,
            ">= warmup (" + std::to_string(warmup) + ")");
    return LrSchedule(Kind::LinearWarmupDecay, warmup, total, 0.0);
  }

  /// Linear rise over `warmup` updates, then a cosine with `cycles` periods over the remaining
  /// `total - warmup` updates, clamped at 0 (transformers.get_cosine_schedule_with_warmup).
  static LrSchedule cosine_warmup(std::int64_t warmup, std::int64_t total, double cycles = 0.5) {
    require(warmup >= 0, "LrSchedule::cosine_warmup", "warmup", warmup, ">= 0");
    require(total >= warmup, "LrSchedule::cosine_warmup", "total", total,
            ">= warmup (" + std::to_string(warmup) + ")");
    require(cycles >= 0.0 && std::isfinite(cycles), "LrSchedule::cosine_warmup", "cycles", cycles,
            ">= 0 and finite");
    return LrSchedule(Kind::CosineWarmup, warmup, total, cycles);
  }

  /// The same schedule advanced `n` times per update (accelerate with n processes and
  /// split_batches=False): the returned schedule's factor(k) is this one's factor(n k).
  LrSchedule stepped_per_update(std::int64_t n) const {
    require(n >= 1, "LrSchedule::stepped_per_update", "n", n, ">= 1");
    LrSchedule s = *this;
    s.per_update_ = per_update_ * n;
    return s;
  }

  /// Multiplier of the base learning rate for the update with index `step` (0-based).
  double factor(std::int64_t step) const {
    require<OutOfRange>(step >= 0, "LrSchedule::factor", "step", step, ">= 0");
    const std::int64_t k = step * per_update_;
    switch (kind_) {
      case Kind::Constant:
        return 1.0;
      case Kind::WarmupConstant:
        return std::min(static_cast<double>(k + 1) / static_cast<double>(warmup_), 1.0);
      case Kind::LinearWarmupDecay:
        if (k < warmup_)
          return static_cast<double>(k) / static_cast<double>(std::max<std::int64_t>(1, warmup_));
        return std::max(0.0, static_cast<double>(total_ - k) /
                                 static_cast<double>(std::max<std::int64_t>(1, total_ - warmup_)));
      case Kind::CosineWarmup: {
        if (k < warmup_)
          return static_cast<double>(k) / static_cast<double>(std::max<std::int64_t>(1, warmup_));
        const double progress = static_cast<double>(k - warmup_) /
                                static_cast<double>(std::max<std::int64_t>(1, total_ - warmup_));
        return std::max(0.0, 0.5 * (1.0 + std::cos(std::numbers::pi * cycles_ * 2.0 * progress)));
      }
    }
    return 1.0;
  }

  /// base_lr * factor(step).
  double lr(double base_lr, std::int64_t step) const { return base_lr * factor(step); }

  Kind kind() const { return kind_; }
  std::int64_t warmup() const { return warmup_; }
  std::int64_t total() const { return total_; }
  double cycles() const { return cycles_; }
  /// How many scheduler steps one update advances (1 unless `stepped_per_update` was used).
  std::int64_t steps_per_update() const { return per_update_; }

 private:
  LrSchedule(Kind kind, std::int64_t warmup, std::int64_t total, double cycles)
      : kind_(kind), warmup_(warmup), total_(total), cycles_(cycles) {}

  Kind kind_;
  std::int64_t warmup_, total_;
  double cycles_;
  std::int64_t per_update_ = 1;
};

/// Sets `opt`'s learning rate for the update with index `step` (call before `opt.step()`).
template <class Optimizer>
void apply_schedule(Optimizer& opt, const LrSchedule& schedule, double base_lr, std::int64_t step) {
  opt.set_lr(schedule.lr(base_lr, step));
}

}  // namespace synthrl
