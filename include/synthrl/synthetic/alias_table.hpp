#pragma once
/// @file synthetic/alias_table.hpp
/// Walker/Vose alias tables for the fast (not bit-identical) samplers.
///
///   draw(r): j = floor(hi32(r) * V / 2^32);  j if lo32(r) < threshold_j else alias_j
/// One 64-bit random word per draw: the high 32 bits pick the column (bias <= V / 2^32), the low
/// 32 bits flip the column's coin. Each column stores (threshold, alias) in 8 bytes.

#include <cstdint>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// One alias column: keep the column with probability threshold / 2^32, else take `alias`.
struct AliasEntry {
  std::uint32_t threshold;
  std::int32_t alias;
};

/// Fills `out[0..V)` with the alias table of the distribution `p[0..V)` (non-negative, sum > 0;
/// it is normalised here). Vose's stable construction in float64.
inline void build_alias(const double* p, Index V, AliasEntry* out, std::vector<double>& scratch,
                        std::vector<std::int32_t>& work) {
  double total = 0.0;
  for (Index j = 0; j < V; ++j) {
    if (!(p[j] >= 0.0))
      fail<InvalidArgument>("build_alias", "probability " + std::to_string(j), p[j], ">= 0");
    total += p[j];
  }
  if (!(total > 0.0)) fail<InvalidArgument>("build_alias", "sum of probabilities", total, "> 0");
  scratch.resize(static_cast<std::size_t>(V));
  work.resize(static_cast<std::size_t>(2 * V));
  std::int32_t* small = work.data();
  std::int32_t* large = work.data() + V;
  Index ns = 0, nl = 0;
  const double scale = static_cast<double>(V) / total;
  for (Index j = 0; j < V; ++j) {
    scratch[static_cast<std::size_t>(j)] = p[j] * scale;
    if (scratch[static_cast<std::size_t>(j)] < 1.0)
      small[ns++] = static_cast<std::int32_t>(j);
    else
      large[nl++] = static_cast<std::int32_t>(j);
  }
  constexpr double k2p32 = 4294967296.0;
  auto set = [&](std::int32_t j, double prob, std::int32_t alias) {
    const double t = prob * k2p32;
    out[j].threshold = t >= k2p32 - 1.0 ? 0xFFFFFFFFu : static_cast<std::uint32_t>(t);
    out[j].alias = t >= k2p32 - 1.0 ? j : alias;
  };
  while (ns > 0 && nl > 0) {
    const std::int32_t s = small[--ns];
    const std::int32_t l = large[nl - 1];
    set(s, scratch[static_cast<std::size_t>(s)], l);
    scratch[static_cast<std::size_t>(l)] =
        (scratch[static_cast<std::size_t>(l)] + scratch[static_cast<std::size_t>(s)]) - 1.0;
    if (scratch[static_cast<std::size_t>(l)] < 1.0) {
      --nl;
      small[ns++] = l;
    }
  }
  while (nl > 0) set(large[--nl], 1.0, 0);
  while (ns > 0) set(small[--ns], 1.0, 0);  // round-off leftovers are (almost) full columns
}

/// One alias draw from a 64-bit random word.
inline std::int32_t alias_draw(const AliasEntry* t, std::uint64_t V, std::uint64_t r) {
  const auto j = static_cast<std::int32_t>(((r >> 32) * V) >> 32);
  const AliasEntry e = t[j];
  return static_cast<std::uint32_t>(r) < e.threshold ? j : e.alias;
}

}  // namespace synthrl
