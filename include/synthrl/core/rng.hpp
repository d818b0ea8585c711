#pragma once
/// @file core/rng.hpp
/// `Rng`: the fast generator for training noise (weight init, dropout masks, policy noise,
/// minibatch indices). PCG64 underneath, so streams are independent (`Rng(seed, stream)`)
/// and seekable (`discard(n)`). Distributions are our own, never `std::*_distribution`,
/// so the numbers are identical on every standard library.

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "synthrl/core/check.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0)
      : gen_(Pcg64::from_seed(seed, stream)) {}

  /// 64 random bits.
  std::uint64_t bits() { return gen_.next64(); }
  /// out[0..n) = the next n bits() values (bulk, faster than n calls).
  void fill_bits(std::uint64_t* out, std::size_t n) { gen_.fill64(out, n); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return gen_.next_double(); }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n), unbiased (Lemire's multiply-and-reject).
  std::uint64_t below(std::uint64_t n) {
    if (n == 0) fail<InvalidArgument>("Rng::below", "n", n, ">= 1");
    uint128 m = static_cast<uint128>(gen_.next64()) * n;
    std::uint64_t lo = static_cast<std::uint64_t>(m);
    if (lo < n) {
      const std::uint64_t t = (0 - n) % n;
      while (lo < t) {
        m = static_cast<uint128>(gen_.next64()) * n;
        lo = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64);
  }
  /// Standard normal (Box–Muller; the second value is kept for the next call).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

  /// Skips `n` 64-bit draws in O(log n).
  void discard(std::uint64_t n) {
    gen_.advance(n);
    has_spare_ = false;
  }

  /// Fills `m` with U[lo, hi) / N(mean, std) entries, row-major order.
  template <class T>
  void fill_uniform(Mat<T>& m, double lo, double hi) {
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<T>(uniform(lo, hi));
  }
  template <class T>
  void fill_normal(Mat<T>& m, double mean, double stddev) {
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<T>(normal(mean, stddev));
  }

  Pcg64& generator() { return gen_; }
  const Pcg64& generator() const { return gen_; }

  /// Full state for checkpoints: (state hi, state lo, inc hi, inc lo, spare flag, spare bits).
  struct State {
    std::uint64_t words[6];
  };
  State save() const {
    State s{};
    s.words[0] = static_cast<std::uint64_t>(gen_.state() >> 64);
    s.words[1] = static_cast<std::uint64_t>(gen_.state());
    s.words[2] = static_cast<std::uint64_t>(gen_.increment() >> 64);
    s.words[3] = static_cast<std::uint64_t>(gen_.increment());
    s.words[4] = has_spare_ ? 1 : 0;
    s.words[5] = std::bit_cast<std::uint64_t>(spare_);
    return s;
  }
  void restore(const State& s) {
    gen_.set_state((static_cast<uint128>(s.words[0]) << 64) | s.words[1],
                   (static_cast<uint128>(s.words[2]) << 64) | s.words[3]);
    has_spare_ = s.words[4] != 0;
    spare_ = std::bit_cast<double>(s.words[5]);
  }

 private:
  Pcg64 gen_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace synthrl
