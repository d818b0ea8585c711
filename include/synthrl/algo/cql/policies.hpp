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

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>

#include "synthrl/core/types.hpp"

namespace synthrl {

/// Rows of one critic's evaluation: q (R, 1) with the data block in rows [0, B) and the 3n
/// out-of-distribution blocks after it; log_density (3n*B) of the OOD rows.
template <class T>
struct CqlRegInput {
  const Mat<T>* q = nullptr;          // (R, 1), R >= (1 + 3n) B
  const Vec<T>* log_density = nullptr;  // (3n B)
  Index batch = 0;
  Index blocks = 0;                   // 3n
};

/// A conservative regulariser: returns the loss and writes dL/dq into dq rows [0, (1+3n)B)
/// (it must *add* to the data rows, which already hold the TD gradient, and *write* the OOD rows).
template <class R, class T>
concept ConservativeRegulariser =
    requires(R& r, const CqlRegInput<T>& in, Mat<T>& dq) {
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

/// A target rule transforms y = min(Q1', Q2')(s', a') in place.
template <class P, class T>
concept TargetRule = requires(const P& p, Vec<T>& y) { p.apply(y); };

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
