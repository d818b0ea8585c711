#pragma once
/// @file io/hdf5.hpp
/// RAII wrapper of the HDF5 C API (needs `synthrl::hdf5`). h5py-compatible on disk:
///   bool  -> H5T_ENUM {FALSE 0, TRUE 1} over int8 (what h5py writes and reads as numpy bool);
///   bytes -> fixed-length ASCII string (D4RL `metadata/algorithm`); str -> variable UTF-8;
///   gzip  -> chunked dataset with the DEFLATE filter (D4RL writes level 4... any 1-9 here).
///
///   auto f = h5::File::create("out.h5");          // writes out.h5.tmp-XXXXXX beside out.h5
///   f.root().write("observations", obs);          // Mat<float> (N, obs_dim)
///   f.root().create_group("metadata").write_string("algorithm", "SAC");
///   f.commit();                                   // close + rename; no commit => temp removed
///
///   auto g = h5::File::open("in.h5");
///   std::vector<float> r = g.root().dataset("rewards").read<float>();   // any numeric dtype
///   for (auto& m : g.root().visit()) ...         // every member, recursively (h5py visititems)
///
/// Failures throw `IoError` (cannot open/read/write) or `DataError` (wrong layout, dtype, value)
/// with the file and object path in the message. HDF5's own error printing is silenced.
/// Not thread-safe (Debian's serial HDF5 is not): use one thread per process for I/O.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "synthrl/core/error.hpp"
#include "synthrl/core/nd_array.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/detail/hdf5_handle.hpp"
#include "synthrl/io/detail/hdf5_read.hpp"

namespace synthrl::h5 {

using Shape = std::vector<std::size_t>;  ///< dataset dimensions, row-major; empty = scalar

/// What a group member is.
enum class Kind { Group, Dataset, Other };

/// One member found by `Group::visit`: path relative to the visited group ("infos/qpos").
struct Member {
  std::string path;
  Kind kind;
};

/// Dataset creation options.
struct WriteOptions {
  int gzip = 0;                ///< 0 = contiguous, 1..9 = chunked + DEFLATE at that level
  std::size_t chunk_rows = 0;  ///< rows per chunk when compressed; 0 = about 256 KiB per chunk
};

/// How a string is stored.
enum class StringKind { Fixed, Variable };

namespace detail {
/// Element type a caller may read into / write from.
template <class T>
inline constexpr bool kIoType =
    std::is_same_v<T, float> || std::is_same_v<T, double> || std::is_same_v<T, std::int8_t> ||
    std::is_same_v<T, std::int16_t> || std::is_same_v<T, std::int32_t> ||
    std::is_same_v<T, std::int64_t> || std::is_same_v<T, std::uint8_t> ||
    std::is_same_v<T, std::uint16_t> || std::is_same_v<T, std::uint32_t> ||
    std::is_same_v<T, std::uint64_t>;

inline std::size_t checked_count(const Shape& s, const Where& w) {
  std::size_t n = 1;
  for (auto d : s)
    if (d != 0 && n > std::numeric_limits<std::size_t>::max() / 8 / d)
      w.fail_data("implausible shape of");
    else
      n *= d;
  return n;
}
}  // namespace detail

/// A dataspace: the shape of a dataset or attribute.
class Space {
 public:
  explicit Space(detail::Handle h) : h_(std::move(h)) {}
  /// Dimensions; empty for a scalar. Throws DataError for null/invalid spaces.
  [[nodiscard]] Shape shape() const {
    const int rank = H5Sget_simple_extent_ndims(h_.get());
    if (rank < 0 || rank > 32)
      throw DataError("h5::Space::shape: invalid dataspace (got rank " + std::to_string(rank) +
                      ")");
    std::vector<hsize_t> d(static_cast<std::size_t>(rank));
    if (rank > 0) H5Sget_simple_extent_dims(h_.get(), d.data(), nullptr);
    return Shape(d.begin(), d.end());
  }
  [[nodiscard]] hid_t id() const { return h_.get(); }
  /// A simple dataspace of `shape` (scalar when empty).
  static Space of(const Shape& shape) {
    if (shape.empty()) return Space(detail::Handle(H5Screate(H5S_SCALAR), H5Sclose));
    std::vector<hsize_t> d(shape.begin(), shape.end());
    return Space(
        detail::Handle(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose));
  }

 private:
  detail::Handle h_;
};

/// A datatype and its classification.
class Type {
 public:
  explicit Type(detail::Handle h) : h_(std::move(h)), info_(detail::classify(h_.get())) {}
  [[nodiscard]] bool supported() const { return info_.ok; }
  /// synthrl dtype (enums other than h5py's bool report their integer base).
  [[nodiscard]] DType dtype() const {
    if (!info_.ok)
      throw DataError("h5::Type::dtype: unsupported dtype (got " + info_.what +
                      ", expected numeric or string)");
    return info_.dtype;
  }
  /// "float32", ..., or the unsupported class ("compound").
  [[nodiscard]] std::string name() const { return info_.ok ? dtype_name(info_.dtype) : info_.what; }
  [[nodiscard]] const detail::TypeInfo& info() const { return info_; }
  [[nodiscard]] hid_t id() const { return h_.get(); }

 private:
  detail::Handle h_;
  detail::TypeInfo info_;
};

/// An open attribute.
class Attribute {
 public:
  Attribute(detail::Handle h, std::string file, std::string object)
      : h_(std::move(h)), file_(std::move(file)), object_(std::move(object)) {}
  [[nodiscard]] Type type() const { return Type(detail::Handle(H5Aget_type(h_.get()), H5Tclose)); }
  [[nodiscard]] Shape shape() const {
    return Space(detail::Handle(H5Aget_space(h_.get()), H5Sclose)).shape();
  }
  /// A one-element numeric attribute as T (checked conversion; bools give 0/1).
  template <class T>
  [[nodiscard]] T read_scalar() const {
    static_assert(detail::kIoType<T>);
    const Type t = type();
    const detail::Where w{"h5::Attribute::read_scalar", file_, object_};
    const Space s(detail::Handle(H5Aget_space(h_.get()), H5Sclose));
    if (H5Sget_simple_extent_npoints(s.id()) != 1) w.fail_data("attribute is not a scalar");
    T v{};
    detail::read_numeric(w, detail::Reader{h_.get(), true}, t.id(), t.info(), &v, 1);
    return v;
  }
  /// A numeric attribute of any shape, flattened.
  template <class T>
  [[nodiscard]] std::vector<T> read_vector() const {
    const detail::Where w{"h5::Attribute::read_vector", file_, object_};
    const Type t = type();
    const std::size_t n = detail::checked_count(shape(), w);
    std::vector<T> v(n);
    detail::read_numeric(w, detail::Reader{h_.get(), true}, t.id(), t.info(), v.data(), n);
    return v;
  }
  /// A scalar string attribute (fixed or variable length).
  [[nodiscard]] std::string read_string() const {
    const Type t = type();
    const Space s(detail::Handle(H5Aget_space(h_.get()), H5Sclose));
    return detail::read_string({"h5::Attribute::read_string", file_, object_},
                               detail::Reader{h_.get(), true}, t.id(), s.id());
  }

 private:
  detail::Handle h_;
  std::string file_, object_;
};

/// Base of Group and Dataset: an open object with attributes.
class Object {
 public:
  [[nodiscard]] const std::string& file() const { return file_; }
  /// Absolute path inside the file ("/infos/qpos").
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] hid_t id() const { return h_.get(); }

  [[nodiscard]] bool has_attr(const std::string& name) const {
    return H5Aexists(h_.get(), name.c_str()) > 0;
  }
  /// Attribute names in name order.
  [[nodiscard]] std::vector<std::string> attr_names() const {
    std::vector<std::string> out;
    hsize_t idx = 0;
    auto cb = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
      return 0;
    };
    if (H5Aiterate2(h_.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &out) < 0)
      throw IoError(
          detail::message("h5::Object::attr_names", "cannot list attributes of", file_, path_));
    return out;
  }
  /// Opens attribute `name`; DataError naming it if missing.
  [[nodiscard]] Attribute attribute(const std::string& name) const {
    if (!has_attr(name))
      throw DataError(detail::message("h5::Object::attribute",
                                      "missing attribute '" + name + "' on", file_, path_));
    detail::Handle a(H5Aopen(h_.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.valid())
      throw IoError(detail::message("h5::Object::attribute",
                                    "cannot open attribute '" + name + "' of", file_, path_));
    return Attribute(std::move(a), file_, path_ + "@" + name);
  }
  template <class T>
  [[nodiscard]] T read_attr(const std::string& name) const {
    if constexpr (std::is_same_v<T, std::string>)
      return attribute(name).read_string();
    else
      return attribute(name).template read_scalar<T>();
  }
  /// Writes (or replaces) a scalar numeric attribute stored as T.
  template <class T>
  void write_attr(const std::string& name, T value) const {
    static_assert(detail::kIoType<T> || std::is_same_v<T, bool>);
    if constexpr (std::is_same_v<T, bool>) {
      const auto t = detail::bool_type();
      const std::int8_t v = value ? 1 : 0;
      write_attr_raw(name, t.get(), Space::of({}), &v);
    } else {
      write_attr_raw(name, detail::native_type(dtype_of<T>()), Space::of({}), &value);
    }
  }
  /// Writes (or replaces) a string attribute; Variable = h5py `str`, Fixed = numpy bytes.
  void write_attr(const std::string& name, const std::string& value,
                  StringKind kind = StringKind::Variable) const {
    const auto t = detail::string_type(value, kind == StringKind::Variable);
    if (kind == StringKind::Variable) {
      const char* p = value.c_str();
      write_attr_raw(name, t.get(), Space::of({}), &p);
    } else {
      std::string padded = value.empty() ? std::string(1, '\0') : value;
      write_attr_raw(name, t.get(), Space::of({}), padded.data());
    }
  }
  void write_attr(const std::string& name, const char* value) const {
    write_attr(name, std::string(value));
  }

 protected:
  Object(detail::Handle h, std::string file, std::string path)
      : h_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}
  void write_attr_raw(const std::string& name, hid_t type, const Space& space,
                      const void* data) const {
    if (has_attr(name)) H5Adelete(h_.get(), name.c_str());
    detail::Handle a(H5Acreate2(h_.get(), name.c_str(), type, space.id(), H5P_DEFAULT, H5P_DEFAULT),
                     H5Aclose);
    if (!a.valid() || H5Awrite(a.get(), type, data) < 0)
      throw IoError(detail::message("h5::Object::write_attr",
                                    "cannot write attribute '" + name + "' of", file_, path_));
  }
  std::string child_path(const std::string& rel) const {
    return path_ == "/" ? "/" + rel : path_ + "/" + rel;
  }

  detail::Handle h_;
  std::string file_, path_;
};

}  // namespace synthrl::h5

#include "synthrl/io/detail/hdf5_file.hpp"
#include "synthrl/io/detail/hdf5_objects.hpp"
