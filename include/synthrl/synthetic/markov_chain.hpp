#pragma once
/// @file synthetic/markov_chain.hpp
/// The n-step Markov chain of the DT experiments (docs/reference.md 1.1), tokens in [0, V).
///
/// Distribution (identical in both sampling modes):
///   context at step t: c = (x_{t-k}, .., x_{t-1}), k = min(t, n), oldest first
///   P(. | c)  = softmax(default_rng([c_1+1+S0, .., c_k+1+S0]).random(V) / tau)    (float64)
///   P0        = softmax(default_rng(S0).random(V) / tau)                          (x_0)
/// Exact sampling (`ExactSampling`, bit-identical to the reference):
///   B sequences per iteration, W workers of B/W sequences each; output sequence k of an
///   iteration is sequence k mod (B/W) of worker floor(k / (B/W)).
///   Before step i worker w uses g = default_rng(S0 + itr L W + W i + w):
///     i = 0 : x_0 of its B/W sequences = g.choice(V, size=B/W, p=P0)
///     i >= 1: x_i = argmax g.multinomial(1, P(.|c)) row by row (detail/numpy_draws.hpp)
///   Rows are stored as multinomial conditionals (8 bytes per entry) in a RowStore.
/// Row samplers (`FastSampling` or a user's policy, synthetic/sampling.hpp; same distributions,
/// NOT bit-identical to the reference):
///   sequence s (global index itr B + k) draws from its own stream Rng(S0 ^ kFastTag, s) with
///   the policy's rows (FastSampling: alias tables), so the data depend on S0 only (not on W or the
///   thread count). When the rows do not fit the budget (V = 100,000) and tau >= 0.05, rows are
///   never built: with u_j the j-th double of the row's PCG64 stream (`advance(j)`, O(log V)), draw
///   j uniformly and accept it with probability exp((u_j - 1) / tau) <= 1; accepted j follow
///   softmax(u / tau) exactly, with 1 / (tau (1 - e^{-1/tau})) tries on average (1.6 at tau = 1)
///   and O(V) memory for n = 1.
/// Both modes split the work over `threads` std::threads; the output never depends on it.
///
/// Memory: one row is V entries of 8 bytes. n = 1: V = 100 -> 80 KB, V = 1,000 -> 8 MB,
/// V = 10,000 -> 800 MB (dense under the default 1 GiB budget), V = 100,000 -> a cache of
/// `cache_bytes` (the full table would be 80 GB), where nearly every token rebuilds its row:
/// O(V) work per token, as in the reference.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/detail/numpy_draws.hpp"
#include "synthrl/synthetic/detail/threads.hpp"
#include "synthrl/synthetic/row_store.hpp"
#include "synthrl/synthetic/sampling.hpp"
#include "synthrl/synthetic/softmax.hpp"

namespace synthrl {

/// Parameters of the Markov chain (defaults: the paper's main setting and the reference driver).
struct MarkovChainConfig {
  Index states = 100;        ///< V, number of tokens
  Index order = 1;           ///< n, number of previous tokens the next one depends on
  double temperature = 1.0;  ///< tau of the softmax
  std::uint64_t seed = 666;  ///< S0
  Index length = 1024;       ///< L, tokens per sequence
  Index batch = 256;         ///< B, sequences per iteration (a multiple of streams)
  Index streams = 8;         ///< W, reference worker processes (the data depend on it)
  std::size_t cache_bytes = std::size_t{1} << 30;  ///< row memory budget
  int threads = 1;  ///< worker threads (output does not depend on it)
};

namespace detail {
inline void validate(const MarkovChainConfig& c, const char* where) {
  require(c.states >= 1 && c.states <= std::numeric_limits<std::int32_t>::max(), where, "states",
          c.states, "in [1, 2^31-1]");
  require(c.order >= 1, where, "order", c.order, ">= 1");
  check_positive(where, "temperature", c.temperature);
  require(std::isfinite(c.temperature), where, "temperature", c.temperature, "finite");
  require(c.length >= 1 && c.length <= std::numeric_limits<std::int32_t>::max(), where, "length",
          c.length, "in [1, 2^31-1]");
  require(c.streams >= 1, where, "streams", c.streams, ">= 1");
  require(c.batch >= 1 && c.batch % c.streams == 0, where, "batch", c.batch,
          "a positive multiple of streams (" + std::to_string(c.streams) + ")");
  require(c.threads >= 1, where, "threads", c.threads, ">= 1");
}

/// p = softmax(default_rng(entropy).random(V) / tau) into `p[0..V)`.
inline void seeded_softmax_row(std::span<const std::uint64_t> entropy, Index V, double tau,
                               double* p) {
  np::Generator g(entropy);
  g.random(p, V);
  softmax_numpy(p, V, tau);
}

/// The seed words of the row of context ctx[0..k): c + 1 + seed for each token c (the row
/// generator is default_rng(words)). Holds up to 8 words inline; not copyable (words() views it).
class ContextEntropy {
 public:
  ContextEntropy(const std::int32_t* ctx, Index k, std::uint64_t seed) {
    std::uint64_t* e = small_.data();
    if (k > static_cast<Index>(small_.size())) {
      big_.resize(static_cast<std::size_t>(k));
      e = big_.data();
    }
    for (Index i = 0; i < k; ++i) e[i] = static_cast<std::uint64_t>(ctx[i]) + 1 + seed;
    words_ = std::span<const std::uint64_t>(e, static_cast<std::size_t>(k));
  }
  ContextEntropy(const ContextEntropy&) = delete;
  ContextEntropy& operator=(const ContextEntropy&) = delete;
  std::span<const std::uint64_t> words() const { return words_; }

 private:
  std::array<std::uint64_t, 8> small_{};
  std::vector<std::uint64_t> big_;
  std::span<const std::uint64_t> words_;
};
}  // namespace detail

/// n-step Markov chain token source.
/// @tparam Policy  SamplingPolicy: `ExactSampling` (reference bits), `FastSampling` or a user's
///                 RowSampler (synthetic/sampling.hpp)
template <SamplingPolicy Policy = ExactSampling>
class MarkovChain {
  static constexpr std::uint64_t kFastTag = 0x6D61726B6F76ULL;  // "markov"
  static constexpr bool kExact = kReferenceSampling<Policy>;
  using Entry = RowEntry<Policy>;

  struct Builder {
    Index V;
    double tau;
    std::uint64_t S0;
    void operator()(const std::int32_t* ctx, Index k, Entry* row) const {
      std::vector<double> p(static_cast<std::size_t>(V));
      detail::seeded_softmax_row(detail::ContextEntropy(ctx, k, S0).words(), V, tau, p.data());
      if constexpr (kExact)
        detail::multinomial_conditionals(p.data(), row, V);
      else
        Policy::build(p.data(), V, row);
    }
  };

 public:
  /// Validates the configuration and builds the initial distribution (and, when they fit the
  /// budget, every transition row).
  explicit MarkovChain(const MarkovChainConfig& cfg)
      : cfg_((detail::validate(cfg, "MarkovChain::MarkovChain"), cfg)),
        rows_(cfg.states, cfg.order, cfg.cache_bytes, cfg.threads,
              Builder{cfg.states, cfg.temperature, cfg.seed}) {
    const Index V = cfg_.states;
    p0_.resize(static_cast<std::size_t>(V));
    const std::uint64_t s0 = cfg_.seed;
    detail::seeded_softmax_row(std::span<const std::uint64_t>(&s0, 1), V, cfg_.temperature,
                               p0_.data());
    if constexpr (kExact) {
      cdf0_.resize(p0_.size());
      detail::choice_cdf(p0_.data(), cdf0_.data(), V);
    } else {
      row0_.resize(p0_.size());
      Policy::build(p0_.data(), V, row0_.data());
      // Rejection sampling needs only each first-order context's seeded stream (48 B each).
      if (use_rejection() &&
          static_cast<double>(V) * sizeof(Pcg64) <= static_cast<double>(cfg_.cache_bytes)) {
        streams1_.reserve(static_cast<std::size_t>(V));
        for (std::int32_t c = 0; c < V; ++c) streams1_.push_back(row_stream(&c, 1));
      }
    }
  }

  const MarkovChainConfig& config() const { return cfg_; }
  Index states() const { return cfg_.states; }
  Index length() const { return cfg_.length; }
  /// Initial distribution P0. (V,)
  const std::vector<double>& initial_distribution() const { return p0_; }
  /// P(. | ctx) for a context of 1..n tokens (oldest first). p: (V,)
  void transition_row(std::span<const std::int32_t> ctx, double* p) const {
    require<InvalidArgument>(!ctx.empty() && static_cast<Index>(ctx.size()) <= cfg_.order,
                             "MarkovChain::transition_row", "context length", ctx.size(),
                             "in [1, order]");
    std::vector<std::uint64_t> e(ctx.size());
    for (std::size_t i = 0; i < ctx.size(); ++i) {
      require<OutOfRange>(ctx[i] >= 0 && ctx[i] < cfg_.states, "MarkovChain::transition_row",
                          "token", ctx[i], "in [0, states)");
      e[i] = static_cast<std::uint64_t>(ctx[i]) + 1 + cfg_.seed;
    }
    detail::seeded_softmax_row(e, cfg_.states, cfg_.temperature, p);
  }
  /// Bytes held by the transition rows (fast rejection mode: by the seeded row streams).
  std::size_t row_bytes() const {
    if constexpr (!kExact)
      if (use_rejection()) return streams1_.size() * sizeof(Pcg64);
    return rows_.bytes();
  }
  bool rows_dense() const { return rows_.dense(); }

  /// Iteration `itr` (B sequences, worker chunks in worker order). out: (B, L)
  void generate_iteration(Index itr, Eigen::Ref<TokenMat> out) {
    check_shape("MarkovChain::generate_iteration", "out", out, cfg_.batch, cfg_.length);
    require(itr >= 0, "MarkovChain::generate_iteration", "iteration", itr, ">= 0");
    const Index W = cfg_.streams, Bw = cfg_.batch / W;
    const Index units = kExact ? W : (cfg_.batch + kGroup - 1) / kGroup;
    auto work = [&](int thread) {
      for (Index u = thread; u < units; u += cfg_.threads) {
        if constexpr (kExact) {
          exact_worker(itr, u, out, u * Bw, Bw, thread);
        } else {
          const Index r0 = u * kGroup, m = std::min(kGroup, cfg_.batch - r0);
          if (m == kGroup && cfg_.order == 1 && rows_.dense()) {
            fast_group(itr * cfg_.batch + r0, out, r0, thread);
          } else {
            for (Index r = r0; r < r0 + m; ++r) fast_sequence(itr * cfg_.batch + r, out, r, thread);
          }
        }
      }
    };
    detail::run_threads(cfg_.threads, units, work);
  }

  /// Streaming: fills out.rows() sequences, continuing where the last call stopped. out: (N, L)
  void next(Eigen::Ref<TokenMat> out) {
    check_cols("MarkovChain::next", "out", out, cfg_.length);
    if (buffer_.rows() != cfg_.batch) buffer_.resize(cfg_.batch, cfg_.length);
    for (Index r = 0; r < out.rows(); ++r, ++position_) {
      const Index itr = position_ / cfg_.batch, k = position_ % cfg_.batch;
      if (buffered_ != itr) {
        generate_iteration(itr, buffer_);
        buffered_ = itr;
      }
      out.row(r) = buffer_.row(k);
    }
  }
  /// Next call of `next()` starts at sequence `sequence` (0-based, over all iterations).
  void seek(Index sequence) {
    require(sequence >= 0, "MarkovChain::seek", "sequence", sequence, ">= 0");
    position_ = sequence;
  }
  Index position() const { return position_; }

 private:
  void exact_worker(Index itr, Index w, Eigen::Ref<TokenMat>& out, Index row0, Index Bw,
                    int thread) {
    const Index V = cfg_.states, L = cfg_.length, W = cfg_.streams, n = cfg_.order;
    const auto base = cfg_.seed + static_cast<std::uint64_t>(itr) * static_cast<std::uint64_t>(L) *
                                      static_cast<std::uint64_t>(W);
    np::Generator g(base + static_cast<std::uint64_t>(w));
    for (Index b = 0; b < Bw; ++b)
      out(row0 + b, 0) = detail::searchsorted_right(cdf0_.data(), V, g.random());
    for (Index i = 1; i < L; ++i) {
      g.reseed(base + static_cast<std::uint64_t>(W) * static_cast<std::uint64_t>(i) +
               static_cast<std::uint64_t>(w));
      Pcg64& bits = g.bit_generator();
      const Index k = std::min(i, n);
      for (Index b = 0; b < Bw; ++b) {
        const std::int32_t* ctx = &out(row0 + b, i - k);
        out(row0 + b, i) = detail::multinomial1(rows_.get(ctx, k, thread), V, bits);
      }
    }
  }

  static constexpr Index kGroup = 4;  // fast mode: sequences sampled in lock-step (latency hiding)

  // kGroup sequences s0.. of a dense first-order chain, interleaved; identical to
  // fast_sequence() on each of them.
  void fast_group(Index s0, Eigen::Ref<TokenMat>& out, Index row0, int thread) {
    const Index L = cfg_.length, V = cfg_.states;
    Rng rng[kGroup];
    std::int32_t* x[kGroup];
    for (Index g = 0; g < kGroup; ++g) {
      rng[g] = Rng(cfg_.seed ^ kFastTag, static_cast<std::uint64_t>(s0 + g));
      x[g] = &out(row0 + g, 0);
      x[g][0] = Policy::draw(row0_.data(), V, rng[g]);
    }
    const Entry* rows = rows_.get(x[0], 1, thread) - static_cast<Index>(x[0][0]) * V;
    for (Index i = 1; i < L; ++i)
      for (Index g = 0; g < kGroup; ++g)
        x[g][i] = Policy::draw(rows + static_cast<Index>(x[g][i - 1]) * V, V, rng[g]);
  }

  /// The row stream of context ctx[0..k): default_rng([c + 1 + S0 ...]) before any draw.
  Pcg64 row_stream(const std::int32_t* ctx, Index k) const {
    np::Generator g(detail::ContextEntropy(ctx, k, cfg_.seed).words());
    return g.bit_generator();
  }
  /// One rejection draw from softmax(u / tau) of the row stream `base`.
  std::int32_t rejection_draw(const Pcg64& base, Rng& rng) const {
    const auto V = static_cast<std::uint64_t>(cfg_.states);
    const double inv_tau = 1.0 / cfg_.temperature;
    for (;;) {
      const std::uint64_t j = rng.below(V);
      Pcg64 g = base;
      g.advance(j);
      const double u = g.next_double();
      if (rng.uniform() < std::exp((u - 1.0) * inv_tau)) return static_cast<std::int32_t>(j);
    }
  }
  bool use_rejection() const { return !rows_.dense() && cfg_.temperature >= 0.05; }

  void fast_sequence(Index s, Eigen::Ref<TokenMat>& out, Index row, int thread) {
    const Index L = cfg_.length, n = cfg_.order, V = cfg_.states;
    Rng rng(cfg_.seed ^ kFastTag, static_cast<std::uint64_t>(s));
    std::int32_t* x = &out(row, 0);
    x[0] = Policy::draw(row0_.data(), V, rng);
    if (use_rejection()) {
      for (Index i = 1; i < L; ++i) {
        const Index k = std::min(i, n);
        if (k == 1 && !streams1_.empty())
          x[i] = rejection_draw(streams1_[static_cast<std::size_t>(x[i - 1])], rng);
        else
          x[i] = rejection_draw(row_stream(x + i - k, k), rng);
      }
      return;
    }
    if (n == 1 && rows_.dense()) {
      const Entry* rows = rows_.get(x, 1, thread) - static_cast<Index>(x[0]) * V;
      for (Index i = 1; i < L; ++i)
        x[i] = Policy::draw(rows + static_cast<Index>(x[i - 1]) * V, V, rng);
      return;
    }
    for (Index i = 1; i < L; ++i) {
      const Index k = std::min(i, n);
      x[i] = Policy::draw(rows_.get(x + i - k, k, thread), V, rng);
    }
  }

  MarkovChainConfig cfg_;
  RowStore<Entry, Builder> rows_;
  std::vector<double> p0_, cdf0_;  // (V,)
  std::vector<Entry> row0_;        // (V,) row samplers: the row of P0
  std::vector<Pcg64> streams1_;    // (V,) fast rejection mode: seeded row streams, n = 1
  TokenMat buffer_;                // (B, L) current iteration for next()
  Index buffered_ = -1, position_ = 0;
};

}  // namespace synthrl
