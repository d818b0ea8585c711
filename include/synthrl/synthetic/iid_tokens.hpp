#pragma once
/// @file synthetic/iid_tokens.hpp
/// IID tokens (docs/reference.md 1.2).
///
///   uniform : p = [1/V] * V (the reference `--random` data, the paper's "IID")
///   softmax : p = softmax(default_rng(S0).random(V) / tau) (the MC's initial distribution)
/// Exact sampling: worker w of iteration itr draws its (B/W, L) block from
///   g = default_rng(S0 + itr W + w),  tokens = argmax g.multinomial(1, p, size=(B/W, L))
/// in row-major order. The one-hot (B/W, L, V) array numpy builds is never formed: each token
/// costs numpy's binomial draws only (detail/numpy_draws.hpp).
/// Row samplers (FastSampling or a user's policy, synthetic/sampling.hpp): sequence s draws from
/// Rng(S0 ^ tag, s): uniform by `below(V)`, softmax from the policy's row (FastSampling: an alias
/// table).

#include <cmath>
#include <cstdint>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/detail/numpy_draws.hpp"
#include "synthrl/synthetic/detail/threads.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/sampling.hpp"
#include "synthrl/synthetic/softmax.hpp"

namespace synthrl {

/// Distribution of the IID tokens.
enum class IidDistribution { uniform, softmax };

/// Parameters of the IID token source (defaults: the reference's IID run, with W=8).
struct IidTokensConfig {
  Index states = 100;        ///< V
  Index length = 1024;       ///< L
  Index batch = 256;         ///< B, sequences per iteration (a multiple of streams)
  Index streams = 8;         ///< W (the reference IID run used 32 workers, batch 1024)
  std::uint64_t seed = 666;  ///< S0
  IidDistribution distribution = IidDistribution::uniform;
  double temperature = 1.0;  ///< softmax distribution only
  int threads = 1;
};

/// IID token source.
/// @tparam Policy  SamplingPolicy: `ExactSampling`, `FastSampling` or a user's RowSampler
template <SamplingPolicy Policy = ExactSampling>
class IidTokens {
  static constexpr std::uint64_t kFastTag = 0x696964ULL;  // "iid"
  static constexpr bool kExact = kReferenceSampling<Policy>;

 public:
  explicit IidTokens(const IidTokensConfig& cfg) : cfg_(cfg) {
    const char* where = "IidTokens::IidTokens";
    require(cfg.states >= 1 && cfg.states <= std::numeric_limits<std::int32_t>::max(), where,
            "states", cfg.states, "in [1, 2^31-1]");
    require(cfg.length >= 1, where, "length", cfg.length, ">= 1");
    require(cfg.streams >= 1, where, "streams", cfg.streams, ">= 1");
    require(cfg.batch >= 1 && cfg.batch % cfg.streams == 0, where, "batch", cfg.batch,
            "a positive multiple of streams (" + std::to_string(cfg.streams) + ")");
    require(cfg.threads >= 1, where, "threads", cfg.threads, ">= 1");
    const Index V = cfg.states;
    p_.assign(static_cast<std::size_t>(V), 1.0 / static_cast<double>(V));
    if (cfg.distribution == IidDistribution::softmax) {
      check_positive(where, "temperature", cfg.temperature);
      const std::uint64_t s0 = cfg.seed;
      detail::seeded_softmax_row(std::span<const std::uint64_t>(&s0, 1), V, cfg.temperature,
                                 p_.data());
    }
    row_.resize(p_.size());
    if constexpr (kExact)
      detail::multinomial_conditionals(p_.data(), row_.data(), V);
    else
      Policy::build(p_.data(), V, row_.data());
  }

  const IidTokensConfig& config() const { return cfg_; }
  Index states() const { return cfg_.states; }
  Index length() const { return cfg_.length; }
  /// The token distribution. (V,)
  const std::vector<double>& distribution() const { return p_; }

  /// Iteration `itr`: B sequences, worker blocks in worker order. out: (B, L)
  void generate_iteration(Index itr, Eigen::Ref<TokenMat> out) {
    check_shape("IidTokens::generate_iteration", "out", out, cfg_.batch, cfg_.length);
    require(itr >= 0, "IidTokens::generate_iteration", "iteration", itr, ">= 0");
    const Index W = cfg_.streams, Bw = cfg_.batch / W, V = cfg_.states, L = cfg_.length;
    const Index units = kExact ? W : cfg_.batch;
    auto work = [&](int thread) {
      for (Index u = thread; u < units; u += cfg_.threads) {
        if constexpr (kExact) {
          np::Generator g(cfg_.seed + static_cast<std::uint64_t>(itr * W + u));
          Pcg64& bits = g.bit_generator();
          for (Index b = 0; b < Bw; ++b)
            for (Index l = 0; l < L; ++l)
              out(u * Bw + b, l) = detail::multinomial1(row_.data(), V, bits);
        } else {
          Rng rng(cfg_.seed ^ kFastTag, static_cast<std::uint64_t>(itr * cfg_.batch + u));
          const auto v = static_cast<std::uint64_t>(V);
          std::int32_t* x = &out(u, 0);
          if (cfg_.distribution == IidDistribution::uniform)
            for (Index l = 0; l < L; ++l) x[l] = static_cast<std::int32_t>(rng.below(v));
          else
            for (Index l = 0; l < L; ++l) x[l] = Policy::draw(row_.data(), V, rng);
        }
      }
    };
    detail::run_threads(cfg_.threads, units, work);
  }

  /// Streaming: fills out.rows() sequences, continuing where the last call stopped. out: (N, L)
  void next(Eigen::Ref<TokenMat> out) {
    check_cols("IidTokens::next", "out", out, cfg_.length);
    if (buffer_.rows() != cfg_.batch) buffer_.resize(cfg_.batch, cfg_.length);
    for (Index r = 0; r < out.rows(); ++r, ++position_) {
      const Index itr = position_ / cfg_.batch;
      if (buffered_ != itr) {
        generate_iteration(itr, buffer_);
        buffered_ = itr;
      }
      out.row(r) = buffer_.row(position_ % cfg_.batch);
    }
  }
  void seek(Index sequence) {
    require(sequence >= 0, "IidTokens::seek", "sequence", sequence, ">= 0");
    position_ = sequence;
  }
  Index position() const { return position_; }

 private:
  IidTokensConfig cfg_;
  std::vector<double> p_;              // (V,)
  std::vector<RowEntry<Policy>> row_;  // (V,) exact: multinomial conditionals; else the row
  TokenMat buffer_;                    // (B, L)
  Index buffered_ = -1, position_ = 0;
};

}  // namespace synthrl
