#pragma once
/// @file algo/ars/ars.hpp
/// Augmented Random Search, V2-t (Mania, Guy, Recht 2018, arXiv:1803.07055), for linear
/// behaviour policies. One iteration with weights M (A, S), N directions, top b, step α, noise ν:
///
///   δ_k ~ N(0, I)  (A, S),  k = 1..N
///   r±_k = return of the policy M ± ν δ_k (one episode each, both from the same reset seed,
///          each reward minus `reward_shift`, ARS's removal of the survival bonus)
///   keep the b directions with the largest max(r+_k, r−_k); σ_R = std of those 2b returns
///   M ← M + α / (b σ_R) · Σ_kept (r+_k − r−_k) δ_k
///   μ, σ ← running statistics of every state visited so far (V2), used from the next iteration
///
/// Rollouts run on `threads` workers, each with its own environment. Every random number is
/// drawn from the seed and the rollout index, results are stored by index and statistics merged
/// in index order, so a seed gives bit-identical weights for any thread count.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <numeric>
#include <thread>
#include <vector>

#include "synthrl/algo/ars/linear_policy.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/env/episode_record.hpp"
#include "synthrl/env/rollout.hpp"

namespace synthrl {

/// ARS hyper-parameters (defaults: the locomotion settings used for behaviour policies).
struct ArsConfig {
  Index directions = 32;      ///< N
  Index top = 4;              ///< b <= N
  double step = 0.02;         ///< α
  double noise = 0.03;        ///< ν
  double reward_shift = 0.0;  ///< subtracted from every training reward (1 for Hopper/Walker/Ant)
  Index threads = 2;
  std::uint64_t seed = 0;

  void validate() const {
    const char* w = "ArsConfig::validate";
    require(directions >= 1, w, "directions", directions, ">= 1");
    require(top >= 1 && top <= directions, w, "top", top, "in [1, directions]");
    check_positive(w, "step", step);
    check_positive(w, "noise", noise);
    require(std::isfinite(reward_shift), w, "reward_shift", reward_shift, "finite");
    require(threads >= 1 && threads <= 256, w, "threads", threads, "in [1, 256]");
  }
};

/// What one iteration did.
struct ArsIterationStats {
  Index iteration = 0;
  std::int64_t env_steps = 0;      ///< cumulative
  double mean_rollout_return = 0;  ///< mean unshifted return of the 2N perturbed rollouts
  double max_rollout_return = 0;
};

/// ARS on an environment type `E`; the factory builds one environment per worker.
template <PhysicsEnvironment E>
class Ars {
 public:
  using Recorder = std::function<void(EpisodeRecord&&)>;

  template <class Factory>
  Ars(Factory&& make_env, ArsConfig cfg) : cfg_(cfg), rng_(cfg.seed, 0x617273) {
    cfg_.validate();
    for (Index i = 0; i < cfg_.threads; ++i) envs_.push_back(make_env());
    const E& e = envs_.front();
    policy_ = LinearPolicy(e.obs_dim(), e.act_dim(), e.action_low(), e.action_high());
    stats_ = RunningStats(e.obs_dim());
    deltas_.assign(static_cast<std::size_t>(cfg_.directions), Mat<double>());
  }

  /// Every training rollout, in rollout order (direction k: +, then −), when set.
  void set_recorder(Recorder r) { recorder_ = std::move(r); }

  /// One ARS iteration.
  ArsIterationStats iterate() {
    const Index N = cfg_.directions;
    const Index A = policy_.act_dim(), S = policy_.obs_dim();
    for (auto& d : deltas_) {
      d.resize(A, S);
      rng_.fill_normal(d, 0.0, 1.0);
    }
    std::vector<Rollout> out(static_cast<std::size_t>(2 * N));
    parallel_for(2 * N, [&](E& env, Index j) {
      const auto k = static_cast<std::size_t>(j / 2);
      const double sign = (j % 2 == 0) ? 1.0 : -1.0;
      const Mat<double> W = policy_.weights() + sign * cfg_.noise * deltas_[k];
      const std::uint64_t seed =
          episode_seed(cfg_.seed ^ 0x5eedULL, static_cast<std::uint64_t>(iteration_ * N) + k);
      out[static_cast<std::size_t>(j)] = rollout(env, W, seed, true, recorder_ != nullptr);
    });

    // Top-b directions by max(r+, r−); ties keep the lower index.
    std::vector<Index> order(static_cast<std::size_t>(N));
    std::iota(order.begin(), order.end(), Index{0});
    auto score = [&](Index k) {
      return std::max(out[static_cast<std::size_t>(2 * k)].shifted,
                      out[static_cast<std::size_t>(2 * k + 1)].shifted);
    };
    std::stable_sort(order.begin(), order.end(),
                     [&](Index a, Index b) { return score(a) > score(b); });
    double mean = 0, sq = 0;
    for (Index i = 0; i < cfg_.top; ++i) {
      const Index k = order[static_cast<std::size_t>(i)];
      for (int s = 0; s < 2; ++s) {
        const double r = out[static_cast<std::size_t>(2 * k + s)].shifted;
        mean += r;
        sq += r * r;
      }
    }
    const double n = 2.0 * static_cast<double>(cfg_.top);
    mean /= n;
    const double sigma = std::sqrt(std::max(0.0, sq / n - mean * mean));
    if (sigma > 1e-12 && std::isfinite(sigma)) {
      Mat<double> g = Mat<double>::Zero(A, S);
      for (Index i = 0; i < cfg_.top; ++i) {
        const Index k = order[static_cast<std::size_t>(i)];
        const double diff = out[static_cast<std::size_t>(2 * k)].shifted -
                            out[static_cast<std::size_t>(2 * k + 1)].shifted;
        g += diff * deltas_[static_cast<std::size_t>(k)];
      }
      policy_.weights() += (cfg_.step / (static_cast<double>(cfg_.top) * sigma)) * g;
    }

    ArsIterationStats st;
    double sum = 0, best = -std::numeric_limits<double>::infinity();
    for (auto& r : out) {
      stats_.merge(r.stats);
      steps_ += r.steps;
      sum += r.ret;
      best = std::max(best, r.ret);
    }
    policy_.set_normalization(stats_.mean(), stats_.stddev());
    if (recorder_)
      for (auto& r : out) recorder_(std::move(r.record));
    st.iteration = ++iteration_;
    st.env_steps = steps_;
    st.mean_rollout_return = sum / static_cast<double>(out.size());
    st.max_rollout_return = best;
    return st;
  }

  /// Mean return of `episodes` episodes of the current (noise-free) policy, reset seeds
  /// `episode_seed(seed, k)`, run in parallel. Does not count towards `env_steps()`.
  double evaluate(Index episodes, std::uint64_t seed) {
    require(episodes >= 1, "Ars::evaluate", "episodes", episodes, ">= 1");
    std::vector<Rollout> out(static_cast<std::size_t>(episodes));
    parallel_for(episodes, [&](E& env, Index k) {
      out[static_cast<std::size_t>(k)] = rollout(
          env, policy_.weights(), episode_seed(seed, static_cast<std::uint64_t>(k)), false, false);
    });
    double s = 0;
    for (const auto& r : out) s += r.ret;
    return s / static_cast<double>(episodes);
  }

  /// The current policy (weights and normalisation), noise-free.
  [[nodiscard]] const LinearPolicy& policy() const { return policy_; }
  /// Replaces the current policy (e.g. to continue from a saved one).
  void set_policy(const LinearPolicy& p) {
    require(p.obs_dim() == policy_.obs_dim() && p.act_dim() == policy_.act_dim(), "Ars::set_policy",
            "policy shape", shape_str(p.act_dim(), p.obs_dim()),
            shape_str(policy_.act_dim(), policy_.obs_dim()));
    policy_ = p;
  }
  [[nodiscard]] std::int64_t env_steps() const { return steps_; }
  [[nodiscard]] Index iteration() const { return iteration_; }
  [[nodiscard]] const ArsConfig& config() const { return cfg_; }
  /// Worker 0's environment.
  E& env() { return envs_.front(); }

 private:
  struct Rollout {
    double ret = 0, shifted = 0;
    std::int64_t steps = 0;
    RunningStats stats;
    EpisodeRecord record;
  };

  Rollout rollout(E& env, const Mat<double>& W, std::uint64_t seed, bool training,
                  bool record) const {
    Rollout r;
    r.stats = RunningStats(policy_.obs_dim());
    EpisodeRecorder rec;
    Vec<double> obs = env.reset(seed);
    if (record) rec.begin(env, obs);
    const Vec<double>& mu = policy_.obs_mean();
    const Vec<double>& inv = policy_.obs_inv_std();
    const Vec<double>& lo = policy_.action_low();
    const Vec<double>& hi = policy_.action_high();
    for (;;) {
      if (training) r.stats.push(obs);
      const Vec<double> a = (W * (obs - mu).cwiseProduct(inv)).cwiseMax(lo).cwiseMin(hi);
      StepResult s = env.step(as_span(a));
      if (record) rec.record(env, a, s);
      r.ret += s.reward;
      r.shifted += s.reward - cfg_.reward_shift;
      ++r.steps;
      if (s.done()) break;
      obs = std::move(s.obs);
    }
    if (record) r.record = rec.finish();
    return r;
  }

  /// Runs fn(env_of_worker, j) for j in [0, n) on the workers; rethrows the first error.
  template <class F>
  void parallel_for(Index n, F&& fn) {
    std::atomic<Index> next{0};
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    auto work = [&](std::size_t w) {
      for (;;) {
        const Index j = next.fetch_add(1);
        if (j >= n || failed.load()) return;
        try {
          fn(envs_[w], j);
        } catch (...) {
          if (!failed.exchange(true)) error = std::current_exception();
          return;
        }
      }
    };
    std::vector<std::thread> pool;
    for (std::size_t w = 1; w < envs_.size(); ++w) pool.emplace_back(work, w);
    work(0);
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
  }

  ArsConfig cfg_;
  Rng rng_;
  std::vector<E> envs_;
  LinearPolicy policy_;
  RunningStats stats_;
  std::vector<Mat<double>> deltas_;  // N × (A, S)
  Recorder recorder_;
  Index iteration_ = 0;
  std::int64_t steps_ = 0;
};

}  // namespace synthrl
