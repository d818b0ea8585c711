#pragma once
/// @file core/pcg64.hpp
/// PCG64 (XSL-RR 128/64), the bit generator behind `numpy.random.default_rng`.
///   state' = state * kMult + inc          (128-bit LCG, inc odd)
///   out    = rotr64(hi(state') ^ lo(state'), hi(state') >> 58)
/// numpy advances the state first, then outputs from the new state. Different `inc` values
/// give independent streams; `advance(n)` jumps n steps in O(log n) (seekable streams).

#include <cstddef>
#include <cstdint>

namespace synthrl {

/// 128-bit unsigned integer (GCC/Clang extension; `__extension__` keeps -Wpedantic quiet).
__extension__ using uint128 = unsigned __int128;

class Pcg64 {
 public:
  static constexpr uint128 kMult =
      (static_cast<uint128>(0x2360ED051FC65DA4ULL) << 64) | 0x4385DF649FCCF645ULL;

  /// numpy's `pcg64_set_seed`: state = 0, inc = (initinc << 1) | 1, step, state += initstate,
  /// step.
  Pcg64(uint128 initstate, uint128 initseq) { seed(initstate, initseq); }

  /// A generator for training noise: stream `stream` of `seed` (independent for each stream).
  static Pcg64 from_seed(std::uint64_t seed, std::uint64_t stream = 0) {
    // splitmix64 spreads small seeds over the whole 128-bit state.
    auto mix = [](std::uint64_t z) {
      z += 0x9E3779B97F4A7C15ULL;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      return z ^ (z >> 31);
    };
    const uint128 st = (static_cast<uint128>(mix(seed)) << 64) | mix(seed ^ 0xA5A5A5A5A5A5A5A5ULL);
    const uint128 seq = (static_cast<uint128>(mix(stream + 0x1234567ULL)) << 64) | stream;
    return Pcg64(st, seq);
  }

  void seed(uint128 initstate, uint128 initseq) {
    has_uint32_ = false;  // numpy resets the buffered half word with the state
    uinteger_ = 0;
    state_ = 0;
    inc_ = (initseq << 1) | 1;
    step();
    state_ += initstate;
    step();
  }

  /// Next 64 random bits.
  std::uint64_t next64() {
    step();
    return output(state_);
  }

  /// out[0..n) = the next n next64() values. Four interleaved states (each stepping by four)
  /// break the multiply chain, so bulk draws run several times faster than n calls.
  void fill64(std::uint64_t* out, std::size_t n) {
    constexpr uint128 m2 = kMult * kMult, m4 = m2 * m2;
    const uint128 c4 = inc_ * (((m2 + kMult) + 1) * kMult + 1);  // inc (m^3 + m^2 + m + 1)
    uint128 s0 = state_ * kMult + inc_;
    uint128 s1 = s0 * kMult + inc_, s2 = s1 * kMult + inc_, s3 = s2 * kMult + inc_;
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      out[i] = output(s0);
      out[i + 1] = output(s1);
      out[i + 2] = output(s2);
      out[i + 3] = output(s3);
      state_ = s3;
      s0 = s0 * m4 + c4;
      s1 = s1 * m4 + c4;
      s2 = s2 * m4 + c4;
      s3 = s3 * m4 + c4;
    }
    for (; i < n; ++i) out[i] = next64();
  }

  /// numpy's `next_uint32`: one 64-bit draw feeds two 32-bit outputs (low half first).
  std::uint32_t next32() {
    if (has_uint32_) {
      has_uint32_ = false;
      return uinteger_;
    }
    const std::uint64_t v = next64();
    has_uint32_ = true;
    uinteger_ = static_cast<std::uint32_t>(v >> 32);
    return static_cast<std::uint32_t>(v);
  }

  /// Uniform double in [0, 1): (next64 >> 11) * 2^-53, as numpy's `random()`.
  double next_double() { return static_cast<double>(next64() >> 11) * (1.0 / 9007199254740992.0); }

  /// Jump ahead by `delta` steps (mod 2^128) in O(log delta).
  void advance(uint128 delta) {
    uint128 acc_mult = 1, acc_plus = 0, cur_mult = kMult, cur_plus = inc_;
    while (delta > 0) {
      if (delta & 1) {
        acc_mult *= cur_mult;
        acc_plus = acc_plus * cur_mult + cur_plus;
      }
      cur_plus = (cur_mult + 1) * cur_plus;
      cur_mult *= cur_mult;
      delta >>= 1;
    }
    state_ = acc_mult * state_ + acc_plus;
    has_uint32_ = false;
  }

  uint128 state() const { return state_; }
  uint128 increment() const { return inc_; }
  /// Restores a saved (state, increment) pair (checkpoints).
  void set_state(uint128 state, uint128 inc) {
    state_ = state;
    inc_ = inc | 1;
    has_uint32_ = false;
  }

  bool operator==(const Pcg64& o) const { return state_ == o.state_ && inc_ == o.inc_; }

 private:
  // XSL-RR output of a (just advanced) state.
  static std::uint64_t output(uint128 st) {
    const std::uint64_t hi = static_cast<std::uint64_t>(st >> 64);
    const std::uint64_t lo = static_cast<std::uint64_t>(st);
    const unsigned rot = static_cast<unsigned>(hi >> 58);
    const std::uint64_t x = hi ^ lo;
    return (x >> rot) | (x << ((64u - rot) & 63u));
  }

  void step() { state_ = state_ * kMult + inc_; }

  uint128 state_ = 0;
  uint128 inc_ = 1;
  bool has_uint32_ = false;
  std::uint32_t uinteger_ = 0;
};

}  // namespace synthrl
