#pragma once
/// @file synthetic/next_token_floor.hpp
/// Loss floors of GPT next-token pre-training on the n-step Markov chain (docs/reference.md
/// 1.1; the loss of nn/gpt_lm.hpp that algo/pretrain/next_token.hpp reports), float64, nats:
///
///   data : x_0 ~ P0;  x_i ~ P(. | c_i),  c_i = (x_{i-k}, .., x_{i-1}),  k = min(i, n)    V tokens
///   loss : 1/(L-1) sum_{t=0}^{L-2} CE(z_t, x_{t+1}),  z_t from x_0..x_t
///   floor: L* = 1/(L-1) sum_{i=1}^{L-1} e_i,   e_i = sum_c p_i(c) H(P(. | c)),
///          H(p) = -sum_x p_x log p_x;  p_i = law of c_i over the V^k contexts of length k:
///            p_1 = P0;  p_{i+1}(c, x) = p_i(c) P(x | c)                      while k < n
///                       p_{i+1}(c_2..c_n, x) = sum_{c_1} p_i(c) P(x | c)       once k = n
///          (contexts of 1..n-1 tokens have rows of their own, as the generator builds them);
///          predicting P(. | c_{t+1}) reaches L*, no predictor of x_{t+1} from x_0..x_t does better
///   unigram reference: H(q),  q = 1/(L-1) sum_{i=1}^{L-1} law(x_i): the best loss of one
///          token distribution used at every position (a model that ignores the context)
///   stationary: pi over the V^n full contexts, pi T = pi,  T(c -> (c_2..c_n, x)) = P(x | c);
///          entropy rate H = sum_c pi(c) H(P(. | c)) (= lim L* as L -> inf);
///          marginal entropy H(pi_1),  pi_1(x) = sum_{c: c_n = x} pi(c)  (stationary unigram)
/// Contexts are indexed oldest token first: c_1 V^{k-1} + .. + c_k.
/// Cost: the V^n full-context rows are held (V^(n+1) doubles, `FloorLimits::max_row_entries`);
/// L* takes O(L V^(n+1)); pi is solved directly (GTH, O(V^(3n))) up to `max_direct_contexts`
/// contexts and by power iteration (O(V^(n+1)) per iteration) above (detail/stationary.hpp).
/// Example, the paper's chain (V = 100, n = 1, tau = 1, L = 1024): L* = 4.5648, unigram 4.6048,
/// log V = 4.6052; at tau = 0.01: L* = 1.0203, unigram 4.2206.
///
/// Any `TokenChainModel` works (states(), order(), initial_distribution(), transition_row());
/// `MarkovChain` is used through its own `transition_row` / `initial_distribution`, so the floor
/// is that of exactly the data it generates (both sampling modes draw from these rows).

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/detail/stationary.hpp"
#include "synthrl/synthetic/markov_chain.hpp"

namespace synthrl {

/// A chain given by its rows: P(. | ctx) for contexts of 1..order() tokens, oldest first.
template <class M>
concept TokenChainModel = requires(const M& m, std::span<const std::int32_t> ctx, double* p) {
  { m.states() } -> std::convertible_to<Index>;
  { m.order() } -> std::convertible_to<Index>;
  { m.initial_distribution() } -> std::convertible_to<std::span<const double>>;
  m.transition_row(ctx, p);  // p: (V,)
};

/// A `MarkovChain` seen as a `TokenChainModel` (borrowed).
template <SamplingPolicy Policy>
class MarkovChainRows {
 public:
  explicit MarkovChainRows(const MarkovChain<Policy>& chain) : chain_(&chain) {}
  Index states() const { return chain_->states(); }
  Index order() const { return chain_->config().order; }
  std::span<const double> initial_distribution() const { return chain_->initial_distribution(); }
  void transition_row(std::span<const std::int32_t> ctx, double* p) const {
    chain_->transition_row(ctx, p);
  }

 private:
  const MarkovChain<Policy>* chain_;
};

/// Size limits of the floor computations.
struct FloorLimits {
  double max_row_entries = double(1 << 24);  ///< V^(n+1) doubles held (128 MB)
  Index max_direct_contexts = 1024;          ///< GTH up to here, power iteration above
  double power_tolerance = 1e-13;            ///< ||pi T - pi||_1 to stop power iteration
  Index max_power_iterations = 100000;
};

/// Stationary quantities of the chain on its V^n full contexts.
struct ChainStationary {
  std::vector<double> distribution;  ///< pi over the contexts (V^n,)
  double entropy_rate = 0;           ///< sum_c pi(c) H(P(. | c)), nats per token
  double marginal_entropy = 0;       ///< H(pi_1), the stationary unigram entropy
  double residual = 0;               ///< ||pi T - pi||_1
};

/// The exact floor of the trainer's loss for sequences of `length` tokens from P0.
struct NextTokenFloor {
  double loss = 0;                       ///< L*, the mean of `position_entropy`
  double unigram_loss = 0;               ///< H(q), the best context-free loss
  std::vector<double> position_entropy;  ///< e_{t+1}, t = 0..L-2: (L-1,)
};

namespace detail {

/// Shannon entropy in nats of p (n,).
inline double entropy_nats(const double* p, Index n) {
  double h = 0;
  for (Index j = 0; j < n; ++j)
    if (p[j] > 0) h -= p[j] * std::log(p[j]);
  return h;
}

inline std::string context_string(std::span<const std::int32_t> ctx) {
  std::string s = "(";
  for (std::size_t i = 0; i < ctx.size(); ++i) s += (i ? ", " : "") + std::to_string(ctx[i]);
  return s + ")";
}

/// p (n,) must be a probability vector: entries finite and >= 0, sum within 1e-9 of 1.
inline void check_distribution(const double* p, Index n, std::string_view where,
                               const std::string& what) {
  double s = 0;
  for (Index j = 0; j < n; ++j) {
    if (!(p[j] >= 0) || !std::isfinite(p[j]))
      fail<DataError>(where, what + " entry " + std::to_string(j), p[j], "finite and >= 0");
    s += p[j];
  }
  if (!(std::abs(s - 1.0) <= 1e-9)) fail<DataError>(where, what + " sum", s, "1 +- 1e-9");
}

/// The tokens of context index c of length k (oldest first). ctx: (k,)
inline void decode_context(Index c, Index k, Index V, std::int32_t* ctx) {
  for (Index j = k - 1; j >= 0; --j, c /= V) ctx[j] = static_cast<std::int32_t>(c % V);
}

/// The model's full-context rows and their entropies, after checking sizes.
struct ChainTable {
  Index V = 0, n = 0, contexts = 0;  // contexts = V^n
  Mat<double> rows;                  // (V^n, V)
  std::vector<double> entropy;       // (V^n,)
};

template <TokenChainModel M>
ChainTable chain_table(const M& model, const FloorLimits& limits, std::string_view where) {
  ChainTable t;
  t.V = model.states();
  t.n = model.order();
  require(t.V >= 1 && t.V <= std::numeric_limits<std::int32_t>::max(), where, "states", t.V,
          "in [1, 2^31-1]");
  require(t.n >= 1, where, "order", t.n, ">= 1");
  const double entries = std::pow(static_cast<double>(t.V), static_cast<double>(t.n + 1));
  require(entries <= limits.max_row_entries, where,
          "V^(n+1) row entries for V = " + std::to_string(t.V) + ", n = " + std::to_string(t.n),
          entries,
          "<= FloorLimits::max_row_entries (" + std::to_string(limits.max_row_entries) + ")");
  const std::span<const double> p0 = model.initial_distribution();
  require(static_cast<Index>(p0.size()) == t.V, where, "initial distribution length", p0.size(),
          t.V);
  check_distribution(p0.data(), t.V, where, "initial distribution");
  t.contexts = 1;
  for (Index j = 0; j < t.n; ++j) t.contexts *= t.V;
  t.rows.resize(t.contexts, t.V);
  t.entropy.resize(static_cast<std::size_t>(t.contexts));
  std::vector<std::int32_t> ctx(static_cast<std::size_t>(t.n));
  for (Index c = 0; c < t.contexts; ++c) {
    decode_context(c, t.n, t.V, ctx.data());
    double* row = t.rows.row(c).data();
    model.transition_row(ctx, row);
    check_distribution(row, t.V, where, "row of context " + context_string(ctx));
    t.entropy[static_cast<std::size_t>(c)] = entropy_nats(row, t.V);
  }
  return t;
}

/// out = pi T on the full contexts: out[(c mod V^(n-1)) V + x] += pi[c] P(x | c).
inline void chain_step(const ChainTable& t, std::span<const double> pi, std::span<double> out) {
  std::fill(out.begin(), out.end(), 0.0);
  const Index keep = t.contexts / t.V;  // V^(n-1)
  for (Index c = 0; c < t.contexts; ++c) {
    const double w = pi[static_cast<std::size_t>(c)];
    if (w == 0) continue;
    double* o = out.data() + (c % keep) * t.V;
    const double* r = t.rows.row(c).data();
    for (Index x = 0; x < t.V; ++x) o[x] += w * r[x];
  }
}

}  // namespace detail

/// Stationary distribution, entropy rate and stationary unigram entropy of the chain.
/// InvalidArgument when V^(n+1) exceeds `limits`; DataError on rows that are not distributions;
/// NumericalError when pi is not unique (direct solve) or power iteration does not converge.
template <TokenChainModel M>
ChainStationary stationary_entropy(const M& model, const FloorLimits& limits = {}) {
  constexpr const char* kWhere = "stationary_entropy";
  const detail::ChainTable t = detail::chain_table(model, limits, kWhere);
  const Index m = t.contexts;
  ChainStationary out;
  auto apply = [&](std::span<const double> pi, std::span<double> next) {
    detail::chain_step(t, pi, next);
  };
  if (m <= limits.max_direct_contexts) {
    Mat<double> T = Mat<double>::Zero(m, m);  // (V^n, V^n)
    const Index keep = m / t.V;
    for (Index c = 0; c < m; ++c) T.row(c).segment((c % keep) * t.V, t.V) = t.rows.row(c);
    out.distribution = detail::gth_stationary(std::move(T), kWhere);
  } else {
    out.distribution = detail::power_stationary(m, apply, limits.power_tolerance,
                                                limits.max_power_iterations, out.residual, kWhere);
  }
  std::vector<double> next(static_cast<std::size_t>(m));
  apply(out.distribution, next);
  out.residual = detail::l1_distance(out.distribution, next);
  std::vector<double> unigram(static_cast<std::size_t>(t.V), 0.0);
  for (Index c = 0; c < m; ++c) {
    const double w = out.distribution[static_cast<std::size_t>(c)];
    out.entropy_rate += w * t.entropy[static_cast<std::size_t>(c)];
    unigram[static_cast<std::size_t>(c % t.V)] += w;
  }
  out.marginal_entropy = detail::entropy_nats(unigram.data(), t.V);
  return out;
}

/// The expected floor of the next-token loss over sequences of `length` >= 2 tokens.
/// Errors as `stationary_entropy`, and InvalidArgument for length < 2.
template <TokenChainModel M>
NextTokenFloor next_token_floor(const M& model, Index length, const FloorLimits& limits = {}) {
  constexpr const char* kWhere = "next_token_floor";
  require(length >= 2, kWhere, "sequence length", length, ">= 2 (one predicted token)");
  const detail::ChainTable t = detail::chain_table(model, limits, kWhere);
  const Index V = t.V, n = t.n, keep = t.contexts / V;
  const std::span<const double> p0 = model.initial_distribution();
  std::vector<double> p(p0.begin(), p0.end()), next, row(static_cast<std::size_t>(V));
  std::vector<double> unigram(static_cast<std::size_t>(V), 0.0);
  std::vector<std::int32_t> ctx(static_cast<std::size_t>(n));
  NextTokenFloor out;
  out.position_entropy.resize(static_cast<std::size_t>(length - 1));
  Index k = 1, contexts = V;  // p: law of c_i over V^k contexts of k tokens
  for (Index i = 1; i < length; ++i) {
    const bool last = i + 1 == length;
    const Index next_contexts = k < n ? contexts * V : contexts;
    if (!last) next.assign(static_cast<std::size_t>(next_contexts), 0.0);
    double e = 0;
    for (Index c = 0; c < contexts; ++c) {
      const double w = p[static_cast<std::size_t>(c)];
      if (w == 0) continue;
      const double* r;
      double h;
      if (k == n) {
        r = t.rows.row(c).data();
        h = t.entropy[static_cast<std::size_t>(c)];
      } else {  // a shorter context: its own row
        detail::decode_context(c, k, V, ctx.data());
        const std::span<const std::int32_t> short_ctx(ctx.data(), static_cast<std::size_t>(k));
        model.transition_row(short_ctx, row.data());
        detail::check_distribution(row.data(), V, kWhere,
                                   "row of context " + detail::context_string(short_ctx));
        r = row.data();
        h = detail::entropy_nats(r, V);
      }
      e += w * h;
      for (Index x = 0; x < V; ++x) unigram[static_cast<std::size_t>(x)] += w * r[x];
      if (!last) {
        double* o = next.data() + (k < n ? c : c % keep) * V;
        for (Index x = 0; x < V; ++x) o[x] += w * r[x];
      }
    }
    out.position_entropy[static_cast<std::size_t>(i - 1)] = e;
    out.loss += e;
    if (!last) {
      p.swap(next);
      contexts = next_contexts;
      if (k < n) ++k;
    }
  }
  const auto predicted = static_cast<double>(length - 1);
  out.loss /= predicted;
  for (double& q : unigram) q /= predicted;
  out.unigram_loss = detail::entropy_nats(unigram.data(), V);
  return out;
}

/// Stationary quantities of a `MarkovChain` (either sampling mode: the same rows).
template <SamplingPolicy Policy>
ChainStationary stationary_entropy(const MarkovChain<Policy>& chain,
                                   const FloorLimits& limits = {}) {
  return stationary_entropy(MarkovChainRows<Policy>(chain), limits);
}

/// The floor for sequences of the chain's own length L.
template <SamplingPolicy Policy>
NextTokenFloor next_token_floor(const MarkovChain<Policy>& chain, const FloorLimits& limits = {}) {
  return next_token_floor(MarkovChainRows<Policy>(chain), chain.length(), limits);
}

/// The floor for sequences of `length` tokens from the chain.
template <SamplingPolicy Policy>
NextTokenFloor next_token_floor(const MarkovChain<Policy>& chain, Index length,
                                const FloorLimits& limits = {}) {
  return next_token_floor(MarkovChainRows<Policy>(chain), length, limits);
}

}  // namespace synthrl
