#pragma once
/// @file synthetic/sampling.hpp
/// Sampling policies of the synthetic generators (MarkovChain, IidTokens, SyntheticMdp,
/// IidTransitions): how a row of probabilities is stored and drawn from.
///
///   ExactSampling   the reference's numpy/torch draws, bit for bit. Each generator implements
///                   its reference layout itself (docs/reference.md 1.1-1.3): it is not a row
///                   sampler and cannot be extended.
///   RowSampler      any other policy: rows are built once from their probabilities and drawn
///                   from with synthrl::Rng streams, one stream per sequence or trajectory:
///                     P::build(p, n, row)   p: (n,) probabilities (sum > 0), row: (n,) entries
///                     P::draw(row, n, rng)  -> j in [0, n) with probability p_j / sum(p)
///                   Uniform rows (IID tokens, tau = inf) are drawn as rng.below(n) without a row.
///   FastSampling    the row sampler synthrl ships: Walker/Vose alias tables, one draw per 64-bit
///                   word (alias_table.hpp).
/// A user policy is a struct with kName, Entry, build and draw (tests/synthetic/test_fast_io.cpp
/// writes one from cumulative sums).

#include <concepts>
#include <cstdint>
#include <vector>

#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/synthetic/alias_table.hpp"

namespace synthrl {

/// Sampling policy: reproduce the reference's draws bit for bit.
struct ExactSampling {
  static constexpr const char* kName = "exact";
};

/// Sampling policy: alias tables and `synthrl::Rng` streams, multi-threaded, fast.
struct FastSampling {
  static constexpr const char* kName = "fast";
  using Entry = AliasEntry;
  /// row[0..n) = the alias table of p[0..n).
  static void build(const double* p, Index n, Entry* row) {
    std::vector<double> scratch;
    std::vector<std::int32_t> work;
    build_alias(p, n, row, scratch, work);
  }
  static std::int32_t draw(const Entry* row, Index n, Rng& rng) {
    return alias_draw(row, static_cast<std::uint64_t>(n), rng.bits());
  }
};

/// A policy that stores rows of `Entry` built from probabilities and draws from them.
template <class P>
concept RowSampler = requires(const double* p, Index n, typename P::Entry* row,
                              const typename P::Entry* crow, Rng& rng) {
  { P::kName } -> std::convertible_to<const char*>;
  P::build(p, n, row);
  { P::draw(crow, n, rng) } -> std::same_as<std::int32_t>;
};

/// ExactSampling or a row sampler.
template <class P>
concept SamplingPolicy = std::same_as<P, ExactSampling> || RowSampler<P>;

/// True for the reference's draws (each generator's own layout), false for row samplers.
template <SamplingPolicy P>
inline constexpr bool kReferenceSampling = std::same_as<P, ExactSampling>;

namespace detail {
template <class P>
struct RowEntry {
  using type = typename P::Entry;
};
/// The reference rows are float64 (conditionals or cumulative sums, per generator).
template <>
struct RowEntry<ExactSampling> {
  using type = double;
};
}  // namespace detail

/// The entry type of a policy's rows.
template <SamplingPolicy P>
using RowEntry = typename detail::RowEntry<P>::type;

}  // namespace synthrl
