#pragma once
/// @file core/generator.hpp
/// `numpy.random.default_rng(seed)`: a Generator on PCG64 seeded through SeedSequence,
/// bit for bit as numpy 1.24:
///   seeding         w = SeedSequence(seed).generate_state(4, uint64);
///                   PCG64(initstate = w0 << 64 | w1, initseq = w2 << 64 | w3)
///   random()        = (next64 >> 11) * 2^-53
///   integers(l, h)  = l + Lemire bounded draw on [0, h-1-l] (32-bit draws while h-1-l < 2^32)
///   choice(n, p)    = searchsorted(cumsum(p) / cumsum(p)[-1], random(size), 'right')
///   multinomial(1, p): for j = 0..k-2: X_j ~ Binomial(n_left, p_j / remaining_p), stop once
///                   n_left = 0, remaining_p -= p_j; the last category takes what is left.
///                   With n_left = 1, numpy's binomial is the inversion sampler: for p' <= 0.5,
///                   X = 1 iff U > q' := exp(log(1 - p')) (one double U; a second U only if
///                   U - q' > p' q' / (1 - p'), a rejection from the bound X <= 1); for
///                   p' > 0.5 it is 1 - the same sampler at 1 - p'. p' == 0 draws nothing.
///                   `Multinomial1Table` precomputes q', p' q' / (1 - p') per category.
///   normal(m, s)    = m + s * standard_normal(), 256-layer ziggurat (core/detail/ziggurat.hpp)

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/np_common.hpp"
#include "synthrl/core/detail/ziggurat.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/seed_sequence.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::np {

namespace detail {
/// One category of multinomial(1, p): numpy's n = 1 binomial inversion at p' = p_j / remaining.
struct Binomial1Step {
  double qn = 1.0;    // exp(log(1 - pp)): X = 0 iff U <= qn
  double px = 0.0;    // pp qn / (1 - pp): after U -= qn, X = 1 iff U <= px, else redraw
  bool flip = false;  // p' > 0.5: numpy samples 1 - X at pp = 1 - p'
  bool skip = false;  // p' == 0: numpy returns 0 without a draw

  static Binomial1Step make(double p) {
    Binomial1Step s;
    if (p == 0.0) {
      s.skip = true;
      return s;
    }
    s.flip = !(p <= 0.5);
    const double pp = s.flip ? 1.0 - p : p;
    const double q = 1.0 - pp;
    s.qn = std::exp(std::log(q));  // exp(n log q), n = 1
    s.px = (pp * s.qn) / q;        // ((n - X + 1) p px) / (X q) at X = 1
    return s;
  }

  /// True on a success (the category receives the single trial).
  template <class G>
  bool draw(G& g) const {
    if (skip) return false;
    int X;
    for (;;) {
      double U = g.next_double();
      if (!(U > qn)) {
        X = 0;
        break;
      }
      U -= qn;
      if (!(U > px)) {
        X = 1;
        break;
      }
      // X = 2 exceeds the bound min(n, np + 10 sqrt(npq + 1)) = 1: restart with a fresh U.
    }
    return flip ? X == 0 : X == 1;
  }
};
}  // namespace detail

/// multinomial(1, p) for a fixed p, precomputed: the binomial constants of every category.
/// Draws equal `Generator::multinomial1(p, k)` exactly, without the exp/log per category.
class Multinomial1Table {
 public:
  /// Checks p as numpy does (entries in [0, 1], sum(p[:-1]) <= 1 + 1e-12). p: (k,)
  Multinomial1Table(const double* p, Index k);
  Index categories() const { return k_; }

 private:
  friend class Generator;
  Index k_ = 0;
  std::vector<detail::Binomial1Step> steps_;  // (k-1,)
};

/// numpy.random.Generator(PCG64(seed)), i.e. `default_rng(seed)`.
class Generator {
 public:
  /// `default_rng(seed)` for a non-negative integer seed.
  explicit Generator(std::uint64_t seed) : Generator(SeedSequence(seed)) {}
  /// `default_rng([e0, e1, ...])`: integer-array entropy, order matters.
  explicit Generator(std::span<const std::uint64_t> entropy) : Generator(SeedSequence(entropy)) {}
  /// `Generator(PCG64(ss))`.
  explicit Generator(const SeedSequence& ss) : gen_(0, 0) { reseed(ss); }

  /// Reseeds in place, as constructing `default_rng(seed)` again (no allocation).
  void reseed(std::uint64_t seed) { reseed(SeedSequence(seed)); }
  void reseed(const SeedSequence& ss) {
    std::uint64_t w[4];  // (4,) PCG64 initstate hi, lo, initseq hi, lo
    ss.generate_state64(w, 4);
    gen_.seed((static_cast<uint128>(w[0]) << 64) | w[1], (static_cast<uint128>(w[2]) << 64) | w[3]);
  }

  /// `Generator.random()`: one double in [0, 1).
  double random() { return gen_.next_double(); }

  /// `Generator.random(n)`. out: (n,)
  void random(double* out, Index n) {
    check_out("Generator::random", out, n);
    for (Index i = 0; i < n; ++i) out[i] = gen_.next_double();
  }

  /// `Generator.integers(low, high)` (dtype int64, endpoint=False): one value in [low, high).
  std::int64_t integers(std::int64_t low, std::int64_t high) {
    require(low < high, "Generator::integers", "high", high, "> low (numpy: low >= high)");
    return draw_integer(low, range_of(low, high));
  }

  /// `Generator.integers(high)`: one value in [0, high).
  std::int64_t integers(std::int64_t high) { return integers(0, high); }

  /// `Generator.integers(low, high, size=n)`. out: (n,)
  void integers(std::int64_t low, std::int64_t high, std::int64_t* out, Index n) {
    require(low < high, "Generator::integers", "high", high, "> low (numpy: low >= high)");
    check_out("Generator::integers", out, n);
    const std::uint64_t rng = range_of(low, high);
    for (Index i = 0; i < n; ++i) out[i] = draw_integer(low, rng);
  }

  /// `Generator.choice(n, size, p=p)`: `size` inverse-CDF draws, one double each.
  /// p: (n,) or null for p=None (then `integers(0, n, size)`). out: (size,)
  void choice(Index n, const double* p, Index size, std::int64_t* out) {
    check_out("Generator::choice", out, size);
    if (p == nullptr) {
      require(n > 0 || size == 0, "Generator::choice", "population size n", n, "> 0");
      if (size > 0) integers(0, static_cast<std::int64_t>(n), out, size);
      return;
    }
    detail::check_choice_p("Generator::choice", n, p, detail::kChoiceAtol64);
    const double total = detail::cumsum_last(p, n);
    for (Index i = 0; i < size; ++i)
      out[i] = static_cast<std::int64_t>(detail::searchsorted_cdf(p, n, total, gen_.next_double()));
  }

  /// `Generator.choice(n, p=p)`: one draw. p: (n,)
  Index choice(Index n, const double* p) {
    std::int64_t out = 0;
    choice(n, p, 1, &out);
    return static_cast<Index>(out);
  }

  /// Index of the 1 in `Generator.multinomial(1, p)`. p: (k,), entries in [0, 1],
  /// sum(p[:-1]) <= 1 + 1e-12 (numpy's checks).
  Index multinomial1(const double* p, Index k) {
    check_multinomial_row("Generator::multinomial1", p, k, -1);
    return multinomial1_unchecked(p, k);
  }

  /// `Generator.multinomial(1, P)` for a row-major (rows, k) P: one multinomial per row in row
  /// order; out[r] is the index of the 1 in row r. Every row is checked before any draw, as
  /// numpy does. P: (rows, k), out: (rows,)
  void multinomial1(const double* P, Index rows, Index k, std::int64_t* out) {
    require(rows >= 0, "Generator::multinomial1", "rows", rows, ">= 0");
    check_out("Generator::multinomial1", out, rows);
    require(rows == 0 || P != nullptr, "Generator::multinomial1", "P", "null", "(rows, k) values");
    for (Index r = 0; r < rows; ++r)
      check_multinomial_row("Generator::multinomial1", P + r * k, k, r);
    for (Index r = 0; r < rows; ++r)
      out[r] = static_cast<std::int64_t>(multinomial1_unchecked(P + r * k, k));
  }

  /// multinomial(1, p) with a precomputed table: index of the 1.
  Index multinomial1(const Multinomial1Table& t) {
    for (Index j = 0; j + 1 < t.k_; ++j)
      if (t.steps_[static_cast<std::size_t>(j)].draw(gen_)) return j;
    return t.k_ - 1;
  }

  /// `Generator.multinomial(1, p, size=n)`: n draws with the same p, argmax of each. out: (n,)
  void multinomial1(const Multinomial1Table& t, Index n, std::int64_t* out) {
    check_out("Generator::multinomial1", out, n);
    for (Index i = 0; i < n; ++i) out[i] = static_cast<std::int64_t>(multinomial1(t));
  }

  /// numpy's multinomial checks: k >= 1, 0 <= p_j <= 1 (no NaN), kahan_sum(p[:-1]) <= 1 + 1e-12.
  /// `row` (>= 0) is named in the message.
  static void check_multinomial_row(const char* where, const double* p, Index k, Index row) {
    const std::string at = row < 0 ? std::string() : " of row " + std::to_string(row);
    require(k >= 1, where, "categories k", k, ">= 1");
    require(p != nullptr, where, "p", "null", "k probabilities");
    for (Index j = 0; j < k; ++j)
      if (!(p[j] >= 0.0 && p[j] <= 1.0))
        fail<InvalidArgument>(where, "pvals[" + std::to_string(j) + "]" + at, p[j], "in [0, 1]");
    const double s = detail::kahan_sum(p, k - 1);
    if (s > 1.0 + 1e-12) fail<InvalidArgument>(where, "sum(pvals[:-1])" + at, s, "<= 1 + 1e-12");
  }

  /// `Generator.standard_normal()`: numpy's 256-layer ziggurat.
  double standard_normal() { return detail::ziggurat_normal(gen_); }

  /// `Generator.normal(loc, scale)` = loc + scale * standard_normal(); scale >= 0.
  double normal(double loc = 0.0, double scale = 1.0) {
    if (std::isnan(scale) || std::signbit(scale))
      fail<InvalidArgument>("Generator::normal", "scale", scale, ">= 0");
    return loc + scale * detail::ziggurat_normal(gen_);
  }

  /// The underlying PCG64.
  Pcg64& bit_generator() { return gen_; }

 private:
  template <class P>
  static void check_out(const char* where, P* out, Index n) {
    require(n >= 0, where, "size", n, ">= 0");
    require(n == 0 || out != nullptr, where, "out", "null", "a buffer of size elements");
  }

  static std::uint64_t range_of(std::int64_t low, std::int64_t high) {
    return static_cast<std::uint64_t>(high) - static_cast<std::uint64_t>(low) - 1u;
  }

  std::int64_t draw_integer(std::int64_t low, std::uint64_t rng) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(low) +
                                     detail::bounded_lemire(gen_, rng));
  }

  Index multinomial1_unchecked(const double* p, Index k) {
    double remaining = 1.0;
    for (Index j = 0; j + 1 < k; ++j) {
      if (detail::Binomial1Step::make(p[j] / remaining).draw(gen_)) return j;
      remaining -= p[j];
    }
    return k - 1;
  }

  Pcg64 gen_;
};

inline Multinomial1Table::Multinomial1Table(const double* p, Index k) : k_(k) {
  Generator::check_multinomial_row("Multinomial1Table::Multinomial1Table", p, k, -1);
  steps_.reserve(static_cast<std::size_t>(k - 1));
  double remaining = 1.0;
  for (Index j = 0; j + 1 < k; ++j) {
    steps_.push_back(detail::Binomial1Step::make(p[j] / remaining));
    remaining -= p[j];
  }
}

}  // namespace synthrl::np
