#pragma once
/// @file core/check.hpp
/// Precondition helpers for public entry points. Messages are built only on failure.
///
///   require<InvalidArgument>(n > 0, "MarkovChain::MarkovChain", "states", n, "> 0");
///   -> "MarkovChain::MarkovChain: states (got 0, expected > 0)"

#include <cmath>
#include <sstream>
#include <string>
#include <string_view>

#include "synthrl/core/error.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

namespace detail {
template <class Got, class Expected>
std::string format_error(std::string_view where, std::string_view what, const Got& got,
                         const Expected& expected) {
  std::ostringstream os;
  os.precision(17);
  os << where << ": " << what << " (got " << got << ", expected " << expected << ")";
  return os.str();
}
}  // namespace detail

/// Throws `E` with a "<where>: <what> (got <got>, expected <expected>)" message.
template <class E, class Got, class Expected>
[[noreturn]] void fail(std::string_view where, std::string_view what, const Got& got,
                       const Expected& expected) {
  throw E(detail::format_error(where, what, got, expected));
}

/// Throws `E` with "<where>: <message>".
template <class E>
[[noreturn]] void fail(std::string_view where, std::string_view message) {
  throw E(std::string(where) + ": " + std::string(message));
}

/// Throws `E` unless `ok`.
template <class E = InvalidArgument, class Got, class Expected>
void require(bool ok, std::string_view where, std::string_view what, const Got& got,
             const Expected& expected) {
  if (!ok) fail<E>(where, what, got, expected);
}

/// Shape formatting "(r, c)" for messages.
inline std::string shape_str(Index rows, Index cols) {
  return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

/// `m` must have exactly `cols` columns.
template <class M>
void check_cols(std::string_view where, std::string_view name, const M& m, Index cols) {
  if (m.cols() != cols)
    fail<InvalidArgument>(where, std::string(name) + " columns", shape_str(m.rows(), m.cols()),
                          "(*, " + std::to_string(cols) + ")");
}

/// `m` must have shape (rows, cols).
template <class M>
void check_shape(std::string_view where, std::string_view name, const M& m, Index rows,
                 Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    fail<InvalidArgument>(where, std::string(name) + " shape", shape_str(m.rows(), m.cols()),
                          shape_str(rows, cols));
}

/// `a` must have the shape of `b`.
template <class A, class B>
void check_same_shape(std::string_view where, std::string_view name, const A& a, const B& b) {
  check_shape(where, name, a, b.rows(), b.cols());
}

/// Every entry of `m` must be finite.
template <class M>
void check_finite(std::string_view where, std::string_view name, const M& m) {
  for (Index i = 0; i < m.rows(); ++i)
    for (Index j = 0; j < m.cols(); ++j)
      if (!std::isfinite(static_cast<double>(m(i, j))))
        fail<DataError>(
            where,
            std::string(name) + " entry (" + std::to_string(i) + ", " + std::to_string(j) + ")",
            m(i, j), "a finite number");
}

/// backward() before forward() is a call-order error.
template <class M>
void require_forwarded(std::string_view where, const M& cache) {
  if (cache.size() == 0) fail<LogicError>(where, "backward() called before forward()");
}

/// A positive, finite real parameter (temperatures, learning rates).
inline void check_positive(std::string_view where, std::string_view name, double v) {
  if (!(v > 0.0) || std::isnan(v)) fail<InvalidArgument>(where, name, v, "> 0");
}

}  // namespace synthrl
