#pragma once
/// @file synthetic/mdp.hpp
/// The synthetic MDP of the CQL experiments (docs/reference.md 4): J trajectories of T steps,
/// (state, action, next_state) ids, no rewards.
///
/// Distributions (float32 torch softmax, see softmax.hpp):
///   pi(.|s)   = softmax(float32(RandomState(s).rand(A) / tau_pi))
///   P(.|s, a) = softmax(float32(RandomState(888 s + 777 a).rand(S) / tau_T))
///   tau = inf gives the uniform distribution (numpy `choice(n)` with p=None, i.e. randint(n)).
/// Exact sampling (legacy numpy, the global RNG reseeded before every draw):
///   s_0       : seed(J) (fixed start, the paper's) or seed(j) (random start), randint(S)
///   a_t       : seed(42 + 1000 j + 333 t),  choice(A, p=pi(.|s_t))
///   s_{t+1}   : seed(666 + 1000 j + 333 t), choice(S, p=P(.|s_t, a_t))
///   choice(n, p) = searchsorted(cdf, U, 'right'), cdf = cumsum(float64(p)) / cdf[-1], one U.
///   Rows are cached as float64 cdfs; each reseed computes only the MT words the two draws need
///   (core/mt19937.hpp, lazy first block).
/// Row samplers (FastSampling: alias tables, or a user's policy, synthetic/sampling.hpp): the same
/// rows in the policy's form, trajectory j drawing from Rng(seed ^ tag, j).
///
/// Memory: policy rows S*A*8 bytes, transition rows S*A*S*8 bytes (S = A = 100: 8 MB), kept
/// within `cache_bytes`; larger tables become per-thread caches of visited rows.

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/detail/mt_prefix.hpp"
#include "synthrl/synthetic/detail/numpy_draws.hpp"
#include "synthrl/synthetic/detail/threads.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/row_store.hpp"
#include "synthrl/synthetic/sampling.hpp"
#include "synthrl/synthetic/softmax.hpp"

namespace synthrl {

/// Start state of each trajectory.
enum class MdpStart {
  fixed,   ///< seed(J), randint(S): every trajectory starts from the same state (the paper's)
  random,  ///< seed(j), randint(S)
};

/// Parameters of the synthetic MDP (defaults: the paper's main setting).
struct MdpConfig {
  Index states = 100;                   ///< S
  Index actions = 100;                  ///< A
  double policy_temperature = 1.0;      ///< tau_pi (inf: uniform)
  double transition_temperature = 1.0;  ///< tau_T (inf: uniform)
  Index trajectories = 1000;            ///< J
  Index length = 1000;                  ///< T, steps per trajectory
  MdpStart start = MdpStart::fixed;
  std::uint64_t seed = 0;  ///< only the fast mode uses it (the exact seeds are fixed formulas)
  std::size_t cache_bytes = std::size_t{1} << 30;  ///< row memory budget
  int threads = 1;                                 ///< output does not depend on it
};

namespace detail {
/// The numpy seed of transition row (s, a): 888 s + 777 a.
inline constexpr Index kRowSeedPerState = 888;
inline constexpr Index kRowSeedPerAction = 777;

inline void validate(const MdpConfig& c, const char* where) {
  constexpr double kU32 = 4294967295.0;
  require(c.states >= 1, where, "states", c.states, ">= 1");
  require(c.actions >= 1, where, "actions", c.actions, ">= 1");
  require(c.trajectories >= 1, where, "trajectories", c.trajectories, ">= 1");
  require(c.length >= 1, where, "length", c.length, ">= 1");
  require(c.policy_temperature > 0, where, "policy_temperature", c.policy_temperature,
          "> 0 (inf for uniform)");
  require(c.transition_temperature > 0, where, "transition_temperature", c.transition_temperature,
          "> 0 (inf for uniform)");
  require(c.threads >= 1, where, "threads", c.threads, ">= 1");
  // numpy seeds must fit in 32 bits.
  const double row_seed =
      static_cast<double>(kRowSeedPerState) * static_cast<double>(c.states - 1) +
      static_cast<double>(kRowSeedPerAction) * static_cast<double>(c.actions - 1);
  require(row_seed <= kU32, where, "888 (states-1) + 777 (actions-1)", row_seed,
          "<= 2^32-1 (a numpy seed)");
  const double draw_seed = 666.0 + 1000.0 * static_cast<double>(c.trajectories - 1) +
                           333.0 * static_cast<double>(c.length - 1);
  require(draw_seed <= kU32, where, "666 + 1000 (trajectories-1) + 333 (length-1)", draw_seed,
          "<= 2^32-1 (a numpy seed)");
  require(static_cast<double>(c.trajectories) * static_cast<double>(c.length) <=
              static_cast<double>(std::numeric_limits<std::int32_t>::max()),
          where, "trajectories * length", static_cast<double>(c.trajectories) * c.length,
          "<= 2^31-1");
}

/// numpy choice(n, p=float32 row) tables from the torch softmax of RandomState(seed).rand(n).
/// cdf: (n,) float64
inline void mdp_row_cdf(std::uint32_t seed, Index n, double tau, double* cdf, const char* where) {
  std::vector<double> u(static_cast<std::size_t>(n));
  std::vector<float> p(static_cast<std::size_t>(n));
  np::RandomState rs(seed);
  rs.rand(u.data(), n);
  softmax_torch_f32(u.data(), p.data(), n, tau);
  for (Index j = 0; j < n; ++j) u[static_cast<std::size_t>(j)] = p[static_cast<std::size_t>(j)];
  const double s = np::detail::kahan_sum(u.data(), n);
  if (!(std::abs(s - 1.0) <= 3.4526698300124393e-04))  // sqrt(float32 eps), numpy's atol
    fail<DataError>(where, "probabilities do not sum to 1", s, "1 +- sqrt(eps32)");
  choice_cdf(u.data(), cdf, n);
}
}  // namespace detail

/// Synthetic MDP transition source.
/// @tparam Policy  SamplingPolicy: `ExactSampling` (reference bits), `FastSampling` or a user's
///                 RowSampler (synthetic/sampling.hpp)
template <SamplingPolicy Policy = ExactSampling>
class SyntheticMdp {
  static constexpr std::uint64_t kFastTag = 0x6D6470ULL;  // "mdp"
  static constexpr bool kExact = kReferenceSampling<Policy>;
  using Entry = RowEntry<Policy>;

  struct Builder {
    Index n;           // row length
    Index mult_s = 1;  // seed = mult_s * (id / div) + mult_a * (id % div)
    Index mult_a = 0;
    Index div = 1;
    double tau;
    void operator()(const std::int32_t* ctx, Index, Entry* row) const {
      const Index id = ctx[0];
      const auto seed = static_cast<std::uint32_t>(mult_s * (id / div) + mult_a * (id % div));
      if constexpr (kExact) {
        detail::mdp_row_cdf(seed, n, tau, row, "SyntheticMdp::row");
      } else {
        std::vector<double> cdf(static_cast<std::size_t>(n)), p(cdf.size());
        detail::mdp_row_cdf(seed, n, tau, cdf.data(), "SyntheticMdp::row");
        for (Index j = 0; j < n; ++j)
          p[static_cast<std::size_t>(j)] =
              cdf[static_cast<std::size_t>(j)] - (j ? cdf[static_cast<std::size_t>(j - 1)] : 0.0);
        Policy::build(p.data(), n, row);
      }
    }
  };

 public:
  /// Validates the configuration and builds the rows that fit the memory budget.
  explicit SyntheticMdp(const MdpConfig& cfg)
      : cfg_((detail::validate(cfg, "SyntheticMdp::SyntheticMdp"), cfg)),
        policy_(cfg.actions, cfg.states, 1,
                std::isinf(cfg.policy_temperature) ? 0 : cfg.cache_bytes / 8, cfg.threads,
                Builder{cfg.actions, 1, 0, 1, cfg.policy_temperature}),
        transition_(
            cfg.states, cfg.states * cfg.actions, 1,
            std::isinf(cfg.transition_temperature) ? 0 : cfg.cache_bytes - cfg.cache_bytes / 8,
            cfg.threads,
            Builder{cfg.states, detail::kRowSeedPerState, detail::kRowSeedPerAction, cfg.actions,
                    cfg.transition_temperature}) {}

  const MdpConfig& config() const { return cfg_; }
  Index state_count() const { return cfg_.states; }
  Index action_count() const { return cfg_.actions; }
  /// Transitions in the whole data set (J * T).
  Index size() const { return cfg_.trajectories * cfg_.length; }

  /// Trajectories [first, first + count), trajectory-major, step-minor. s, a, s2: (count * T,)
  void generate(Index first, Index count, std::span<std::int32_t> s, std::span<std::int32_t> a,
                std::span<std::int32_t> s2) {
    const char* where = "SyntheticMdp::generate";
    require(first >= 0 && count >= 0 && first + count <= cfg_.trajectories, where,
            "trajectory range end", first + count,
            "<= trajectories (" + std::to_string(cfg_.trajectories) + ")");
    const auto need = static_cast<std::size_t>(count * cfg_.length);
    require(s.size() >= need && a.size() >= need && s2.size() >= need, where, "buffer size",
            std::min({s.size(), a.size(), s2.size()}), need);
    auto work = [&](int thread) {
      for (Index j = first + thread; j < first + count; j += cfg_.threads) {
        const auto off = static_cast<std::size_t>((j - first) * cfg_.length);
        trajectory(j, s.data() + off, a.data() + off, s2.data() + off, thread);
      }
    };
    detail::run_threads(cfg_.threads, count, work);
  }

  /// Streaming: the next `s.size()` transitions (wrapping around after the last trajectory).
  void next(std::span<std::int32_t> s, std::span<std::int32_t> a, std::span<std::int32_t> s2) {
    require(a.size() == s.size() && s2.size() == s.size(), "SyntheticMdp::next", "buffer sizes",
            a.size(), s.size());
    const Index T = cfg_.length;
    if (buf_s_.size() != static_cast<std::size_t>(T)) {
      buf_s_.resize(static_cast<std::size_t>(T));
      buf_a_.resize(buf_s_.size());
      buf_s2_.resize(buf_s_.size());
    }
    for (std::size_t i = 0; i < s.size(); ++i, ++position_) {
      const Index j = (position_ / T) % cfg_.trajectories, t = position_ % T;
      if (buffered_ != j) {
        trajectory(j, buf_s_.data(), buf_a_.data(), buf_s2_.data(), 0);
        buffered_ = j;
      }
      s[i] = buf_s_[static_cast<std::size_t>(t)];
      a[i] = buf_a_[static_cast<std::size_t>(t)];
      s2[i] = buf_s2_[static_cast<std::size_t>(t)];
    }
  }
  /// Next call of `next()` starts at transition `index`.
  void seek(Index index) {
    require(index >= 0, "SyntheticMdp::seek", "index", index, ">= 0");
    position_ = index;
  }

  /// pi(.|s) as float64 (from the float32 row). p: (A,)
  void policy_row(std::int32_t state, double* p) const {
    row_probs(static_cast<std::uint32_t>(check_state(state)), cfg_.actions, cfg_.policy_temperature,
              p);
  }
  /// P(.|s, a) as float64. p: (S,)
  void transition_row(std::int32_t state, std::int32_t action, double* p) const {
    require<OutOfRange>(action >= 0 && action < cfg_.actions, "SyntheticMdp::transition_row",
                        "action", action, "in [0, actions)");
    row_probs(static_cast<std::uint32_t>(detail::kRowSeedPerState * check_state(state) +
                                         detail::kRowSeedPerAction * Index{action}),
              cfg_.states, cfg_.transition_temperature, p);
  }
  /// Bytes held by cached rows.
  std::size_t row_bytes() const { return policy_.bytes() + transition_.bytes(); }

 private:
  Index check_state(std::int32_t s) const {
    require<OutOfRange>(s >= 0 && s < cfg_.states, "SyntheticMdp::row", "state", s,
                        "in [0, states)");
    return s;
  }
  static void row_probs(std::uint32_t seed, Index n, double tau, double* p) {
    if (std::isinf(tau)) {
      for (Index j = 0; j < n; ++j) p[j] = 1.0 / static_cast<double>(n);
      return;
    }
    std::vector<double> u(static_cast<std::size_t>(n));
    std::vector<float> f(u.size());
    np::RandomState rs(seed);
    rs.rand(u.data(), n);
    softmax_torch_f32(u.data(), f.data(), n, tau);
    for (Index j = 0; j < n; ++j) p[j] = f[static_cast<std::size_t>(j)];
  }

  std::int32_t start_state(Index j) const {
    np::RandomState rs(
        static_cast<std::uint32_t>(cfg_.start == MdpStart::fixed ? cfg_.trajectories : j));
    return static_cast<std::int32_t>(rs.randint(cfg_.states));
  }

  void trajectory(Index j, std::int32_t* S, std::int32_t* A, std::int32_t* S2, int thread) {
    const Index T = cfg_.length, nS = cfg_.states, nA = cfg_.actions;
    const bool upi = std::isinf(cfg_.policy_temperature);
    const bool utr = std::isinf(cfg_.transition_temperature);
    std::int32_t s = start_state(j);
    if constexpr (kExact) {
      // The draws depend only on (j, t): all uniforms of the trajectory first (batched).
      std::vector<std::uint32_t> seeds(static_cast<std::size_t>(2 * T));
      std::vector<double> u(seeds.size());
      for (Index t = 0; t < T; ++t) {
        seeds[static_cast<std::size_t>(t)] = static_cast<std::uint32_t>(42 + 1000 * j + 333 * t);
        seeds[static_cast<std::size_t>(T + t)] =
            static_cast<std::uint32_t>(666 + 1000 * j + 333 * t);
      }
      if (!upi || !utr) detail::mt_first_doubles(seeds.data(), u.data(), 2 * T);
      np::RandomState rs(0);
      for (Index t = 0; t < T; ++t) {
        std::int32_t ctx = s;
        std::int32_t a;
        if (upi) {
          rs.seed(seeds[static_cast<std::size_t>(t)]);
          a = static_cast<std::int32_t>(rs.choice(nA));
        } else {
          a = detail::searchsorted_right(policy_.get(&ctx, 1, thread), nA,
                                         u[static_cast<std::size_t>(t)]);
        }
        ctx = static_cast<std::int32_t>(Index{s} * nA + a);
        std::int32_t s2;
        if (utr) {
          rs.seed(seeds[static_cast<std::size_t>(T + t)]);
          s2 = static_cast<std::int32_t>(rs.choice(nS));
        } else {
          s2 = detail::searchsorted_right(transition_.get(&ctx, 1, thread), nS,
                                          u[static_cast<std::size_t>(T + t)]);
        }
        S[t] = s;
        A[t] = a;
        S2[t] = s2;
        s = s2;
      }
    } else {
      Rng rng(cfg_.seed ^ kFastTag, static_cast<std::uint64_t>(j));
      for (Index t = 0; t < T; ++t) {
        std::int32_t ctx = s;
        const std::int32_t a =
            upi ? static_cast<std::int32_t>(rng.below(static_cast<std::uint64_t>(nA)))
                : Policy::draw(policy_.get(&ctx, 1, thread), nA, rng);
        ctx = static_cast<std::int32_t>(Index{s} * nA + a);
        const std::int32_t s2 =
            utr ? static_cast<std::int32_t>(rng.below(static_cast<std::uint64_t>(nS)))
                : Policy::draw(transition_.get(&ctx, 1, thread), nS, rng);
        S[t] = s;
        A[t] = a;
        S2[t] = s2;
        s = s2;
      }
    }
  }

  MdpConfig cfg_;
  RowStore<Entry, Builder> policy_;                   // (S rows, A)
  RowStore<Entry, Builder> transition_;               // (S*A rows, S)
  std::vector<std::int32_t> buf_s_, buf_a_, buf_s2_;  // (T,) trajectory for next()
  Index buffered_ = -1, position_ = 0;
};

}  // namespace synthrl
