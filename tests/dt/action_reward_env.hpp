#pragma once
// A tiny environment whose return is written by the policy: reward r_t = a_t (clipped to
// [-1, 1]), observation (t / H), H steps, no termination. A policy that plays the constant c
// returns c * H, so a Decision Transformer conditioned on a target R should play about R / H.
#include <algorithm>
#include <cstdint>
#include <span>

#include "synthrl/core/check.hpp"
#include "synthrl/env/env.hpp"

namespace dttest {

class ActionRewardEnv {
 public:
  explicit ActionRewardEnv(synthrl::Index horizon) : H_(horizon) {}
  synthrl::Index obs_dim() const { return 1; }
  synthrl::Index act_dim() const { return 1; }
  synthrl::Index max_steps() const { return H_; }
  synthrl::Vec<double> action_low() const { return synthrl::Vec<double>::Constant(1, -1.0); }
  synthrl::Vec<double> action_high() const { return synthrl::Vec<double>::Constant(1, 1.0); }
  synthrl::Vec<double> reset(std::uint64_t) {
    t_ = 0;
    return obs();
  }
  synthrl::StepResult step(std::span<const double> a) {
    synthrl::require(a.size() == 1, "ActionRewardEnv::step", "action size", a.size(), 1);
    synthrl::StepResult r;
    r.reward = std::clamp(a[0], -1.0, 1.0);
    ++t_;
    r.obs = obs();
    r.truncated = t_ >= H_;
    return r;
  }

 private:
  synthrl::Vec<double> obs() const {
    return synthrl::Vec<double>::Constant(1, static_cast<double>(t_) / static_cast<double>(H_));
  }
  synthrl::Index H_, t_ = 0;
};

}  // namespace dttest
