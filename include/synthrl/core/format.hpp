#pragma once
/// @file core/format.hpp
/// Number-to-text helpers shared by run files, checkpoints and reports.

#include <cstdio>
#include <cstdlib>
#include <string>

namespace synthrl {

/// Shortest decimal text that reads back as exactly `x` ("0.1", "0.25", "1", "1e-05").
inline std::string shortest_decimal(double x) {
  char b[32];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, x);
    if (std::strtod(b, nullptr) == x) break;
  }
  return b;
}

}  // namespace synthrl
