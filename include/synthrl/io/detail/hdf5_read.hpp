#pragma once
/// @file io/detail/hdf5_read.hpp
/// Internals of io/hdf5.hpp: reading a dataset or attribute of any supported stored type into a
/// typed buffer with checked conversion, and reading/writing scalar strings.
///
/// Conversion rules (`T` = requested element type):
///   stored == T, or T floating and stored numeric (not enum): HDF5 converts directly
///     (float64 -> float32 rounds to nearest; out-of-range becomes +-inf and is caught later);
///   otherwise the values are staged as int64/uint64/double and converted in C++ with checks:
///     an integer T needs integral, in-range values (no silent truncation);
///   bool-enum / enum sources are read through their integer base.

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "synthrl/io/detail/hdf5_handle.hpp"

namespace synthrl::h5::detail {

/// Reads the whole object (dataset or attribute) with memory type `mem` into `buf`.
struct Reader {
  hid_t obj;
  bool is_attr;
  herr_t operator()(hid_t mem, void* buf) const {
    return is_attr ? H5Aread(obj, mem, buf) : H5Dread(obj, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  }
};

/// Location text for messages, built lazily.
struct Where {
  std::string method, file, object;
  [[noreturn]] void fail_data(const std::string& what) const {
    throw DataError(message(method, what, file, object));
  }
  [[noreturn]] void fail_io(const std::string& what) const {
    throw IoError(message(method, what, file, object));
  }
};

template <class T>
void store_checked(const Where& w, double v, std::size_t i, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    out = static_cast<T>(v);
  } else {
    if (!(std::isfinite(v) && v == std::floor(v) &&
          v >= static_cast<double>(std::numeric_limits<T>::lowest()) &&
          v <= static_cast<double>(std::numeric_limits<T>::max())))
      w.fail_data("value " + std::to_string(v) + " at index " + std::to_string(i) +
                  " does not fit " + dtype_name(dtype_of<T>()) + " in");
    out = static_cast<T>(v);
  }
}

template <class T, class S>
void store_int_checked(const Where& w, S v, std::size_t i, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    out = static_cast<T>(v);
  } else {
    bool ok;
    if constexpr (std::is_signed_v<S> == std::is_signed_v<T>)
      ok = v >= std::numeric_limits<T>::lowest() && v <= std::numeric_limits<T>::max();
    else if constexpr (std::is_signed_v<S>)  // signed -> unsigned
      ok = v >= 0 && static_cast<std::uint64_t>(v) <= std::numeric_limits<T>::max();
    else  // unsigned -> signed
      ok = v <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    if (!ok)
      w.fail_data("value " + std::to_string(v) + " at index " + std::to_string(i) +
                  " does not fit " + dtype_name(dtype_of<T>()) + " in");
    out = static_cast<T>(v);
  }
}

/// Decodes `n` native integers of dtype `base` from `raw` as int64 (uint64 > int64 max fails).
inline void decode_ints(const Where& w, DType base, const std::vector<unsigned char>& raw,
                        std::size_t n, std::vector<std::int64_t>& out) {
  out.resize(n);
  const std::size_t sz = dtype_size(base);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = raw.data() + i * sz;
    auto get = [p](auto v) {
      std::memcpy(&v, p, sizeof v);
      return v;
    };
    switch (base) {
      case DType::Int8:
        out[i] = get(std::int8_t{});
        break;
      case DType::Int16:
        out[i] = get(std::int16_t{});
        break;
      case DType::Int32:
        out[i] = get(std::int32_t{});
        break;
      case DType::Int64:
        out[i] = get(std::int64_t{});
        break;
      case DType::UInt8:
        out[i] = get(std::uint8_t{});
        break;
      case DType::UInt16:
        out[i] = get(std::uint16_t{});
        break;
      case DType::UInt32:
        out[i] = get(std::uint32_t{});
        break;
      default: {
        const std::uint64_t u = get(std::uint64_t{});
        if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
          w.fail_data("enum value out of int64 range at index " + std::to_string(i) + " in");
        out[i] = static_cast<std::int64_t>(u);
      }
    }
  }
}

/// Reads `n` elements of stored type `file_type` (classified as `info`) into `out` as T.
/// `as_bool`: T is uint8 and every value becomes (v != 0) (NaN is an error).
template <class T>
void read_numeric(const Where& w, const Reader& rd, hid_t file_type, const TypeInfo& info, T* out,
                  std::size_t n, bool as_bool = false) {
  if (!info.ok) w.fail_data("unsupported dtype " + info.what + " (expected a numeric type) in");
  if (info.dtype == DType::String) w.fail_data("dtype (got string, expected a numeric type) in");
  if (n == 0) return;
  const bool same = !info.is_enum && info.dtype == dtype_of<T>();
  if (!as_bool && (same || (std::is_floating_point_v<T> && !info.is_enum))) {
    if (rd(native_type(dtype_of<T>()), out) < 0) w.fail_io("cannot read");
    return;
  }
  if (info.is_enum) {
    Handle mem(H5Tget_native_type(file_type, H5T_DIR_ASCEND), H5Tclose);
    std::vector<unsigned char> raw(n * dtype_size(info.base));
    if (!mem.valid() || rd(mem.get(), raw.data()) < 0) w.fail_io("cannot read");
    std::vector<std::int64_t> v;
    decode_ints(w, info.base, raw, n, v);
    for (std::size_t i = 0; i < n; ++i) {
      if (as_bool)
        out[i] = static_cast<T>(v[i] != 0);
      else
        store_int_checked(w, v[i], i, out[i]);
    }
  } else if (dtype_is_float(info.dtype)) {
    std::vector<double> v(n);
    if (rd(H5T_NATIVE_DOUBLE, v.data()) < 0) w.fail_io("cannot read");
    for (std::size_t i = 0; i < n; ++i) {
      if (as_bool) {
        if (std::isnan(v[i]))
          w.fail_data("NaN at index " + std::to_string(i) + " of a boolean read from");
        out[i] = static_cast<T>(v[i] != 0.0);
      } else {
        store_checked(w, v[i], i, out[i]);
      }
    }
  } else if (info.dtype == DType::UInt64) {
    std::vector<std::uint64_t> v(n);
    if (rd(H5T_NATIVE_UINT64, v.data()) < 0) w.fail_io("cannot read");
    for (std::size_t i = 0; i < n; ++i) {
      if (as_bool)
        out[i] = static_cast<T>(v[i] != 0);
      else
        store_int_checked(w, v[i], i, out[i]);
    }
  } else {
    std::vector<std::int64_t> v(n);
    if (rd(H5T_NATIVE_INT64, v.data()) < 0) w.fail_io("cannot read");
    for (std::size_t i = 0; i < n; ++i) {
      if (as_bool)
        out[i] = static_cast<T>(v[i] != 0);
      else
        store_int_checked(w, v[i], i, out[i]);
    }
  }
}

/// Reads a one-element string (fixed or variable length) of type `file_type`.
inline std::string read_string(const Where& w, const Reader& rd, hid_t file_type, hid_t space) {
  if (H5Tget_class(file_type) != H5T_STRING)
    w.fail_data("dtype (got non-string, expected string) in");
  if (H5Sget_simple_extent_npoints(space) != 1)
    w.fail_data("string value is not a scalar (got " +
                std::to_string(H5Sget_simple_extent_npoints(space)) + " elements, expected 1) in");
  const htri_t vlen = H5Tis_variable_str(file_type);
  if (vlen < 0) w.fail_io("cannot inspect string type of");
  if (vlen > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(file_type));
    char* p = nullptr;
    if (rd(mem.get(), &p) < 0) w.fail_io("cannot read string");
    std::string s = p ? p : "";
    Handle scalar(H5Screate(H5S_SCALAR), H5Sclose);
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.get(), scalar.get(), H5P_DEFAULT, &p);
#else
    H5Dvlen_reclaim(mem.get(), scalar.get(), H5P_DEFAULT, &p);
#endif
    return s;
  }
  const std::size_t size = H5Tget_size(file_type);
  if (size == 0 || size > (std::size_t{1} << 30))
    w.fail_data("implausible string size " + std::to_string(size) + " in");
  Handle mem(H5Tcopy(file_type), H5Tclose);
  std::vector<char> buf(size + 1, '\0');
  if (rd(mem.get(), buf.data()) < 0) w.fail_io("cannot read string");
  std::string s(buf.data(), std::strlen(buf.data()));
  if (H5Tget_strpad(file_type) == H5T_STR_SPACEPAD)
    while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

/// String type for writing: fixed-length ASCII (h5py `bytes`) or variable-length UTF-8 (`str`).
inline Handle string_type(const std::string& s, bool variable) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (variable) {
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
  } else {
    H5Tset_size(t.get(), s.empty() ? 1 : s.size());
    H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
    H5Tset_cset(t.get(), H5T_CSET_ASCII);
  }
  return t;
}

}  // namespace synthrl::h5::detail
