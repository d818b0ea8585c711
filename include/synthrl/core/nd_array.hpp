#pragma once
/// @file core/nd_array.hpp
/// `NdArray`: an n-dimensional array of any stored element type, kept bit-exact (the raw native
/// bytes, row-major). Used for file members synthrl does not interpret itself (D4RL `infos/*`,
/// `metadata/*`) so they survive a read -> write round trip with dtype and shape unchanged.
/// No HDF5 dependency: the HDF5 layer fills and writes these.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "synthrl/core/error.hpp"

namespace synthrl {

/// Element types synthrl reads and writes. `Bool` is one byte (0/1); in HDF5 it is h5py's
/// H5T_ENUM {FALSE 0, TRUE 1} over int8. `String` is a scalar text value.
enum class DType {
  Float32,
  Float64,
  Int8,
  Int16,
  Int32,
  Int64,
  UInt8,
  UInt16,
  UInt32,
  UInt64,
  Bool,
  String
};

/// numpy-style name ("float32", "bool", "string").
inline const char* dtype_name(DType t) {
  switch (t) {
    case DType::Float32:
      return "float32";
    case DType::Float64:
      return "float64";
    case DType::Int8:
      return "int8";
    case DType::Int16:
      return "int16";
    case DType::Int32:
      return "int32";
    case DType::Int64:
      return "int64";
    case DType::UInt8:
      return "uint8";
    case DType::UInt16:
      return "uint16";
    case DType::UInt32:
      return "uint32";
    case DType::UInt64:
      return "uint64";
    case DType::Bool:
      return "bool";
    case DType::String:
      return "string";
  }
  return "?";
}

/// Bytes per element (0 for String).
inline std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::Float32:
    case DType::Int32:
    case DType::UInt32:
      return 4;
    case DType::Float64:
    case DType::Int64:
    case DType::UInt64:
      return 8;
    case DType::Int16:
    case DType::UInt16:
      return 2;
    case DType::Int8:
    case DType::UInt8:
    case DType::Bool:
      return 1;
    case DType::String:
      return 0;
  }
  return 0;
}

inline bool dtype_is_float(DType t) { return t == DType::Float32 || t == DType::Float64; }

/// Compile-time DType of a C++ element type.
template <class T>
constexpr DType dtype_of();
template <>
constexpr DType dtype_of<float>() {
  return DType::Float32;
}
template <>
constexpr DType dtype_of<double>() {
  return DType::Float64;
}
template <>
constexpr DType dtype_of<std::int8_t>() {
  return DType::Int8;
}
template <>
constexpr DType dtype_of<std::int16_t>() {
  return DType::Int16;
}
template <>
constexpr DType dtype_of<std::int32_t>() {
  return DType::Int32;
}
template <>
constexpr DType dtype_of<std::int64_t>() {
  return DType::Int64;
}
template <>
constexpr DType dtype_of<std::uint8_t>() {
  return DType::UInt8;
}
template <>
constexpr DType dtype_of<std::uint16_t>() {
  return DType::UInt16;
}
template <>
constexpr DType dtype_of<std::uint32_t>() {
  return DType::UInt32;
}
template <>
constexpr DType dtype_of<std::uint64_t>() {
  return DType::UInt64;
}

/// A typed n-d array held as raw native bytes: `bytes.size() == size() * dtype_size(dtype)`;
/// for `String`, `text` holds the value and `shape` is empty (scalar).
struct NdArray {
  DType dtype = DType::Float32;
  std::vector<std::size_t> shape;  ///< empty = scalar
  std::vector<std::byte> bytes;    ///< (prod(shape) * dtype_size) row-major native bytes
  std::string text;                ///< String only

  /// Number of elements (1 for a scalar).
  [[nodiscard]] std::size_t size() const {
    std::size_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }
  /// Element `i` converted to double (numeric dtypes only).
  [[nodiscard]] double as_double(std::size_t i) const {
    if (dtype == DType::String)
      throw DataError("NdArray::as_double: string array has no numeric value");
    if (i >= size())
      throw OutOfRange("NdArray::as_double: index (got " + std::to_string(i) + ", expected < " +
                       std::to_string(size()) + ")");
    const std::byte* p = bytes.data() + i * dtype_size(dtype);
    auto get = [p](auto v) {
      std::memcpy(&v, p, sizeof v);
      return static_cast<double>(v);
    };
    switch (dtype) {
      case DType::Float32:
        return get(float{});
      case DType::Float64:
        return get(double{});
      case DType::Int8:
        return get(std::int8_t{});
      case DType::Int16:
        return get(std::int16_t{});
      case DType::Int32:
        return get(std::int32_t{});
      case DType::Int64:
        return get(std::int64_t{});
      case DType::UInt8:
      case DType::Bool:
        return get(std::uint8_t{});
      case DType::UInt16:
        return get(std::uint16_t{});
      case DType::UInt32:
        return get(std::uint32_t{});
      case DType::UInt64:
        return get(std::uint64_t{});
      case DType::String:
        break;
    }
    return 0.0;
  }
  /// Builds a numeric array from typed values.
  template <class T>
  static NdArray from(const std::vector<T>& v, std::vector<std::size_t> shape_) {
    NdArray a;
    a.dtype = dtype_of<T>();
    a.shape = std::move(shape_);
    if (a.size() != v.size())
      throw InvalidArgument("NdArray::from: element count (got " + std::to_string(v.size()) +
                            ", expected " + std::to_string(a.size()) + ")");
    a.bytes.resize(v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(a.bytes.data(), v.data(), a.bytes.size());
    return a;
  }
  /// A scalar string.
  static NdArray string(std::string s) {
    NdArray a;
    a.dtype = DType::String;
    a.text = std::move(s);
    return a;
  }
};

}  // namespace synthrl
