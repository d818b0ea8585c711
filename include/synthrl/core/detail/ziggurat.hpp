#pragma once
/// @file core/detail/ziggurat.hpp
/// The 256-layer normal ziggurat of numpy's `random_standard_normal` (Marsaglia & Tsang 2000,
/// 52-bit variant), with tables built at first use instead of stored.
///
///   layers: x_255 = r = 3.6541528853610088, layer area v = 0.0049286732339746519,
///           f(x) = exp(-x^2 / 2), x_i = sqrt(-2 log(f(x_{i+1}) + v / x_{i+1})) for i = 254..1,
///           x_0 = 0; all in float64
///   tables: wi[i] = x_i / 2^52, fi[i] = f(x_i), ki[i] = round(2^52 x_{i-1} / x_i) (i >= 1,
///           half to even), base strip (i = 0): wi[0] = v / f(r) / 2^52,
///           ki[0] = round(2^52 r f(r) / v)
///   draw:   b = next64; i = b & 0xff; sign = bit 8; a = (b >> 9) & (2^52 - 1); x = ±a wi[i]
///           accept if a < ki[i]; layer 0: tail x = r + (-log1p(-U1) / r) when
///           -2 log1p(-U2) > xx^2; else wedge: accept if fi[i] + U (fi[i-1] - fi[i]) < f(x)
///
/// Every entry equals numpy's compiled table (tests/random checks fingerprints of all 768).

#include <array>
#include <cmath>
#include <cstdint>

namespace synthrl::np::detail {

struct ZigguratTables {
  std::array<std::uint64_t, 256> ki;  // (256,) acceptance thresholds on the 52-bit mantissa
  std::array<double, 256> wi;         // (256,) layer widths / 2^52
  std::array<double, 256> fi;         // (256,) f at the layer edges
};

inline constexpr double kZigguratR = 3.6541528853610087963519472518;      // r = x_255
inline constexpr double kZigguratInvR = 0.27366123732975827203338247596;  // 1 / r
inline constexpr double kZigguratV = 0.0049286732339746519;               // area of a layer
inline constexpr int kZigguratNearTieLayer = 38;  // see build_ziggurat_tables()

/// Builds the tables in float64 from the bottom layer up, as numpy's generator did.
inline ZigguratTables build_ziggurat_tables() {
  ZigguratTables t{};
  const double r = kZigguratR, v = kZigguratV;
  const double m = 4503599627370496.0;  // 2^52
  auto f = [](double x) { return std::exp(-0.5 * x * x); };
  std::array<double, 256> x{};   // (256,) layer edges: x[0] = 0 (top), x[255] = r (bottom)
  std::array<double, 256> fx{};  // (256,) f(x[i])
  x[255] = r;
  fx[255] = f(r);
  for (int i = 254; i >= 1; --i) {
    x[i] = std::sqrt(-2.0 * std::log(fx[i + 1] + v / x[i + 1]));
    fx[i] = f(x[i]);
    // exp(-x_38^2 / 2) lies 0.498 ulp above the double below it, a near tie that the libm
    // which produced numpy's table rounded up (correct rounding gives the lower neighbour).
    if (i == kZigguratNearTieLayer) fx[i] = std::nextafter(fx[i], 1.0);
  }
  x[0] = 0.0;
  fx[0] = 1.0;
  // Ratios times 2^52 are exact with one fractional bit: round half to even (np.round).
  t.ki[0] = static_cast<std::uint64_t>(std::nearbyint(r * fx[255] / v * m));
  for (int i = 1; i < 256; ++i)
    t.ki[i] = static_cast<std::uint64_t>(std::nearbyint(x[i - 1] / x[i] * m));
  t.wi[0] = v / fx[255] / m;
  for (int i = 1; i < 256; ++i) t.wi[i] = x[i] / m;
  t.fi = fx;
  return t;
}

/// The tables, built once (thread-safe static initialisation).
inline const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables t = build_ziggurat_tables();
  return t;
}

/// numpy `random_standard_normal` on a bit generator with next64 / next_double.
template <class G>
double ziggurat_normal(G& g) {
  const ZigguratTables& t = ziggurat_tables();
  for (;;) {
    std::uint64_t b = g.next64();
    const int idx = static_cast<int>(b & 0xff);
    b >>= 8;
    const bool neg = (b & 1u) != 0;
    const std::uint64_t rabs = (b >> 1) & 0x000fffffffffffffull;
    double x = static_cast<double>(rabs) * t.wi[static_cast<std::size_t>(idx)];
    if (neg) x = -x;
    if (rabs < t.ki[static_cast<std::size_t>(idx)]) return x;
    if (idx == 0) {
      for (;;) {
        const double xx = -kZigguratInvR * std::log1p(-g.next_double());
        const double yy = -std::log1p(-g.next_double());
        if (yy + yy > xx * xx) return ((rabs >> 8) & 1u) ? -(kZigguratR + xx) : kZigguratR + xx;
      }
    }
    const std::size_t i = static_cast<std::size_t>(idx);
    if ((t.fi[i - 1] - t.fi[i]) * g.next_double() + t.fi[i] < std::exp(-0.5 * x * x)) return x;
  }
}

}  // namespace synthrl::np::detail
