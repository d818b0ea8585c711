#pragma once
/// @file collect/behaviour.hpp
/// Behaviour distributions of self-collected datasets and their log-densities, for D4RL's
/// `infos/action_log_probs` and `metadata/policy/*`.
///
/// Per action dimension i with box [l_i, h_i], mean m_i(s) and σ > 0:
///   clipped Gaussian  a_i = clip(m_i + σ ξ_i, l_i, h_i), ξ_i ~ N(0, 1). Its density with respect
///                     to λ + δ_{l_i} + δ_{h_i} (Lebesgue measure plus unit atoms at the bounds) is
///                       f_i(a) = φ((a − m_i)/σ)/σ   for l_i < a < h_i,
///                       f_i(l_i) = Φ((l_i − m_i)/σ),  f_i(h_i) = Φ((m_i − h_i)/σ),
///                     and log p(a | s) = Σ_i log f_i(a_i).
///   uniform           a_i ~ U[l_i, h_i): log p = −Σ_i log(h_i − l_i) (its mass on the atoms is 0)
///   ε-mixture         p = ε p_uniform + (1 − ε) p_clipped_gaussian (same reference measure)
/// D4RL's SAC policies are tanh-Gaussians with a Lebesgue density; ours keep the linear/scripted
/// mean and put the clipped tails on the bounds, which is what
/// `metadata/policy/output_distribution = "clipped_gaussian"` says. A deterministic policy (σ = 0)
/// has no density: its rows get no log-prob and the file no `infos/action_log_probs` key.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/algo/ars/linear_policy.hpp"
#include "synthrl/core/nd_array.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/env/policy.hpp"
#include "synthrl/env/registry.hpp"

namespace synthrl {

/// log Φ(x) of the standard normal CDF, accurate far into the lower tail.
inline double log_normal_cdf(double x) {
  if (x > -30.0) return std::log(0.5 * std::erfc(-x / std::numbers::sqrt2));
  // Mills-ratio asymptotic: Φ(x) ≈ φ(x)/(−x) (1 − 1/x² + 3/x⁴).
  const double x2 = x * x;
  return -0.5 * x2 - std::log(-x) - 0.5 * std::log(2.0 * std::numbers::pi) +
         std::log1p(-1.0 / x2 + 3.0 / (x2 * x2));
}

/// log p(a | mean) of the clipped Gaussian (file header). a, mean, low, high: (A); σ > 0.
inline double clipped_gaussian_log_prob(const Vec<double>& a, const Vec<double>& mean, double sigma,
                                        const Vec<double>& low, const Vec<double>& high) {
  require(sigma > 0.0, "clipped_gaussian_log_prob", "sigma", sigma, "> 0");
  const double c = -std::log(sigma) - 0.5 * std::log(2.0 * std::numbers::pi);
  double lp = 0.0;
  for (Index i = 0; i < a.size(); ++i) {
    if (a[i] <= low[i]) {
      lp += log_normal_cdf((low[i] - mean[i]) / sigma);
    } else if (a[i] >= high[i]) {
      lp += log_normal_cdf((mean[i] - high[i]) / sigma);
    } else {
      const double z = (a[i] - mean[i]) / sigma;
      lp += c - 0.5 * z * z;
    }
  }
  return lp;
}

/// log p of U[low, high) (the same for every action in the box). low, high: (A).
inline double uniform_log_prob(const Vec<double>& low, const Vec<double>& high) {
  return -(high - low).array().log().sum();
}

/// True if some a_i sits on a bound of its box (an atom of the clipped Gaussian).
inline bool on_box_boundary(const Vec<double>& a, const Vec<double>& low, const Vec<double>& high) {
  return ((a.array() <= low.array()) || (a.array() >= high.array())).any();
}

/// Policies that report log p(a | s) of each action they returned since the last call.
template <class P>
concept LogProbPolicy = requires(P& p) {
  { p.take_log_probs() } -> std::convertible_to<std::vector<double>>;
};

/// Uniform random actions that record their log-density.
class LoggedUniformPolicy {
 public:
  LoggedUniformPolicy(Vec<double> low, Vec<double> high, std::uint64_t seed)
      : pol_(low, high, seed), lp_(uniform_log_prob(low, high)) {}
  Vec<double> operator()(const Vec<double>& obs) {
    log_probs_.push_back(lp_);
    return pol_(obs);
  }
  std::vector<double> take_log_probs() { return std::exchange(log_probs_, {}); }

 private:
  UniformPolicy pol_;
  double lp_;
  std::vector<double> log_probs_;
};

/// An ARS linear policy with its Gaussian action noise (clipped), recording log p(a | s).
/// With σ = 0 nothing is recorded (no density).
class LoggedLinearPolicy {
 public:
  explicit LoggedLinearPolicy(LinearPolicy& p) : p_(&p) {}
  Vec<double> operator()(const Vec<double>& obs) {
    Vec<double> a = (*p_)(obs);  // validates obs; draws the noise
    if (p_->action_noise() > 0.0) {
      const Vec<double> m = p_->weights() * (obs - p_->obs_mean()).cwiseProduct(p_->obs_inv_std());
      log_probs_.push_back(
          clipped_gaussian_log_prob(a, m, p_->action_noise(), p_->action_low(), p_->action_high()));
    }
    return a;
  }
  std::vector<double> take_log_probs() { return std::exchange(log_probs_, {}); }

 private:
  LinearPolicy* p_;
  std::vector<double> log_probs_;
};

/// A classic-control scripted expert (its noise-free action, already in the box, is the mean)
/// with Gaussian noise σ, clipped, mixed with uniform actions with probability ε.
class ScriptedBehaviour {
 public:
  ScriptedBehaviour(const std::string& env, Vec<double> low, Vec<double> high, double sigma,
                    double eps, std::uint64_t seed)
      : mean_(make_scripted_policy(env, 0.0, seed)),
        random_(low, high, seed + 1),
        low_(std::move(low)),
        high_(std::move(high)),
        sigma_(sigma),
        eps_(eps),
        noise_(seed, 0x70656e64),
        mix_(seed + 2, 0x65707300) {
    require(sigma >= 0.0 && std::isfinite(sigma), "ScriptedBehaviour::ScriptedBehaviour", "sigma",
            sigma, ">= 0");
    set_epsilon(eps);
  }
  void set_epsilon(double e) {
    require(e >= 0.0 && e <= 1.0, "ScriptedBehaviour::set_epsilon", "epsilon", e, "in [0, 1]");
    eps_ = e;
  }
  [[nodiscard]] double epsilon() const { return eps_; }
  [[nodiscard]] double sigma() const { return sigma_; }
  /// True if the behaviour has a density (σ > 0 or pure uniform).
  [[nodiscard]] bool has_density() const { return sigma_ > 0.0 || eps_ == 1.0; }

  Vec<double> operator()(const Vec<double>& obs) {
    const Vec<double> m = mean_(obs);
    Vec<double> a = m;
    if (sigma_ > 0.0)  // always drawn, so ε does not shift the noise stream
      for (Index i = 0; i < a.size(); ++i) a[i] += sigma_ * noise_.normal();
    a = a.cwiseMax(low_).cwiseMin(high_);
    if (mix_.uniform() < eps_) a = random_(obs);
    if (has_density()) log_probs_.push_back(log_prob(a, m));
    return a;
  }
  /// log(ε p_uniform(a) + (1 − ε) p_clipped_gaussian(a | m)).
  [[nodiscard]] double log_prob(const Vec<double>& a, const Vec<double>& m) const {
    constexpr double kNegInf = -std::numeric_limits<double>::infinity();
    const double lu = eps_ > 0.0 && !on_box_boundary(a, low_, high_)
                          ? std::log(eps_) + uniform_log_prob(low_, high_)
                          : kNegInf;
    const double lg = eps_ < 1.0 && sigma_ > 0.0
                          ? std::log1p(-eps_) + clipped_gaussian_log_prob(a, m, sigma_, low_, high_)
                          : kNegInf;
    const double hi = std::max(lu, lg);
    if (hi == kNegInf) return kNegInf;
    return hi + std::log(std::exp(lu - hi) + std::exp(lg - hi));
  }
  std::vector<double> take_log_probs() { return std::exchange(log_probs_, {}); }

 private:
  AnyPolicy mean_;
  UniformPolicy random_;
  Vec<double> low_, high_;  // (A)
  double sigma_, eps_;
  Rng noise_, mix_;
  std::vector<double> log_probs_;
};

/// D4RL's `metadata/policy/*` for an ARS linear policy, folded into one fully connected layer on
/// raw observations: last_fc/weight = W diag(σ_s⁻¹) (A, S), last_fc/bias = −W (μ_s ⊙ σ_s⁻¹) (A);
/// last_fc_log_std/{weight = 0 (A, S), bias = log σ_a (A)} when the policy is stochastic. The
/// ARS form itself is kept under ars/{weight (A, S), obs_mean (S), obs_inv_std (S)}, and the box
/// under action_low/action_high (A). All float64.
inline std::map<std::string, NdArray> linear_policy_metadata(const LinearPolicy& p) {
  auto mat = [](const Mat<double>& m) {  // row-major (rows, cols)
    std::vector<double> v;
    v.reserve(static_cast<std::size_t>(m.size()));
    for (Index r = 0; r < m.rows(); ++r)
      for (Index c = 0; c < m.cols(); ++c) v.push_back(m(r, c));
    return NdArray::from(v,
                         {static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())});
  };
  auto vec = [](const Vec<double>& x) {
    return NdArray::from(std::vector<double>(x.data(), x.data() + x.size()),
                         {static_cast<std::size_t>(x.size())});
  };
  const Mat<double> w = p.weights() * p.obs_inv_std().asDiagonal();
  const Vec<double> b = -(w * p.obs_mean());
  std::map<std::string, NdArray> m;
  const std::string k = "metadata/policy/";
  m[k + "last_fc/weight"] = mat(w);
  m[k + "last_fc/bias"] = vec(b);
  const bool stochastic = p.action_noise() > 0.0;
  if (stochastic) {
    m[k + "last_fc_log_std/weight"] = mat(Mat<double>::Zero(p.act_dim(), p.obs_dim()));
    m[k + "last_fc_log_std/bias"] =
        vec(Vec<double>::Constant(p.act_dim(), std::log(p.action_noise())));
  }
  m[k + "ars/weight"] = mat(p.weights());
  m[k + "ars/obs_mean"] = vec(p.obs_mean());
  m[k + "ars/obs_inv_std"] = vec(p.obs_inv_std());
  m[k + "action_low"] = vec(p.action_low());
  m[k + "action_high"] = vec(p.action_high());
  m[k + "nonlinearity"] = NdArray::string("none");  // no hidden layer
  m[k + "output_distribution"] = NdArray::string(stochastic ? "clipped_gaussian" : "clipped");
  return m;
}

/// `metadata/policy/*` of a scripted classic-control behaviour: no network, only the mixture.
inline std::map<std::string, NdArray> scripted_policy_metadata(const std::string& env, double sigma,
                                                               double eps) {
  std::map<std::string, NdArray> m;
  const std::string k = "metadata/policy/";
  m[k + "mean"] = NdArray::string("scripted " + env + " expert (noise-free)");
  m[k + "nonlinearity"] = NdArray::string("none");
  m[k + "output_distribution"] =
      NdArray::string(sigma > 0.0 ? "epsilon_uniform_clipped_gaussian" : "epsilon_uniform_clipped");
  m[k + "action_std"] = NdArray::from(std::vector<double>{sigma}, {});
  m[k + "epsilon"] = NdArray::from(std::vector<double>{eps}, {});
  return m;
}

}  // namespace synthrl
