#pragma once
/// @file io/detail/hdf5_objects.hpp
/// Dataset and Group of io/hdf5.hpp (included at its end; include io/hdf5.hpp instead).

#include <algorithm>
#include <cstring>
#include <functional>
#include <optional>

#include "synthrl/io/hdf5.hpp"

namespace synthrl::h5 {

/// An open dataset.
class Dataset : public Object {
 public:
  Dataset(detail::Handle h, std::string file, std::string path)
      : Object(std::move(h), std::move(file), std::move(path)) {}

  [[nodiscard]] Space space() const {
    return Space(detail::Handle(H5Dget_space(h_.get()), H5Sclose));
  }
  [[nodiscard]] Type type() const { return Type(detail::Handle(H5Dget_type(h_.get()), H5Tclose)); }
  [[nodiscard]] Shape shape() const { return space().shape(); }
  [[nodiscard]] std::size_t rank() const { return shape().size(); }
  /// Number of elements (1 for a scalar). DataError for a count the file cannot hold, as the
  /// reads refuse it, so that no caller sizes a buffer by a corrupt header first.
  [[nodiscard]] std::size_t size() const { return checked_size("h5::Dataset::size", 1); }
  /// Stored dtype; DataError for unsupported types (compound, half floats, ...).
  [[nodiscard]] DType dtype() const {
    const Type t = type();
    if (!t.supported())
      where("h5::Dataset::dtype").fail_data("unsupported dtype " + t.name() + " of");
    return t.dtype();
  }

  /// Reads every element (row-major) into `out[0..n)`, converting to T; n must equal size().
  template <class T>
  void read_into(T* out, std::size_t n) const {
    static_assert(detail::kIoType<T>, "read_into: unsupported element type");
    read_impl(out, n, false, "h5::Dataset::read_into");
  }
  /// All elements as T (row-major).
  template <class T>
  [[nodiscard]] std::vector<T> read() const {
    std::vector<T> v(checked_size("h5::Dataset::read", sizeof(T)));
    read_impl(v.data(), v.size(), false, "h5::Dataset::read");
    return v;
  }
  /// All elements as booleans, one byte each: 1 where the stored value is non-zero.
  [[nodiscard]] std::vector<std::uint8_t> read_bool() const {
    std::vector<std::uint8_t> v(checked_size("h5::Dataset::read_bool", 1));
    read_impl(v.data(), v.size(), true, "h5::Dataset::read_bool");
    return v;
  }
  /// A rank-2 dataset as a (rows, cols) matrix; rank 1 gives (n, 1), a scalar (1, 1).
  template <class T>
  [[nodiscard]] Mat<T> read_matrix() const {
    const Shape s = shape();
    if (s.size() > 2)
      where("h5::Dataset::read_matrix")
          .fail_data("rank (got " + std::to_string(s.size()) + ", expected <= 2) of");
    const Index r = s.empty() ? 1 : static_cast<Index>(s[0]);
    const Index c = s.size() == 2 ? static_cast<Index>(s[1]) : 1;
    checked_size("h5::Dataset::read_matrix", sizeof(T));
    Mat<T> m(r, c);
    read_impl(m.data(), static_cast<std::size_t>(m.size()), false, "h5::Dataset::read_matrix");
    return m;
  }
  /// A scalar (or one-element) string dataset.
  [[nodiscard]] std::string read_string() const {
    const Type t = type();
    const Space s = space();
    return detail::read_string(where("h5::Dataset::read_string"), detail::Reader{h_.get(), false},
                               t.id(), s.id());
  }
  /// The dataset bit-exact in its stored dtype (strings: scalar only).
  [[nodiscard]] NdArray read_array() const {
    NdArray a;
    a.dtype = dtype();
    if (a.dtype == DType::String) {
      a.text = read_string();
      return a;
    }
    a.shape = shape();
    a.bytes.resize(checked_size("h5::Dataset::read_array", dtype_size(a.dtype)) *
                   dtype_size(a.dtype));
    const auto w = where("h5::Dataset::read_array");
    if (a.bytes.empty()) return a;
    const Type t = type();
    const detail::Reader rd{h_.get(), false};
    if (t.info().is_enum) {  // bool or other enum: raw base integers in native order
      detail::Handle mem(H5Tget_native_type(t.id(), H5T_DIR_ASCEND), H5Tclose);
      if (!mem.valid() || rd(mem.get(), a.bytes.data()) < 0) w.fail_io("cannot read");
      if (a.dtype == DType::Bool)
        for (auto& b : a.bytes) b = static_cast<std::byte>(b != std::byte{0});
    } else if (rd(detail::native_type(a.dtype), a.bytes.data()) < 0) {
      w.fail_io("cannot read");
    }
    return a;
  }

 private:
  friend class Group;
  [[nodiscard]] detail::Where where(const char* method) const { return {method, file_, path_}; }
  /// Element count, refusing sizes the file cannot plausibly hold (corrupt headers would
  /// otherwise ask for terabytes). Gzip compresses at most ~1032:1.
  std::size_t checked_size(const char* method, std::size_t elem) const {
    const auto w = where(method);
    const std::size_t n = detail::checked_count(shape(), w);
    hsize_t file_size = 0;
    detail::Handle fid(H5Iget_file_id(h_.get()), H5Fclose);
    if (fid.valid()) H5Fget_filesize(fid.get(), &file_size);
    const hsize_t stored = H5Dget_storage_size(h_.get());
    const double limit =
        1100.0 * static_cast<double>(std::max(file_size, stored)) + double(1 << 26);
    if (static_cast<double>(n) * static_cast<double>(std::max<std::size_t>(elem, 8)) > limit)
      w.fail_data("dataset claims " + std::to_string(n) +
                  " elements, more than the file can hold, in");
    return n;
  }
  template <class T>
  void read_impl(T* out, std::size_t n, bool as_bool, const char* method) const {
    const std::size_t want = checked_size(method, sizeof(T));
    if (n != want)
      throw InvalidArgument(std::string(method) + ": buffer size (got " + std::to_string(n) +
                            ", expected " + std::to_string(want) + ") for '" + file_ + ":" + path_ +
                            "'");
    const Type t = type();
    detail::read_numeric(where(method), detail::Reader{h_.get(), false}, t.id(), t.info(), out, n,
                         as_bool);
  }
};

/// An open group (the root group of a file is `File::root()`).
class Group : public Object {
 public:
  Group(detail::Handle h, std::string file, std::string path)
      : Object(std::move(h), std::move(file), std::move(path)) {}

  /// Whether `rel` (may contain '/') names an existing object.
  [[nodiscard]] bool exists(const std::string& rel) const {
    if (rel.empty()) return false;
    std::size_t pos = 0;
    while (true) {
      const std::size_t slash = rel.find('/', pos);
      const std::string prefix = rel.substr(0, slash);
      if (!prefix.empty() && H5Lexists(h_.get(), prefix.c_str(), H5P_DEFAULT) <= 0) {
        detail::error_text();
        return false;
      }
      if (slash == std::string::npos) break;
      pos = slash + 1;
    }
    return H5Oexists_by_name(h_.get(), rel.c_str(), H5P_DEFAULT) > 0;
  }
  /// Kind of the existing member `rel`; DataError if missing.
  [[nodiscard]] Kind kind(const std::string& rel) const {
    if (!exists(rel)) fail_missing("h5::Group::kind", rel);
    detail::Handle o(H5Oopen(h_.get(), rel.c_str(), H5P_DEFAULT), H5Oclose);
    if (!o.valid())
      throw IoError(detail::message("h5::Group::kind", "cannot open", file_, child_path(rel)));
    const H5I_type_t t = H5Iget_type(o.get());
    return t == H5I_GROUP ? Kind::Group : t == H5I_DATASET ? Kind::Dataset : Kind::Other;
  }
  /// Opens dataset `rel`; DataError naming it if missing or not a dataset.
  [[nodiscard]] Dataset dataset(const std::string& rel) const {
    if (kind(rel) != Kind::Dataset)
      throw DataError(
          detail::message("h5::Group::dataset", "not a dataset:", file_, child_path(rel)));
    detail::Handle d(H5Dopen2(h_.get(), rel.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.valid())
      throw IoError(
          detail::message("h5::Group::dataset", "cannot open dataset", file_, child_path(rel)));
    return Dataset(std::move(d), file_, child_path(rel));
  }
  /// Opens group `rel`; DataError naming it if missing or not a group.
  [[nodiscard]] Group group(const std::string& rel) const {
    if (kind(rel) != Kind::Group)
      throw DataError(detail::message("h5::Group::group", "not a group:", file_, child_path(rel)));
    detail::Handle g(H5Gopen2(h_.get(), rel.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.valid())
      throw IoError(
          detail::message("h5::Group::group", "cannot open group", file_, child_path(rel)));
    return Group(std::move(g), file_, child_path(rel));
  }
  /// Creates group `rel` and any missing parents; opens it if it already exists.
  /// `track_order` records creation order (h5py track_order=True, as Minari does).
  Group create_group(const std::string& rel, bool track_order = false) const {
    if (exists(rel)) return group(rel);
    detail::Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    detail::Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    if (track_order)
      H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    detail::Handle g(H5Gcreate2(h_.get(), rel.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT),
                     H5Gclose);
    if (!g.valid())
      throw IoError(detail::message("h5::Group::create_group", "cannot create group", file_,
                                    child_path(rel)));
    return Group(std::move(g), file_, child_path(rel));
  }
  /// Direct member names, in creation order when tracked, else name order (as h5py `keys()`).
  [[nodiscard]] std::vector<std::string> members() const {
    H5G_info_t info;
    if (H5Gget_info(h_.get(), &info) < 0)
      throw IoError(detail::message("h5::Group::members", "cannot list group", file_, path_));
    H5_index_t index = H5_INDEX_NAME;
    detail::Handle gcpl(H5Gget_create_plist(h_.get()), H5Pclose);
    unsigned flags = 0;
    if (gcpl.valid() && H5Pget_link_creation_order(gcpl.get(), &flags) >= 0 &&
        (flags & H5P_CRT_ORDER_INDEXED))
      index = H5_INDEX_CRT_ORDER;
    std::vector<std::string> out;
    out.reserve(info.nlinks);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len =
          H5Lget_name_by_idx(h_.get(), ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0)
        throw IoError(
            detail::message("h5::Group::members", "cannot read member names of", file_, path_));
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      H5Lget_name_by_idx(h_.get(), ".", index, H5_ITER_INC, i, name.data(), name.size(),
                         H5P_DEFAULT);
      name.resize(static_cast<std::size_t>(len));
      out.push_back(std::move(name));
    }
    return out;
  }
  /// Every member below this group, depth first, parents before children (h5py visititems);
  /// paths are relative ("infos", "infos/qpos"). Dangling links are reported as Kind::Other.
  [[nodiscard]] std::vector<Member> visit() const {
    std::vector<Member> out;
    visit_into(*this, "", out, 0);
    return out;
  }

  /// Writes a new dataset of `shape` from `data` (prod(shape) elements of T, row-major).
  template <class T>
  Dataset write(const std::string& name, const T* data, const Shape& shape,
                const WriteOptions& opt = {}) const {
    static_assert(detail::kIoType<T>, "write: unsupported element type");
    return write_raw(name, detail::native_type(dtype_of<T>()), detail::native_type(dtype_of<T>()),
                     data, shape, sizeof(T), opt);
  }
  template <class T>
  Dataset write(const std::string& name, const std::vector<T>& v,
                const WriteOptions& opt = {}) const {
    return write(name, v.data(), Shape{v.size()}, opt);
  }
  /// A matrix as a (rows, cols) dataset.
  template <class T>
  Dataset write(const std::string& name, const Mat<T>& m, const WriteOptions& opt = {}) const {
    return write(name, m.data(),
                 Shape{static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())},
                 opt);
  }
  /// A scalar numeric dataset (`metadata/iteration`).
  template <class T>
  Dataset write_scalar(const std::string& name, T v) const {
    return write(name, &v, Shape{});
  }
  /// Booleans (any non-zero byte is true) as h5py's bool enum.
  Dataset write_bool(const std::string& name, const std::uint8_t* data, const Shape& shape,
                     const WriteOptions& opt = {}) const {
    const std::size_t n =
        detail::checked_count(shape, {"h5::Group::write_bool", file_, child_path(name)});
    std::vector<std::int8_t> b(n);
    for (std::size_t i = 0; i < n; ++i) b[i] = data[i] ? 1 : 0;
    const auto t = detail::bool_type();
    return write_raw(name, t.get(), t.get(), b.data(), shape, 1, opt);
  }
  Dataset write_bool(const std::string& name, const std::vector<std::uint8_t>& v,
                     const WriteOptions& opt = {}) const {
    return write_bool(name, v.data(), Shape{v.size()}, opt);
  }
  /// A scalar string dataset; Fixed = numpy bytes (D4RL `metadata/algorithm`).
  Dataset write_string(const std::string& name, const std::string& value,
                       StringKind kind = StringKind::Fixed) const {
    const auto t = detail::string_type(value, kind == StringKind::Variable);
    const char* p = value.c_str();
    std::string padded = value.empty() ? std::string(1, '\0') : value;
    const void* data = kind == StringKind::Variable ? static_cast<const void*>(&p) : padded.data();
    return write_raw(name, t.get(), t.get(), data, Shape{}, 0, {});
  }
  /// An NdArray in its own dtype (bit-exact round trip of `Dataset::read_array`).
  Dataset write_array(const std::string& name, const NdArray& a,
                      const WriteOptions& opt = {}) const {
    if (a.dtype == DType::String) return write_string(name, a.text);
    if (a.bytes.size() != a.size() * dtype_size(a.dtype))
      throw InvalidArgument("h5::Group::write_array: byte count (got " +
                            std::to_string(a.bytes.size()) + ", expected " +
                            std::to_string(a.size() * dtype_size(a.dtype)) + ")");
    if (a.dtype == DType::Bool)
      return write_bool(name, reinterpret_cast<const std::uint8_t*>(a.bytes.data()), a.shape, opt);
    const hid_t t = detail::native_type(a.dtype);
    return write_raw(name, t, t, a.bytes.data(), a.shape, dtype_size(a.dtype), opt);
  }

 private:
  static void visit_into(const Group& g, const std::string& prefix, std::vector<Member>& out,
                         int depth) {
    if (depth > 64)
      throw DataError(
          detail::message("h5::Group::visit", "groups nested deeper than 64 in", g.file_, g.path_));
    for (const auto& name : g.members()) {
      const std::string rel = prefix.empty() ? name : prefix + "/" + name;
      Kind k = Kind::Other;
      if (g.exists(name)) k = g.kind(name);
      out.push_back({rel, k});
      if (k == Kind::Group) visit_into(g.group(name), rel, out, depth + 1);
    }
  }
  [[noreturn]] void fail_missing(const char* method, const std::string& rel) const {
    throw DataError(detail::message(method, "missing", file_, child_path(rel)));
  }
  Dataset write_raw(const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                    const Shape& shape, std::size_t elem, const WriteOptions& opt) const {
    const detail::Where w{"h5::Group::write", file_, child_path(name)};
    if (opt.gzip < 0 || opt.gzip > 9)
      throw InvalidArgument("h5::Group::write: gzip level (got " + std::to_string(opt.gzip) +
                            ", expected 0..9)");
    if (exists(name))
      throw InvalidArgument(
          detail::message("h5::Group::write", "dataset already exists:", file_, child_path(name)));
    const std::size_t n = detail::checked_count(shape, w);
    const Space space = Space::of(shape);
    detail::Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    detail::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (opt.gzip > 0 && !shape.empty() && n > 0 && elem > 0) {
      std::vector<hsize_t> chunk(shape.begin(), shape.end());
      std::size_t row_bytes = elem;
      for (std::size_t i = 1; i < shape.size(); ++i) row_bytes *= shape[i];
      std::size_t rows =
          opt.chunk_rows ? opt.chunk_rows : std::max<std::size_t>(1, (256u << 10) / row_bytes);
      chunk[0] = std::min<hsize_t>(shape[0], rows);
      H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(opt.gzip));
    }
    detail::Handle d(H5Dcreate2(h_.get(), name.c_str(), file_type, space.id(), lcpl.get(),
                                dcpl.get(), H5P_DEFAULT),
                     H5Dclose);
    if (!d.valid()) w.fail_io("cannot create dataset");
    if (n > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
      w.fail_io("cannot write dataset");
    return Dataset(std::move(d), file_, child_path(name));
  }
};

}  // namespace synthrl::h5
