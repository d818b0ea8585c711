#pragma once
/// @file io/detail/hdf5_handle.hpp
/// Internals of io/hdf5.hpp: the owning id wrapper, HDF5 error silencing and error-stack text,
/// and the mapping between HDF5 datatypes and `synthrl::DType`.

#include <hdf5.h>

#include <cstdint>
#include <cstring>
#include <mutex>
#include <string>
#include <utility>

#include "synthrl/core/error.hpp"
#include "synthrl/core/nd_array.hpp"

namespace synthrl::h5::detail {

/// Turns off HDF5's automatic error printing (once per process); failures become exceptions.
/// Also keeps HDF5 from closing files in an exit handler: a file whose flush failed (a full
/// disk) would crash it there, after the error was reported. Every file is closed by its owner.
inline void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5dont_atexit();
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

/// The innermost HDF5 error description of the current stack ("" if none); clears the stack.
inline std::string error_text() {
  std::string out;
  auto walk = [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
    auto* s = static_cast<std::string*>(data);
    if (s->empty() && e && e->desc) *s = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk, &out);
  H5Eclear2(H5E_DEFAULT);
  return out;
}

/// "<where>: <what> '<file>:<object>' [(hdf5: <why>)]".
inline std::string message(const std::string& where, const std::string& what,
                           const std::string& file, const std::string& object) {
  std::string m = where + ": " + what + " '" + file;
  if (!object.empty()) m += ":" + object;
  m += "'";
  const std::string why = error_text();
  if (!why.empty()) m += " (hdf5: " + why + ")";
  return m;
}

/// Owning HDF5 id; closes with the matching H5*close. Move-only.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      close_ = o.close_;
    }
    return *this;
  }
  ~Handle() { reset(); }
  void reset() noexcept {
    if (id_ >= 0 && close_ && H5Iis_valid(id_) > 0) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  [[nodiscard]] hid_t get() const { return id_; }
  [[nodiscard]] bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

/// Native memory type of a numeric DType (not Bool/String). Library-owned: do not close.
inline hid_t native_type(DType t) {
  switch (t) {
    case DType::Float32:
      return H5T_NATIVE_FLOAT;
    case DType::Float64:
      return H5T_NATIVE_DOUBLE;
    case DType::Int8:
      return H5T_NATIVE_INT8;
    case DType::Int16:
      return H5T_NATIVE_INT16;
    case DType::Int32:
      return H5T_NATIVE_INT32;
    case DType::Int64:
      return H5T_NATIVE_INT64;
    case DType::UInt8:
      return H5T_NATIVE_UINT8;
    case DType::UInt16:
      return H5T_NATIVE_UINT16;
    case DType::UInt32:
      return H5T_NATIVE_UINT32;
    case DType::UInt64:
      return H5T_NATIVE_UINT64;
    case DType::Bool:
    case DType::String:
      break;
  }
  return H5I_INVALID_HID;
}

/// h5py's bool: H5T_ENUM {FALSE 0, TRUE 1} over native int8.
inline Handle bool_type() {
  Handle t(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
  const std::int8_t f = 0, tr = 1;
  H5Tenum_insert(t.get(), "FALSE", &f);
  H5Tenum_insert(t.get(), "TRUE", &tr);
  return t;
}

/// Integer DType from size and sign; false if no match.
inline bool int_dtype(std::size_t size, bool is_signed, DType& out) {
  switch (size) {
    case 1:
      out = is_signed ? DType::Int8 : DType::UInt8;
      return true;
    case 2:
      out = is_signed ? DType::Int16 : DType::UInt16;
      return true;
    case 4:
      out = is_signed ? DType::Int32 : DType::UInt32;
      return true;
    case 8:
      out = is_signed ? DType::Int64 : DType::UInt64;
      return true;
    default:
      return false;
  }
}

/// How a stored HDF5 type maps to synthrl: `dtype`, whether it is an enum (read via its integer
/// base), and the base integer DType of enums. `ok == false` for unsupported classes, `what`
/// then names the class (compound, half float, ...).
struct TypeInfo {
  bool ok = false;
  DType dtype = DType::Float32;
  bool is_enum = false;
  DType base = DType::Int8;  ///< integer base of an enum
  std::string what;
};

inline bool is_h5py_bool(hid_t enum_type) {
  if (H5Tget_nmembers(enum_type) != 2) return false;
  long long vf = -1, vt = -1;
  Handle super(H5Tget_super(enum_type), H5Tclose);
  if (!super.valid() || H5Tget_size(super.get()) > 8) return false;
  std::int64_t v = 0;
  // Compare names after converting the member values (stored in the base type) to int64.
  for (unsigned i = 0; i < 2; ++i) {
    char* name = H5Tget_member_name(enum_type, i);
    if (!name) return false;
    const std::string n = name;
    H5free_memory(name);
    unsigned char raw[16] = {};
    if (H5Tget_member_value(enum_type, i, raw) < 0) return false;
    if (H5Tconvert(super.get(), H5T_NATIVE_INT64, 1, raw, nullptr, H5P_DEFAULT) < 0) return false;
    std::memcpy(&v, raw, sizeof v);
    if (n == "FALSE")
      vf = v;
    else if (n == "TRUE")
      vt = v;
  }
  return vf == 0 && vt == 1;
}

inline TypeInfo classify(hid_t type) {
  TypeInfo info;
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  switch (cls) {
    case H5T_FLOAT:
      if (size == 4) {
        info.ok = true;
        info.dtype = DType::Float32;
      } else if (size == 8) {
        info.ok = true;
        info.dtype = DType::Float64;
      } else
        info.what = "float of " + std::to_string(size) + " bytes";
      return info;
    case H5T_INTEGER:
      info.ok = int_dtype(size, H5Tget_sign(type) == H5T_SGN_2, info.dtype);
      if (!info.ok) info.what = "integer of " + std::to_string(size) + " bytes";
      return info;
    case H5T_ENUM: {
      Handle super(H5Tget_super(type), H5Tclose);
      if (!super.valid() || H5Tget_class(super.get()) != H5T_INTEGER ||
          !int_dtype(H5Tget_size(super.get()), H5Tget_sign(super.get()) == H5T_SGN_2, info.base)) {
        info.what = "enum with a non-integer base";
        return info;
      }
      info.ok = true;
      info.is_enum = true;
      info.dtype = is_h5py_bool(type) ? DType::Bool : info.base;
      return info;
    }
    case H5T_STRING:
      info.ok = true;
      info.dtype = DType::String;
      return info;
    case H5T_COMPOUND:
      info.what = "compound";
      return info;
    case H5T_BITFIELD:
      info.what = "bitfield";
      return info;
    case H5T_OPAQUE:
      info.what = "opaque";
      return info;
    case H5T_REFERENCE:
      info.what = "reference";
      return info;
    case H5T_VLEN:
      info.what = "variable-length sequence";
      return info;
    case H5T_ARRAY:
      info.what = "array type";
      return info;
    case H5T_TIME:
      info.what = "time";
      return info;
    default:
      info.what = "unknown type class";
      return info;
  }
}

}  // namespace synthrl::h5::detail
