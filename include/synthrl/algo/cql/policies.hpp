#pragma once
/// @file algo/cql/policies.hpp
/// Behaviour policies of the CQL learner: the conservative regulariser and the rule applied to
/// the bootstrapped target.
///
/// CQL(H) with importance sampling (docs/reference.md section 6.1 step 6), for one critic, with
/// B states and n actions of each kind evaluated at s:
///   z_{k,i} = Q(s_i, a_{k,i}) - log d_k(a_{k,i})   k over [n uniform | n pi(s') | n pi(s)]
///             log d = log(0.5^A) for uniform actions, log pi(a|s') and log pi(a|s) otherwise
///   lse_i   = t * logsumexp_k(z_{k,i} / t)
///   L       = w * mean_i(lse_i - Q(s_i, a_data_i))
///   dL/dQ(s_i, a_{k,i}) = (w / B) softmax_k(z_{., i} / t)_k ;  dL/dQ(s_i, a_data_i) = -w / B
/// Without importance sampling the 3n+1 raw values [uniform, data, pi(s'), pi(s)] enter the
/// logsumexp (the CQL(H) variant of the reference code with cql_importance_sample=False).
///
/// Target rules: `PlainTarget` leaves y = min(Q1', Q2')(s', a') alone; `SafeQTarget` clamps it
/// from above at q_max (Safe Q, docs/reference.md section 6.2; no lower clamp). Rules with a
/// bound (`BoundedTargetRule`: a `q_max` member) are the ones CqlLearner::set_q_max accepts.
///
/// The Safe-Q bound (safe_q_bound). Every reward is r <= r+ = max(r_max, 0), and a Q value is a
/// discounted sum of rewards, cut short at a terminal (the missing terms count as 0 <= r+) or
/// continued past a timeout through the bootstrap Q(s') (which obeys the same bound):
///   Q(s, a) = E[sum_t gamma^t r_t] <= sum_{t >= 0} gamma^t r+ = r+ / (1 - gamma)    (gamma < 1)
/// so clamping the target there never cuts a true value. r+ rather than r_max: with negative
/// rewards an episode that ends early sums fewer negative terms, so r_max / (1 - gamma) and
/// 100 r_max lie below true values (the valid bound is then 0). With r_max > 0 and gamma = 0.99
/// the bound is 100 r_max, the reference's value (docs/reference.md section 6.2). It bounds the
/// reward return only: with backup_entropy the soft value adds -alpha log pi terms it does not
/// cover.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "synthrl/algo/cql/config.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Rows of one critic's evaluation: q (R, 1) with the data block in rows [0, B) and the 3n
/// out-of-distribution blocks after it; log_density (3n*B) of the OOD rows.
template <class T>
struct CqlRegInput {
  const Mat<T>* q = nullptr;            // (R, 1), R >= (1 + 3n) B
  const Vec<T>* log_density = nullptr;  // (3n B)
  Index batch = 0;
  Index blocks = 0;  // 3n
};

/// A conservative regulariser: returns the loss and writes dL/dq into dq rows [0, (1+3n)B)
/// (it must *add* to the data rows, which already hold the TD gradient, and *write* the OOD rows).
template <class R, class T>
concept ConservativeRegulariser = requires(R& r, const CqlRegInput<T>& in, Mat<T>& dq) {
  { r(in, dq) } -> std::convertible_to<T>;
};

/// CQL(H) (see the file comment).
struct CqlH {
  double weight = 5.0;       ///< min-Q weight
  double temperature = 1.0;  ///< cql_temp
  bool importance_sampling = true;

  template <class T>
  T operator()(const CqlRegInput<T>& in, Mat<T>& dq) const {
    const Index B = in.batch, K = in.blocks;
    const Mat<T>& q = *in.q;
    const T t = static_cast<T>(temperature), w = static_cast<T>(weight);
    const T scale = w / static_cast<T>(B);
    double total = 0;
    for (Index i = 0; i < B; ++i) {
      const T qd = q(i, 0);
      // z_k / t for the OOD values (and the data value without importance sampling).
      T zmax = -std::numeric_limits<T>::infinity();
      for (Index k = 0; k < K; ++k) {
        const Index r = B + k * B + i;
        T z = q(r, 0);
        if (importance_sampling) z -= (*in.log_density)(k * B + i);
        zmax = std::max(zmax, z / t);
      }
      if (!importance_sampling) zmax = std::max(zmax, qd / t);
      T sum = 0;
      for (Index k = 0; k < K; ++k) {
        const Index r = B + k * B + i;
        T z = q(r, 0);
        if (importance_sampling) z -= (*in.log_density)(k * B + i);
        const T e = std::exp(z / t - zmax);
        dq(r, 0) = e;
        sum += e;
      }
      T e_data = 0;
      if (!importance_sampling) {
        e_data = std::exp(qd / t - zmax);
        sum += e_data;
      }
      const T lse = t * (zmax + std::log(sum));
      total += static_cast<double>(lse - qd);
      for (Index k = 0; k < K; ++k) dq(B + k * B + i, 0) *= scale / sum;
      dq(i, 0) += -scale + (importance_sampling ? T(0) : scale * e_data / sum);
    }
    return static_cast<T>(static_cast<double>(w) * total / static_cast<double>(B));
  }
};

/// The regulariser a learner builds when the user passes none: one brace-initialised from the
/// configuration's (min_q_weight, cql_temp, importance_sampling), as CqlH, else a default one.
template <class R>
R regulariser_from(double weight, double temperature, bool importance_sampling) {
  if constexpr (requires { R{weight, temperature, importance_sampling}; })
    return R{weight, temperature, importance_sampling};
  else
    return R{};
}
/// The same from a configuration's min_q_weight, cql_temp and importance_sampling (what the
/// learner and the trainer build when the user passes no regulariser).
template <class R>
R regulariser_from(const CqlConfig& cfg) {
  return regulariser_from<R>(cfg.min_q_weight, cfg.cql_temp, cfg.importance_sampling);
}

/// A target rule transforms y = min(Q1', Q2')(s', a') in place.
template <class P, class T>
concept TargetRule = requires(const P& p, Vec<T>& y) {
  p.apply(y);
};

/// No change to the bootstrapped target.
struct PlainTarget {
  template <class T>
  void apply(Vec<T>&) const {}
};

/// A target rule with an upper bound q_max (+inf: none) that the trainer sets.
template <class P>
concept BoundedTargetRule = requires(P& p, double q) {
  p.q_max = q;
  { p.q_max } -> std::convertible_to<double>;
};

namespace detail {

/// 1 - g for g in [0, 1), g read as its shortest decimal D 10^-k (the setting it was written
/// as): (10^k - D) 10^-k, rounded once. 0.99 gives 0.01, where the double 1 - 0.99 is
/// 0.010000000000000009 (0.99 is not exact). Falls back to 1 - g beyond 18 decimal places.
inline double one_minus_decimal(double g) {
  char text[40];
  int digits = 1;
  for (; digits < 17; ++digits) {  // fewest significant digits that read back as g
    std::snprintf(text, sizeof text, "%.*e", digits - 1, g);
    if (std::strtod(text, nullptr) == g) break;
  }
  std::snprintf(text, sizeof text, "%.*e", digits - 1, g);  // "9.9e-01"
  std::int64_t mantissa = 0;
  const char* c = text;
  for (; *c != 'e'; ++c)
    if (*c != '.') mantissa = 10 * mantissa + (*c - '0');
  const int places = digits - 1 - std::atoi(c + 1);  // g = mantissa 10^-places
  if (g == 0 || places > 18) return 1.0 - g;
  std::int64_t one = 1;
  for (int k = 0; k < places; ++k) one *= 10;
  std::snprintf(text, sizeof text, "%llde-%d", static_cast<long long>(one - mantissa), places);
  return std::strtod(text, nullptr);
}

}  // namespace detail

/// Safe-Q bound max(r_max, 0) / (1 - discount) on Q (see the file comment). 1 - discount is
/// the smaller of the double 1 - discount and the decimal reading of the discount
/// (detail::one_minus_decimal): never below the bound of the stored double, and exactly
/// 100 r_max for 0.99, the reference's clamp bit for bit (the double's own bound,
/// 99.99999999999991 r_max, differs from it as a float for about 2% of maxima). 0 when
/// r_max <= 0 (any discount); InvalidArgument for discount >= 1 with r_max > 0 (no finite
/// bound: the caller refuses rather than run unclamped) or for a non-finite r_max.
inline double safe_q_bound(double max_reward, double discount) {
  const char* where = "safe_q_bound";
  require(std::isfinite(max_reward), where, "max reward", max_reward, "finite");
  require(discount >= 0 && discount <= 1, where, "discount", discount, "in [0, 1]");
  if (max_reward <= 0) return 0.0;
  require(discount < 1, where, "discount", discount,
          "< 1 with a positive max reward (the discounted sum has no finite bound)");
  return max_reward / std::min(1.0 - discount, detail::one_minus_decimal(discount));
}

/// Safe Q: y <- min(y, q_max). q_max = +inf disables it.
struct SafeQTarget {
  double q_max = std::numeric_limits<double>::infinity();
  template <class T>
  void apply(Vec<T>& y) const {
    if (std::isinf(q_max) && q_max > 0) return;
    y = y.cwiseMin(static_cast<T>(q_max));
  }
};

}  // namespace synthrl
