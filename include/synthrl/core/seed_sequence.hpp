#pragma once
/// @file core/seed_sequence.hpp
/// numpy's `SeedSequence` (pool of 4 uint32 words, hash mixing), which turns the integer seed of
/// `np.random.default_rng(seed)` into the PCG64 state.
///
///   entropy words: each non-negative integer becomes its 32-bit limbs, least significant
///                  first (0 -> one word 0); an integer array concatenates its elements' limbs.
///   hashmix(v, h): v ^= h; h *= 0x931e8875; v *= h; v ^= v >> 16
///   mix(x, y)    : r = 0xca01f9dd * x - 0x4973f715 * y; r ^= r >> 16
///   pool (h = 0x43b0d7e5): pool[i] = hashmix(word i or 0); then for each src != dst
///                  pool[dst] = mix(pool[dst], hashmix(pool[src])); then every extra word w
///                  beyond the pool: pool[dst] = mix(pool[dst], hashmix(w)) for each dst.
///   generate_state (h = 0x8b51f9dd): out[i] = pool[i % 4] ^ h; h *= 0x58f38ded;
///                  out[i] *= h; out[i] ^= out[i] >> 16.
///   64-bit words are pairs of 32-bit words, low word first.

#include <array>
#include <cstdint>
#include <span>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::np {

/// numpy.random.SeedSequence without spawn keys (pool size 4). Construction allocates nothing.
class SeedSequence {
 public:
  static constexpr int kPoolSize = 4;

  /// Entropy from one non-negative integer (`SeedSequence(entropy)`).
  explicit SeedSequence(std::uint64_t entropy) {
    const std::uint64_t e[1] = {entropy};
    mix_entropy(IntLimbs{std::span<const std::uint64_t>(e)});
  }

  /// Entropy from an integer array (`SeedSequence([e0, e1, ...])`); order matters. Each element
  /// contributes one word, or two if it is >= 2^32. An empty array is allowed (numpy too).
  explicit SeedSequence(std::span<const std::uint64_t> entropy) { mix_entropy(IntLimbs{entropy}); }

  /// Entropy given directly as 32-bit words (numpy: a `uint32` ndarray is taken as is).
  static SeedSequence from_words(std::span<const std::uint32_t> words) {
    SeedSequence ss;
    ss.mix_entropy(Words{words});
    return ss;
  }

  /// `generate_state(n_words, np.uint32)`: writes `out[0..n_words)`.
  void generate_state(std::uint32_t* out, Index n_words) const {
    check_count("SeedSequence::generate_state", n_words, out);
    std::uint32_t h = 0x8b51f9ddu;
    for (Index i = 0; i < n_words; ++i) out[i] = state_word(i, h);
  }

  /// `generate_state(n_words, np.uint64)`: 2*n_words 32-bit words paired low word first.
  void generate_state64(std::uint64_t* out, Index n_words) const {
    check_count("SeedSequence::generate_state64", n_words, out);
    std::uint32_t h = 0x8b51f9ddu;
    for (Index i = 0; i < n_words; ++i) {
      const std::uint64_t lo = state_word(2 * i, h);
      const std::uint64_t hi = state_word(2 * i + 1, h);
      out[i] = lo | (hi << 32);
    }
  }

  /// The mixed pool (`SeedSequence.pool`).
  const std::array<std::uint32_t, kPoolSize>& pool() const { return pool_; }

 private:
  SeedSequence() = default;

  template <class P>
  static void check_count(const char* where, Index n, P* out) {
    require(n >= 0, where, "n_words", n, ">= 0");
    require(n == 0 || out != nullptr, where, "out", "null", "a buffer of n_words");
  }

  std::uint32_t state_word(Index i, std::uint32_t& h) const {
    std::uint32_t v = pool_[static_cast<std::size_t>(i % kPoolSize)];
    v ^= h;
    h *= 0x58f38dedu;
    v *= h;
    v ^= v >> 16;
    return v;
  }

  /// Entropy words of an integer array, streamed: each integer's 32-bit limbs, low first.
  struct IntLimbs {
    std::span<const std::uint64_t> ints;
    std::size_t i = 0;
    bool high = false;
    bool next(std::uint32_t& w) {
      if (i >= ints.size()) return false;
      const std::uint64_t e = ints[i];
      w = static_cast<std::uint32_t>(high ? e >> 32 : e);
      if (!high && (e >> 32) != 0) {
        high = true;
      } else {
        high = false;
        ++i;
      }
      return true;
    }
  };
  /// Entropy given as 32-bit words.
  struct Words {
    std::span<const std::uint32_t> words;
    std::size_t i = 0;
    bool next(std::uint32_t& w) {
      if (i >= words.size()) return false;
      w = words[i++];
      return true;
    }
  };

  static std::uint32_t hashmix(std::uint32_t v, std::uint32_t& h) {
    v ^= h;
    h *= 0x931e8875u;
    v *= h;
    v ^= v >> 16;
    return v;
  }

  static std::uint32_t mix(std::uint32_t x, std::uint32_t y) {
    std::uint32_t r = 0xca01f9ddu * x - 0x4973f715u * y;
    r ^= r >> 16;
    return r;
  }

  template <class Source>
  void mix_entropy(Source src) {
    std::uint32_t h = 0x43b0d7e5u;
    for (std::size_t i = 0; i < kPoolSize; ++i) {
      std::uint32_t w = 0;
      if (!src.next(w)) w = 0;  // pool larger than the entropy: keep hashing zeros
      pool_[i] = hashmix(w, h);
    }
    for (std::size_t s = 0; s < kPoolSize; ++s)
      for (std::size_t d = 0; d < kPoolSize; ++d)
        if (s != d) pool_[d] = mix(pool_[d], hashmix(pool_[s], h));
    std::uint32_t w = 0;
    while (src.next(w))  // words beyond the pool mix into every pool word
      for (std::size_t d = 0; d < kPoolSize; ++d) pool_[d] = mix(pool_[d], hashmix(w, h));
  }

  std::array<std::uint32_t, kPoolSize> pool_{};  // (4,) mixed pool
};

}  // namespace synthrl::np
