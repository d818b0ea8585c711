#pragma once
/// @file core/mt19937.hpp
/// MT19937, the bit generator behind numpy's legacy `np.random.RandomState` / `np.random.seed`.
///
///   seeding (init_genrand, numpy `mt19937_seed`):
///     key[0] = s,  key[i] = 1812433253 * (key[i-1] ^ (key[i-1] >> 30)) + i   (mod 2^32)
///   twist (one block of N = 624 words, in place, M = 397):
///     y      = (key[i] & 0x80000000) | (key[i+1 mod N] & 0x7fffffff)
///     key[i] = key[i+M mod N] ^ (y >> 1) ^ (y odd ? 0x9908b0df : 0)
///   output i of a block = temper(key[i]):
///     y ^= y >> 11;  y ^= (y << 7) & 0x9d2c5680;  y ^= (y << 15) & 0xefc60000;  y ^= y >> 18
///   next_double = ((a >> 5) * 2^26 + (b >> 6)) / 2^53 from two consecutive outputs a, b.
///
/// Lazy first block: numpy reseeds cost a 624-word init plus a 624-word twist. Output i of the
/// first block only needs init words i, i+1 and i+397 (i < 227) or i+1 and twisted words
/// (i >= 227), so `seed()` stores key[0] only and every draw of the first block twists its own
/// word in place, extending the init recurrence as far as needed. The in-place order is the
/// one of the full twist, so the outputs are identical; `seed_full()` is the classic path.

#include <array>
#include <cstdint>

namespace synthrl::detail {
/// MT19937's output tempering of a state word.
inline std::uint32_t mt_temper(std::uint32_t y) {
  y ^= y >> 11;
  y ^= (y << 7) & 0x9d2c5680u;
  y ^= (y << 15) & 0xefc60000u;
  y ^= y >> 18;
  return y;
}
/// One twisted state word from words i, i+1 and i+397 of the previous block.
inline std::uint32_t mt_twisted(std::uint32_t cur, std::uint32_t next, std::uint32_t far) {
  const std::uint32_t y = (cur & 0x80000000u) | (next & 0x7fffffffu);
  return far ^ (y >> 1) ^ ((0u - (y & 1u)) & 0x9908b0dfu);
}
/// numpy's 53-bit double in [0, 1) from two outputs: (a >> 5, b >> 6) / 2^53.
inline double mt_double(std::uint32_t a, std::uint32_t b) {
  return (static_cast<double>(a >> 5) * 67108864.0 + static_cast<double>(b >> 6)) /
         9007199254740992.0;
}
}  // namespace synthrl::detail

namespace synthrl::np {

/// numpy's legacy MT19937 bit generator (seeded like `RandomState.seed(int)`).
class Mt19937 {
 public:
  static constexpr int kN = 624;
  static constexpr int kM = 397;

  /// Seeds with `init_genrand(seed)`, as `np.random.seed(seed)` does for an integer seed.
  explicit Mt19937(std::uint32_t seed = 5489u) { this->seed(seed); }

  /// Reseeds lazily: O(1) now; the first draw extends the init recurrence to word 397, later
  /// draws of the first block add about one init step and one twist step each.
  void seed(std::uint32_t seed) {
    key_[0] = seed;
    filled_ = 1;
    pos_ = 0;
    lazy_ = true;
  }

  /// Reseeds eagerly (full 624-word init; the first draw twists the whole block), as numpy.
  void seed_full(std::uint32_t seed) {
    key_[0] = seed;
    filled_ = 1;
    fill_init(kN);
    pos_ = kN;
    lazy_ = false;
  }

  /// Next 32 random bits (numpy `mt19937_next32`).
  std::uint32_t next32() {
    if (pos_ >= kN) twist_block();
    if (lazy_) twist_word_lazily(pos_);
    return synthrl::detail::mt_temper(key_[static_cast<std::size_t>(pos_++)]);
  }

  /// numpy `mt19937_next64`: high word drawn first.
  std::uint64_t next64() {
    const std::uint64_t hi = next32();
    return (hi << 32) | next32();
  }

  /// Uniform double in [0, 1) with 53 bits from two draws (numpy legacy `random_sample`).
  double next_double() {
    const std::uint32_t a = next32();
    return synthrl::detail::mt_double(a, next32());
  }

  /// Copies the numpy-visible state (`RandomState.get_state()[1:3]`: key and pos). A lazily
  /// seeded first block is completed first, so both equal numpy's after the same draws.
  void get_state(std::array<std::uint32_t, kN>& key, int& pos) {
    if (lazy_ && pos_ == 0) {  // no draw yet: numpy holds the init words and pos = N
      fill_init(kN);
      pos_ = kN;
      lazy_ = false;
    }
    if (lazy_) materialise();
    key = key_;
    pos = pos_;
  }

 private:
  /// Extends the init recurrence so that words [0, n) exist.
  void fill_init(int n) {
    std::uint32_t prev = key_[static_cast<std::size_t>(filled_ - 1)];
    for (int i = filled_; i < n; ++i) {
      prev = 1812433253u * (prev ^ (prev >> 30)) + static_cast<std::uint32_t>(i);
      key_[static_cast<std::size_t>(i)] = prev;
    }
    if (n > filled_) filled_ = n;
  }

  /// Twists word i of the first block in place (words < i are already twisted).
  void twist_word_lazily(int i) {
    const int far = i + kM < kN ? i + kM : i + kM - kN;
    // Needs init words up to max(i+1, far) inclusive (for i >= N-M, `far` is already twisted).
    const int need = i + kM < kN ? far + 1 : (i + 2 < kN ? i + 2 : kN);
    if (filled_ < need) fill_init(need);
    const int nxt = i + 1 < kN ? i + 1 : 0;
    key_[static_cast<std::size_t>(i)] = synthrl::detail::mt_twisted(
        key_[static_cast<std::size_t>(i)], key_[static_cast<std::size_t>(nxt)],
        key_[static_cast<std::size_t>(far)]);
    if (i == kN - 1) lazy_ = false;
  }

  /// Completes the lazily twisted first block.
  void materialise() {
    for (int i = pos_; i < kN && lazy_; ++i) twist_word_lazily(i);
    lazy_ = false;
  }

  /// numpy `mt19937_gen`: twists a full block in place.
  void twist_block() {
    for (int i = 0; i < kN; ++i) {
      const int far = i + kM < kN ? i + kM : i + kM - kN;
      const int nxt = i + 1 < kN ? i + 1 : 0;
      key_[static_cast<std::size_t>(i)] = synthrl::detail::mt_twisted(
          key_[static_cast<std::size_t>(i)], key_[static_cast<std::size_t>(nxt)],
          key_[static_cast<std::size_t>(far)]);
    }
    pos_ = 0;
  }

  std::array<std::uint32_t, kN> key_{};  // (N,) init words, then the twisted block
  int filled_ = 0;                       // init words computed so far (lazy first block)
  int pos_ = kN;                         // index of the next output in the block
  bool lazy_ = false;                    // first block still being twisted word by word
};

}  // namespace synthrl::np
