#pragma once
/// @file core/random_state.hpp
/// `np.random.RandomState` (and the legacy global `np.random.*` functions) on MT19937,
/// bit for bit as numpy 1.24:
///   random_sample()   = (a >> 5, b >> 6) 53-bit double from two 32-bit outputs
///   randint(high)     = masked rejection on [0, high-1]: 32-bit draws & mask (smallest
///                       2^k - 1 >= high-1), redraw while > high-1; 64-bit draws if high > 2^32
///   choice(n, p)      = searchsorted(cumsum(p) / cumsum(p)[-1], random_sample(), 'right')
///   choice(n)         = randint(n)
///   shuffle(x)        = for i = n-1 .. 1: swap(x[i], x[random_interval(i)])
///   permutation(n)    = shuffle(arange(n))
///   standard_normal() = polar method; of each accepted pair (x1, x2) returns f*x2 and keeps
///                       f*x1 for the next call, f = sqrt(-2 log(r2) / r2), r2 = x1^2 + x2^2
/// Reseeding is cheap (the MT19937 first block is twisted lazily, see core/mt19937.hpp).

#include <cmath>
#include <cstdint>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/np_common.hpp"
#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::np {

/// numpy's legacy RandomState.
class RandomState {
 public:
  /// `RandomState(seed)`, i.e. `np.random.seed(seed)` for an integer seed.
  explicit RandomState(std::uint32_t seed = 0) : gen_(seed) {}

  /// `seed(seed)`: reseeds MT19937 and drops the cached normal.
  void seed(std::uint32_t seed) {
    gen_.seed(seed);
    has_gauss_ = false;
    gauss_ = 0.0;
  }

  /// `np.random.rand()` / `random_sample()`: one double in [0, 1).
  double random_sample() { return gen_.next_double(); }

  /// `np.random.rand(n)`: n doubles, in order. out: (n,)
  void rand(double* out, Index n) {
    check_out("RandomState::rand", out, n);
    for (Index i = 0; i < n; ++i) out[i] = gen_.next_double();
  }

  /// `np.random.randint(high)` (dtype int64): one value in [0, high).
  std::int64_t randint(std::int64_t high) {
    require(high >= 1, "RandomState::randint", "high", high, ">= 1 (numpy: high <= 0)");
    return static_cast<std::int64_t>(
        detail::bounded_masked(gen_, static_cast<std::uint64_t>(high - 1)));
  }

  /// `np.random.randint(low, high)`: one value in [low, high).
  std::int64_t randint(std::int64_t low, std::int64_t high) {
    require(low < high, "RandomState::randint", "high", high, "> low (numpy: low >= high)");
    const std::uint64_t rng =
        static_cast<std::uint64_t>(high) - static_cast<std::uint64_t>(low) - 1;
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(low) +
                                     detail::bounded_masked(gen_, rng));
  }

  /// `np.random.randint(high, size=n)`. out: (n,)
  void randint(std::int64_t high, std::int64_t* out, Index n) {
    require(high >= 1, "RandomState::randint", "high", high, ">= 1 (numpy: high <= 0)");
    check_out("RandomState::randint", out, n);
    const std::uint64_t rng = static_cast<std::uint64_t>(high - 1);
    for (Index i = 0; i < n; ++i)
      out[i] = static_cast<std::int64_t>(detail::bounded_masked(gen_, rng));
  }

  /// `np.random.choice(n, p=p)`: one draw by inverse CDF (one double). p: (n,), sums to 1
  /// within sqrt(eps64), non-negative, no NaN (the checks of numpy, same order).
  Index choice(Index n, const double* p) {
    detail::check_choice_p("RandomState::choice", n, p, detail::kChoiceAtol64);
    return detail::searchsorted_cdf(p, n, detail::cumsum_last(p, n), gen_.next_double());
  }

  /// `np.random.choice(n, p=p)` with a float32 array p (numpy then allows |sum - 1| up to
  /// sqrt(eps32) and computes the cdf in float64). p: (n,)
  Index choice(Index n, const float* p) {
    require(n > 0, "RandomState::choice", "population size n", n, "> 0");
    require(p != nullptr, "RandomState::choice", "p", "null", "n probabilities");
    p64_.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) p64_[static_cast<std::size_t>(i)] = static_cast<double>(p[i]);
    detail::check_choice_p("RandomState::choice", n, p64_.data(), detail::kChoiceAtol32);
    return detail::searchsorted_cdf(p64_.data(), n, detail::cumsum_last(p64_.data(), n),
                                    gen_.next_double());
  }

  /// `np.random.choice(n)` (p=None): randint(n).
  Index choice(Index n) {
    require(n > 0, "RandomState::choice", "population size n", n, "> 0");
    return static_cast<Index>(randint(static_cast<std::int64_t>(n)));
  }

  /// `np.random.permutation(n)`: a shuffled arange(n).
  std::vector<std::int64_t> permutation(std::int64_t n) {
    require(n >= 0, "RandomState::permutation", "n", n, ">= 0");
    std::vector<std::int64_t> v(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = i;
    shuffle(v.data(), static_cast<Index>(n));
    return v;
  }

  /// `np.random.shuffle(x)` for a 1-D array, in place. data: (n,)
  void shuffle(std::int64_t* data, Index n) {
    check_out("RandomState::shuffle", data, n);
    for (Index i = n - 1; i >= 1; --i) {
      const Index j =
          static_cast<Index>(detail::random_interval(gen_, static_cast<std::uint64_t>(i)));
      const std::int64_t t = data[i];
      data[i] = data[j];
      data[j] = t;
    }
  }

  /// `np.random.standard_normal()`: legacy polar method with the cached second value.
  double standard_normal() {
    if (has_gauss_) {
      has_gauss_ = false;
      const double g = gauss_;
      gauss_ = 0.0;
      return g;
    }
    double x1, x2, r2;
    do {
      x1 = 2.0 * gen_.next_double() - 1.0;
      x2 = 2.0 * gen_.next_double() - 1.0;
      r2 = x1 * x1 + x2 * x2;
    } while (r2 >= 1.0 || r2 == 0.0);
    const double f = std::sqrt(-2.0 * std::log(r2) / r2);
    gauss_ = f * x1;
    has_gauss_ = true;
    return f * x2;
  }

  /// `np.random.normal(loc, scale)` (legacy: loc + scale * standard_normal()).
  double normal(double loc = 0.0, double scale = 1.0) {
    if (std::isnan(scale) || std::signbit(scale))
      fail<InvalidArgument>("RandomState::normal", "scale", scale, ">= 0");
    return loc + scale * standard_normal();
  }

  /// `np.random.uniform(low, high)` (legacy: low + (high - low) * random_sample()).
  double uniform(double low = 0.0, double high = 1.0) {
    return low + (high - low) * gen_.next_double();
  }

  /// The underlying MT19937.
  Mt19937& bit_generator() { return gen_; }

 private:
  template <class P>
  static void check_out(const char* where, P* out, Index n) {
    require(n >= 0, where, "n", n, ">= 0");
    require(n == 0 || out != nullptr, where, "buffer", "null", "n elements");
  }

  Mt19937 gen_;
  bool has_gauss_ = false;
  double gauss_ = 0.0;
  std::vector<double> p64_;  // (n,) float32 p widened to float64 (choice(n, const float*))
};

}  // namespace synthrl::np
