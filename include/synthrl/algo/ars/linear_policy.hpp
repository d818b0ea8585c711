#pragma once
/// @file algo/ars/linear_policy.hpp
/// The ARS policy (Mania, Guy, Recht 2018, arXiv:1803.07055, "V2"): a linear map of the
/// normalised observation, clipped to the action box, optionally with Gaussian action noise:
///
///   a = clip(M · ((s − μ) ⊙ σ⁻¹) + σ_a ε, low, high),   ε ~ N(0, I)
///
/// σ⁻¹ is 0 where σ < 1e-8 (constant observation entries such as Ant's contact block).
/// `RunningStats` keeps μ, σ² of every state seen (Welford; merged in a fixed order so that
/// parallel rollouts give bit-identical statistics).
/// Saved as a small text file (`save_linear_policy` / `load_linear_policy`).

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "synthrl/core/rng.hpp"
#include "synthrl/env/env.hpp"
#include "synthrl/io/atomic_file.hpp"

namespace synthrl {

/// Per-dimension running mean and variance (population) of observations.
class RunningStats {
 public:
  RunningStats() = default;
  explicit RunningStats(Index dim) : mean_(Vec<double>::Zero(dim)), m2_(Vec<double>::Zero(dim)) {}
  void push(const Vec<double>& x) {
    ++n_;
    const Vec<double> d = x - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d.cwiseProduct(x - mean_);
  }
  /// Chan et al.'s parallel merge.
  void merge(const RunningStats& o) {
    if (o.n_ == 0) return;
    if (n_ == 0) {
      *this = o;
      return;
    }
    const double n = static_cast<double>(n_ + o.n_);
    const Vec<double> d = o.mean_ - mean_;
    mean_ += d * (static_cast<double>(o.n_) / n);
    m2_ += o.m2_ + d.cwiseProduct(d) * (static_cast<double>(n_) * static_cast<double>(o.n_) / n);
    n_ += o.n_;
  }
  [[nodiscard]] std::int64_t count() const { return n_; }
  [[nodiscard]] const Vec<double>& mean() const { return mean_; }
  /// Population standard deviation (1 before any sample).
  [[nodiscard]] Vec<double> stddev() const {
    if (n_ < 2) return Vec<double>::Ones(mean_.size());
    return (m2_ / static_cast<double>(n_)).cwiseSqrt();
  }

 private:
  std::int64_t n_ = 0;
  Vec<double> mean_, m2_;  // (S)
};

/// Linear policy on normalised observations.
class LinearPolicy {
 public:
  LinearPolicy() = default;
  /// Zero weights, identity normalisation.
  LinearPolicy(Index obs_dim, Index act_dim, Vec<double> low, Vec<double> high)
      : W_(Mat<double>::Zero(act_dim, obs_dim)),
        mean_(Vec<double>::Zero(obs_dim)),
        inv_std_(Vec<double>::Ones(obs_dim)),
        low_(std::move(low)),
        high_(std::move(high)),
        rng_(0) {
    require(obs_dim > 0 && act_dim > 0, "LinearPolicy::LinearPolicy", "sizes",
            shape_str(act_dim, obs_dim), "positive");
    require(low_.size() == act_dim && high_.size() == act_dim, "LinearPolicy::LinearPolicy",
            "action bound size", low_.size(), act_dim);
  }

  [[nodiscard]] Index obs_dim() const { return W_.cols(); }
  [[nodiscard]] Index act_dim() const { return W_.rows(); }
  Mat<double>& weights() { return W_; }  // (A, S)
  [[nodiscard]] const Mat<double>& weights() const { return W_; }
  [[nodiscard]] const Vec<double>& obs_mean() const { return mean_; }
  [[nodiscard]] const Vec<double>& obs_inv_std() const { return inv_std_; }
  [[nodiscard]] const Vec<double>& action_low() const { return low_; }
  [[nodiscard]] const Vec<double>& action_high() const { return high_; }

  /// Sets μ and σ (σ < 1e-8 → that entry is ignored).
  void set_normalization(const Vec<double>& mean, const Vec<double>& stddev) {
    require(mean.size() == obs_dim() && stddev.size() == obs_dim(),
            "LinearPolicy::set_normalization", "size", mean.size(), obs_dim());
    set_inverse_normalization(mean,
                              stddev.unaryExpr([](double s) { return s < 1e-8 ? 0.0 : 1.0 / s; }));
  }
  /// Sets μ and σ⁻¹ directly (0 entries ignore that observation dimension).
  void set_inverse_normalization(const Vec<double>& mean, const Vec<double>& inv_std) {
    require(mean.size() == obs_dim() && inv_std.size() == obs_dim(),
            "LinearPolicy::set_inverse_normalization", "size", mean.size(), obs_dim());
    mean_ = mean;
    inv_std_ = inv_std;
  }
  /// Gaussian action noise σ_a with its own seeded generator (0 = deterministic policy).
  void set_action_noise(double sigma, std::uint64_t seed) {
    require(sigma >= 0.0 && std::isfinite(sigma), "LinearPolicy::set_action_noise", "sigma", sigma,
            ">= 0");
    noise_ = sigma;
    rng_ = Rng(seed, 0x6c696e);
  }
  [[nodiscard]] double action_noise() const { return noise_; }

  /// a = clip(W (s − μ) ⊙ σ⁻¹ + noise).  obs: (S) -> (A).
  Vec<double> operator()(const Vec<double>& obs) { return act_with(W_, obs); }
  /// The same with other weights (ARS's perturbed policies).
  Vec<double> act_with(const Mat<double>& W, const Vec<double>& obs) {
    require(obs.size() == obs_dim(), "LinearPolicy::operator()", "obs size", obs.size(), obs_dim());
    Vec<double> a = W * (obs - mean_).cwiseProduct(inv_std_);
    if (noise_ > 0.0)
      for (Index i = 0; i < a.size(); ++i) a[i] += noise_ * rng_.normal();
    return a.cwiseMax(low_).cwiseMin(high_);
  }

 private:
  Mat<double> W_;           // (A, S)
  Vec<double> mean_;        // (S)
  Vec<double> inv_std_;     // (S)
  Vec<double> low_, high_;  // (A)
  double noise_ = 0.0;
  Rng rng_;
};

namespace detail {
inline void put_row(std::ostream& os, const char* key, const double* v, Index n) {
  os << key;
  char buf[32];
  for (Index i = 0; i < n; ++i) {
    auto r = std::to_chars(buf, buf + sizeof(buf), v[i]);
    os << ' ' << std::string_view(buf, static_cast<std::size_t>(r.ptr - buf));
  }
  os << '\n';
}
inline void get_row(std::istream& is, const std::string& path, const char* key, double* v,
                    Index n) {
  std::string k;
  if (!(is >> k) || k != key) fail<DataError>("load_linear_policy", path + ": field", k, key);
  for (Index i = 0; i < n; ++i) {
    std::string tok;
    if (!(is >> tok)) fail<DataError>("load_linear_policy", path + ": values of " + key, i, n);
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v[i]);
    if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || !std::isfinite(v[i]))
      fail<DataError>("load_linear_policy", path + ": value of " + key, tok, "a finite number");
  }
}
}  // namespace detail

inline constexpr const char* kLinearPolicyMagic = "synthrl-linear-policy";

/// Writes `p` (for environment `env_name`) to `path` atomically; exact round trip.
inline void save_linear_policy(const std::string& path, const LinearPolicy& p,
                               const std::string& env_name) {
  std::ostringstream os;
  os << kLinearPolicyMagic << " 1\nenv " << env_name << "\nobs_dim " << p.obs_dim() << "\nact_dim "
     << p.act_dim() << '\n';
  detail::put_row(os, "mean", p.obs_mean().data(), p.obs_dim());
  detail::put_row(os, "inv_std", p.obs_inv_std().data(), p.obs_dim());
  detail::put_row(os, "low", p.action_low().data(), p.act_dim());
  detail::put_row(os, "high", p.action_high().data(), p.act_dim());
  for (Index i = 0; i < p.act_dim(); ++i)
    detail::put_row(os, "w", p.weights().row(i).data(), p.obs_dim());
  write_file_atomic(path, os.str());
}

/// True if `path` starts like a saved linear policy.
inline bool is_linear_policy_file(const std::string& path) {
  std::ifstream in(path);
  std::string magic;
  return in && (in >> magic) && magic == kLinearPolicyMagic;
}

/// A policy read by `load_linear_policy`, with the environment it was trained on.
struct LoadedLinearPolicy {
  LinearPolicy policy;
  std::string env;
};

/// Reads a policy written by `save_linear_policy`. Throws IoError / DataError.
inline LoadedLinearPolicy load_linear_policy(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail<IoError>("load_linear_policy", "cannot open " + path);
  std::string magic, key, env;
  int version = 0;
  Index S = 0, A = 0;
  in >> magic >> version;
  if (magic != kLinearPolicyMagic || version != 1)
    fail<DataError>("load_linear_policy", path + ": header", magic + " " + std::to_string(version),
                    std::string(kLinearPolicyMagic) + " 1");
  if (!(in >> key >> env) || key != "env")
    fail<DataError>("load_linear_policy", path + ": missing env");
  if (!(in >> key >> S) || key != "obs_dim" || S <= 0 || S > 100000)
    fail<DataError>("load_linear_policy", path + ": obs_dim", S, "1..100000");
  if (!(in >> key >> A) || key != "act_dim" || A <= 0 || A > 100000)
    fail<DataError>("load_linear_policy", path + ": act_dim", A, "1..100000");
  Vec<double> mean(S), inv_std(S), low(A), high(A);
  detail::get_row(in, path, "mean", mean.data(), S);
  detail::get_row(in, path, "inv_std", inv_std.data(), S);
  detail::get_row(in, path, "low", low.data(), A);
  detail::get_row(in, path, "high", high.data(), A);
  LoadedLinearPolicy out{LinearPolicy(S, A, low, high), env};
  Vec<double> row(S);
  for (Index i = 0; i < A; ++i) {
    detail::get_row(in, path, "w", row.data(), S);
    out.policy.weights().row(i) = row.transpose();
  }
  out.policy.set_inverse_normalization(mean, inv_std);
  return out;
}

}  // namespace synthrl
