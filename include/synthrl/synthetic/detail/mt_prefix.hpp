#pragma once
/// @file synthetic/detail/mt_prefix.hpp
/// `np.random.seed(k); np.random.random_sample()` for many seeds k at once.
///
/// The first double after seeding MT19937 uses the first two tempered outputs only, and
///   output i = temper(key[i+397] ^ (y_i >> 1) ^ (y_i odd ? 0x9908b0df : 0)),
///   y_i = (key[i] & 0x80000000) | (key[i+1] & 0x7fffffff),            i = 0, 1
/// needs the init words key[0..2] and key[397..398] of
///   key[0] = k,  key[i] = 1812433253 (key[i-1] ^ (key[i-1] >> 30)) + i.
/// The recurrence is sequential in i, so 8 seeds run in lock-step (independent lanes the
/// compiler can interleave or vectorise): ~400 multiply-adds per seed instead of a 624-word
/// init plus a 624-word twist. Checked against core/random_state.hpp for thousands of seeds.

#include <cstdint>

#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::detail {

/// out[i] = first random_sample() after seed(seeds[i]). seeds, out: (n,)
inline void mt_first_doubles(const std::uint32_t* seeds, double* out, Index n) {
  constexpr int kLanes = 8;
  for (Index base = 0; base < n; base += kLanes) {
    const int m = static_cast<int>(n - base < kLanes ? n - base : kLanes);
    std::uint32_t k[kLanes], w0[kLanes], w1[kLanes], w2[kLanes], w397[kLanes], w398[kLanes];
    for (int l = 0; l < kLanes; ++l) k[l] = seeds[base + (l < m ? l : 0)];
    for (int l = 0; l < kLanes; ++l) w0[l] = k[l];
    for (std::uint32_t i = 1; i <= 398; ++i) {
      for (int l = 0; l < kLanes; ++l) k[l] = 1812433253u * (k[l] ^ (k[l] >> 30)) + i;
      if (i == 1)
        for (int l = 0; l < kLanes; ++l) w1[l] = k[l];
      else if (i == 2)
        for (int l = 0; l < kLanes; ++l) w2[l] = k[l];
      else if (i == 397)
        for (int l = 0; l < kLanes; ++l) w397[l] = k[l];
    }
    for (int l = 0; l < kLanes; ++l) w398[l] = k[l];
    for (int l = 0; l < m; ++l) {
      const std::uint32_t a = mt_temper(mt_twisted(w0[l], w1[l], w397[l]));
      const std::uint32_t b = mt_temper(mt_twisted(w1[l], w2[l], w398[l]));
      out[base + l] = mt_double(a, b);
    }
  }
}

}  // namespace synthrl::detail
