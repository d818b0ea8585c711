#pragma once
/// @file synthetic/forward_dynamics_floor.hpp
/// Loss floors of forward-dynamics pre-training (docs/reference.md 4 and 5; the loss of
/// algo/pretrain/forward_dynamics.hpp), float64:
///
///   loss per critic: mean over B x dS of (f(s, a) - phi(s'))^2,  phi(s) = S_vec[s]  (S, dS)
///          (the pre-trainer's step() returns the sum over its two critics: 2 x these numbers)
///   weights w(s, a) >= 0 over the S x A pairs, index s A + a, normalised by W = sum w
///          (the (s, a) counts of a data set: the trainer draws its rows uniformly)
///   P(s' | s, a) = row / sum(row),  the model's transition row (the generator's choice(p))
///   mu(s, a) = sum_{s'} P(s' | s, a) phi(s')                                        (dS,)
///   floor    = 1/(W dS) sum_{s,a} w(s, a) sum_{s'} P(s' | s, a) ||phi(s') - mu(s, a)||^2
///   constant = 1/dS sum_{s'} m(s') ||phi(s') - phi_bar||^2,  m(s') = 1/W sum_{s,a} w P(s'|s,a),
///              phi_bar = sum_{s'} m(s') phi(s'):  the best constant predictor ("no learning");
///              constant - floor = 1/(W dS) sum w ||mu - phi_bar||^2 >= 0
///   empirical: the same two numbers with P(. | s, a) replaced by the s' frequencies of the data
///              rows with that (s, a) (no model needed): the exact minimum over predictors f(s, a)
///              of the data-set mean of the per-critic loss, and the variance of phi(s') over it.
/// Cost: one row per pair with w > 0, O(S A S dS) in all.
///
/// Any `TransitionModel` works (state_count(), action_count(), transition_row(s, a, p));
/// `SyntheticMdp` is used through its own transition_row, the rows its sampler draws from.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// A transition model given by its rows P(. | s, a).
template <class M>
concept TransitionModel = requires(const M& m, std::int32_t s, std::int32_t a, double* p) {
  { m.state_count() } -> std::convertible_to<Index>;
  { m.action_count() } -> std::convertible_to<Index>;
  m.transition_row(s, a, p);  // p: (S,)
};

/// Per-critic loss floor and constant-predictor reference of forward-dynamics pre-training.
struct DynamicsFloor {
  double floor = 0;          ///< the least expected loss of any predictor f(s, a)
  double constant_loss = 0;  ///< the loss of the best constant predictor
  double weight = 0;         ///< W, the total weight (transitions, for counts)
};

namespace detail {

inline void check_state_vectors(const Mat<float>& phi, Index S, std::string_view where) {
  require(phi.rows() == S, where, "state vector rows", phi.rows(), S);
  require(phi.cols() >= 1, where, "state vector dim", phi.cols(), ">= 1");
}

inline void check_ids(std::span<const std::int32_t> ids, Index n, std::string_view where,
                      const char* what) {
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] < 0 || ids[i] >= n)
      fail<OutOfRange>(where, std::string(what) + " id at row " + std::to_string(i), ids[i],
                       "in [0, " + std::to_string(n) + ")");
}

/// 1/dS sum_j m_j ||phi_j - sum_i m_i phi_i||^2 for weights m (S,) summing to 1.
inline double weighted_variance(const Mat<double>& phi, std::span<const double> m) {
  RowVec<double> mean = RowVec<double>::Zero(phi.cols());
  for (Index j = 0; j < phi.rows(); ++j) mean += m[static_cast<std::size_t>(j)] * phi.row(j);
  double v = 0;
  for (Index j = 0; j < phi.rows(); ++j)
    if (m[static_cast<std::size_t>(j)] != 0)
      v += m[static_cast<std::size_t>(j)] * (phi.row(j) - mean).squaredNorm();
  return v / static_cast<double>(phi.cols());
}

}  // namespace detail

/// Counts of each (s, a) pair, index s A + a. s, a: (N,) -> (S A,)
inline std::vector<double> pair_counts(std::span<const std::int32_t> s,
                                       std::span<const std::int32_t> a, Index S, Index A) {
  constexpr const char* kWhere = "pair_counts";
  require(S >= 1 && A >= 1, kWhere, "states and actions", std::min(S, A), ">= 1");
  require(!s.empty(), kWhere, "transitions", s.size(), ">= 1");
  require(a.size() == s.size(), kWhere, "actions length", a.size(), s.size());
  detail::check_ids(s, S, kWhere, "state");
  detail::check_ids(a, A, kWhere, "action");
  std::vector<double> w(static_cast<std::size_t>(S * A), 0.0);
  for (std::size_t i = 0; i < s.size(); ++i)
    w[static_cast<std::size_t>(Index{s[i]} * A + a[i])] += 1;
  return w;
}

/// The floor for pair weights w (S A,) and state vectors phi (S, dS), e.g. IndexTables::states().
/// InvalidArgument on mismatched sizes or weights that are negative, non-finite or all zero;
/// DataError on a row that is not a distribution.
template <TransitionModel M>
DynamicsFloor forward_dynamics_floor(const M& model, const Mat<float>& state_vectors,
                                     std::span<const double> weights) {
  constexpr const char* kWhere = "forward_dynamics_floor";
  const Index S = model.state_count(), A = model.action_count();
  require(S >= 1 && A >= 1, kWhere, "states and actions", std::min(S, A), ">= 1");
  detail::check_state_vectors(state_vectors, S, kWhere);
  require(static_cast<Index>(weights.size()) == S * A, kWhere, "weights length", weights.size(),
          "states * actions = " + std::to_string(S * A));
  DynamicsFloor out;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!(weights[i] >= 0) || !std::isfinite(weights[i]))
      fail<InvalidArgument>(kWhere, "weight of pair " + std::to_string(i), weights[i],
                            "finite and >= 0");
    out.weight += weights[i];
  }
  require(out.weight > 0, kWhere, "sum of weights", out.weight, "> 0");
  const Mat<double> phi = state_vectors.cast<double>();  // (S, dS)
  std::vector<double> p(static_cast<std::size_t>(S)), marginal(p.size(), 0.0);
  double floor = 0;
  for (Index s = 0; s < S; ++s) {
    for (Index a = 0; a < A; ++a) {
      const double w = weights[static_cast<std::size_t>(s * A + a)] / out.weight;
      if (w == 0) continue;
      model.transition_row(static_cast<std::int32_t>(s), static_cast<std::int32_t>(a), p.data());
      double total = 0;
      for (Index j = 0; j < S; ++j) {
        const double v = p[static_cast<std::size_t>(j)];
        if (!(v >= 0) || !std::isfinite(v))
          fail<DataError>(
              kWhere,
              "P(" + std::to_string(j) + " | " + std::to_string(s) + ", " + std::to_string(a) + ")",
              v, "finite and >= 0");
        total += v;
      }
      // numpy's choice(p) tolerance, which the generator's rows pass (synthetic/mdp.hpp).
      if (!(std::abs(total - 1.0) <= 3.4526698300124393e-04))
        fail<DataError>(kWhere,
                        "row sum of P(. | " + std::to_string(s) + ", " + std::to_string(a) + ")",
                        total, "1 +- sqrt(eps32)");
      for (double& v : p) v /= total;
      floor += w * detail::weighted_variance(phi, p);
      for (std::size_t j = 0; j < p.size(); ++j) marginal[j] += w * p[j];
    }
  }
  out.floor = floor;
  out.constant_loss = detail::weighted_variance(phi, marginal);
  return out;
}

/// The floor with the (s, a) counts of a data set as weights. s, a: (N,)
template <TransitionModel M>
DynamicsFloor forward_dynamics_floor(const M& model, const Mat<float>& state_vectors,
                                     std::span<const std::int32_t> s,
                                     std::span<const std::int32_t> a) {
  const std::vector<double> w = pair_counts(s, a, model.state_count(), model.action_count());
  return forward_dynamics_floor(model, state_vectors, w);
}

/// The floor of a data set itself (s' frequencies per pair in place of P). s, a, s2: (N,),
/// states in [0, phi.rows()), actions in [0, actions).
inline DynamicsFloor empirical_forward_dynamics_floor(const Mat<float>& state_vectors,
                                                      Index actions,
                                                      std::span<const std::int32_t> s,
                                                      std::span<const std::int32_t> a,
                                                      std::span<const std::int32_t> s2) {
  constexpr const char* kWhere = "empirical_forward_dynamics_floor";
  const Index S = state_vectors.rows(), A = actions;
  const std::vector<double> counts = pair_counts(s, a, S, A);  // checks s, a
  require(s2.size() == s.size(), kWhere, "next_states length", s2.size(), s.size());
  detail::check_state_vectors(state_vectors, S, kWhere);
  detail::check_ids(s2, S, kWhere, "next state");
  const Mat<double> phi = state_vectors.cast<double>();  // (S, dS)
  const Index dS = phi.cols();
  Mat<double> mean = Mat<double>::Zero(S * A, dS);  // per-pair mean of phi(s')
  RowVec<double> all = RowVec<double>::Zero(dS);
  for (std::size_t i = 0; i < s.size(); ++i) {
    mean.row(Index{s[i]} * A + a[i]) += phi.row(s2[i]);
    all += phi.row(s2[i]);
  }
  for (Index k = 0; k < S * A; ++k)
    if (counts[static_cast<std::size_t>(k)] > 0) mean.row(k) /= counts[static_cast<std::size_t>(k)];
  const auto N = static_cast<double>(s.size());
  all /= N;
  DynamicsFloor out;
  out.weight = N;
  for (std::size_t i = 0; i < s.size(); ++i) {
    out.floor += (phi.row(s2[i]) - mean.row(Index{s[i]} * A + a[i])).squaredNorm();
    out.constant_loss += (phi.row(s2[i]) - all).squaredNorm();
  }
  out.floor /= N * static_cast<double>(dS);
  out.constant_loss /= N * static_cast<double>(dS);
  return out;
}

}  // namespace synthrl
