#pragma once
/// @file core/detail/ziggurat.hpp
/// The 256-layer normal ziggurat of numpy's `random_standard_normal` (Marsaglia & Tsang 2000,
/// 52-bit variant), with tables built at first use instead of stored.
///
///   layers: x_255 = r = 3.6541528853610088, area v = r f(r) + sqrt(pi/2) erfc(r / sqrt 2),
///           f(x) = exp(-x^2 / 2), x_i = sqrt(-2 log(v / x_{i+1} + f(x_{i+1}))) for i = 254..1
///   tables: wi[i] = x_i / 2^52, fi[i] = f(x_i), ki[i] = floor(2^52 x_{i-1} / x_i) (i >= 2),
///           base strip: wi[0] = q / 2^52, q = v / f(r), ki[0] = floor(2^52 r / q), ki[1] = 0,
///           fi[0] = 1
///   draw:   b = next64; i = b & 0xff; sign = bit 8; a = (b >> 9) & (2^52 - 1); x = ±a wi[i]
///           accept if a < ki[i]; layer 0: tail x = r + (-log1p(-U1) / r) when
///           -2 log1p(-U2) > xx^2; else wedge: accept if fi[i] + U (fi[i-1] - fi[i]) < f(x)
///
/// numpy's tables were computed by a program that is not part of numpy; this construction
/// reproduces them to about 1e-14 relative but not bit for bit (see tests/random).

#include <array>
#include <cmath>
#include <cstdint>

namespace synthrl::np::detail {

struct ZigguratTables {
  std::array<std::uint64_t, 256> ki;  // (256,) acceptance thresholds on the 52-bit mantissa
  std::array<double, 256> wi;         // (256,) layer widths / 2^52
  std::array<double, 256> fi;         // (256,) f at the layer edges
};

inline constexpr double kZigguratR = 3.6541528853610088;
inline constexpr double kZigguratInvR = 0.27366123732975828;

inline ZigguratTables build_ziggurat_tables() {
  ZigguratTables t{};
  const double r = kZigguratR;
  const double m = 4503599627370496.0;  // 2^52
  auto f = [](double x) { return std::exp(-0.5 * x * x); };
  const double v = r * f(r) + std::sqrt(std::acos(-1.0) / 2.0) * std::erfc(r / std::sqrt(2.0));
  std::array<double, 256> x{};  // (256,) layer edges, x[255] = r
  x[255] = r;
  for (int i = 254; i >= 1; --i) x[i] = std::sqrt(-2.0 * std::log(v / x[i + 1] + f(x[i + 1])));
  const double q = v / f(r);
  t.wi[0] = q / m;
  t.fi[0] = 1.0;
  t.ki[0] = static_cast<std::uint64_t>(r / q * m);
  t.ki[1] = 0;
  for (int i = 1; i < 256; ++i) {
    t.wi[i] = x[i] / m;
    t.fi[i] = f(x[i]);
  }
  for (int i = 2; i < 256; ++i) t.ki[i] = static_cast<std::uint64_t>(x[i - 1] / x[i] * m);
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
        if (yy + yy > xx * xx)
          return ((rabs >> 8) & 1u) ? -(kZigguratR + xx) : kZigguratR + xx;
      }
    }
    const std::size_t i = static_cast<std::size_t>(idx);
    if ((t.fi[i - 1] - t.fi[i]) * g.next_double() + t.fi[i] < std::exp(-0.5 * x * x)) return x;
  }
}

}  // namespace synthrl::np::detail
