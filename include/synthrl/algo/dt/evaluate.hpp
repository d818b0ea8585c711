#pragma once
/// @file algo/dt/evaluate.hpp
/// Return-conditioned rollouts of a Decision Transformer (the reference's
/// `evaluate_episode_rtg`, docs/reference.md section 3):
///   R̂_0 = target / scale
///   each step t: append a zero placeholder action; feed the last min(t+1, K) steps of
///     normalised states, actions, R̂ and timesteps, left-padded with zeros and masked;
///     a_t = model output at the last state token; step the env with a_t;
///     R̂_{t+1} = R̂_t - r_t / scale;  stop when the episode ends (terminal or time limit).
/// Episode k is reset with `episode_seed(seed, k)` (the reference leaves the env unseeded; a
/// seed makes evaluations repeatable). The model is put in eval mode (no dropout).

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <vector>

#include "synthrl/algo/dt/batch.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/env/env.hpp"

namespace synthrl {

/// What one evaluation (several episodes) produced.
struct DtEvalResult {
  std::vector<double> returns;
  std::vector<Index> lengths;
  double mean_return = 0.0;
};

/// Runs `episodes` conditioned episodes of `model` in `env`.
/// `mean`, `std`: the training data's state statistics (S); `context`: K;
/// `target`: the return to condition on; `rtg_scale`: the training scale; `action_scale`
/// (A, optional): the env receives model action * action_scale (the model works in [-1, 1]).
template <class Model, Environment E>
DtEvalResult evaluate_dt(Model& model, E& env, const Vec<double>& mean, const Vec<double>& std,
                         Index context, double target, double rtg_scale, Index episodes,
                         std::uint64_t seed, const Vec<double>& action_scale = Vec<double>()) {
  using T = typename Model::Scalar;
  constexpr const char* kWhere = "evaluate_dt";
  const Index S = env.obs_dim(), A = env.act_dim();
  require(S == model.config().state_dim, kWhere, "env obs_dim", S, model.config().state_dim);
  require(A == model.config().act_dim, kWhere, "env act_dim", A, model.config().act_dim);
  require(mean.size() == S && std.size() == S, kWhere, "state statistics size", mean.size(), S);
  require(context >= 1, kWhere, "context", context, ">= 1");
  require(episodes >= 1, kWhere, "episodes", episodes, ">= 1");
  check_positive(kWhere, "rtg_scale", rtg_scale);
  require(action_scale.size() == 0 || action_scale.size() == A, kWhere, "action_scale size",
          action_scale.size(), A);
  const Index H = env.max_steps();
  require(H <= model.config().max_timestep, kWhere, "env horizon", H,
          "<= the model's timestep table " + std::to_string(model.config().max_timestep));
  model.eval();
  DtEvalResult res;
  Mat<T> states(H, S), actions(H, A);  // histories, normalised states
  Vec<T> rtg(H);
  DtBatch<T> batch;
  batch.resize(1, context, S, A);
  Vec<double> action(A);
  for (Index ep = 0; ep < episodes; ++ep) {
    Vec<double> obs = env.reset(episode_seed(seed, static_cast<std::uint64_t>(ep)));
    double ret = 0.0, rhat = target / rtg_scale;
    Index t = 0;
    for (;;) {
      for (Index j = 0; j < S; ++j) states(t, j) = static_cast<T>((obs(j) - mean(j)) / std(j));
      actions.row(t).setZero();
      rtg(t) = static_cast<T>(rhat);
      const Index n = std::min(context, t + 1), pad = context - n, first = t + 1 - n;
      for (Index k = 0; k < pad; ++k) {
        batch.states.row(k).setZero();
        batch.actions.row(k).setZero();
        batch.rtg(k, 0) = T(0);
        batch.timesteps[static_cast<std::size_t>(k)] = 0;
        batch.mask(k) = T(0);
      }
      for (Index k = 0; k < n; ++k) {
        batch.states.row(pad + k) = states.row(first + k);
        batch.actions.row(pad + k) = actions.row(first + k);
        batch.rtg(pad + k, 0) = rtg(first + k);
        batch.timesteps[static_cast<std::size_t>(pad + k)] = static_cast<std::int32_t>(first + k);
        batch.mask(pad + k) = T(1);
      }
      const Mat<T>& pred = model.forward(batch);
      for (Index j = 0; j < A; ++j)
        action(j) = static_cast<double>(pred(context - 1, j)) *
                    (action_scale.size() ? action_scale(j) : 1.0);
      actions.row(t) = pred.row(context - 1);
      StepResult r = env.step(as_span(action));
      ret += r.reward;
      ++t;
      if (r.done() || t >= H) break;
      rhat -= r.reward / rtg_scale;
      obs = std::move(r.obs);
    }
    res.returns.push_back(ret);
    res.lengths.push_back(t);
  }
  double s = 0.0;
  for (double r : res.returns) s += r;
  res.mean_return = s / static_cast<double>(res.returns.size());
  return res;
}

}  // namespace synthrl
