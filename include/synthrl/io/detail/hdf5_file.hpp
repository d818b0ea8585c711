#pragma once
/// @file io/detail/hdf5_file.hpp
/// File of io/hdf5.hpp (included at its end; include io/hdf5.hpp instead).

#include <memory>
#include <optional>

#include "synthrl/io/atomic_file.hpp"
#include "synthrl/io/detail/hdf5_objects.hpp"

namespace synthrl::h5 {

/// An HDF5 file: `open` (read-only or read-write) or `create` (atomic: temp file + commit()).
class File {
 public:
  /// Opens an existing file. IoError if it cannot be opened, InvalidArgument if it is not a
  /// regular file (a folder, FIFO or device: a FIFO would block, /dev/zero never end), DataError
  /// if it is not HDF5.
  static File open(const std::string& path, bool writable = false) {
    detail::silence_errors();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
      throw IoError("h5::File::open: no such file '" + path + "'");
    if (!std::filesystem::is_regular_file(path, ec))
      throw InvalidArgument("h5::File::open: '" + path +
                            "' is not a regular file (expected an HDF5 file)");
    if (H5Fis_hdf5(path.c_str()) <= 0) {
      detail::error_text();
      throw DataError("h5::File::open: not an HDF5 file '" + path + "'");
    }
    detail::Handle f(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl().get()),
                     H5Fclose);
    if (!f.valid())
      throw DataError(
          detail::message("h5::File::open", "cannot open (corrupt or truncated?)", path, ""));
    return File(std::move(f), path, nullptr);
  }
  /// Creates `path` atomically: data goes to `<path>.tmp-XXXXXX`; `commit()` renames it.
  static File create(const std::string& path) {
    detail::silence_errors();
    auto tmp = std::make_unique<AtomicFile>(path);
    auto access = fapl();
    // HDF5 1.8 file format (readable by every HDF5 >= 1.8 and h5py): object headers, superblock
    // and indexes carry checksums, so corrupted metadata is detected instead of decoded.
    H5Pset_libver_bounds(access.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
    detail::Handle f(H5Fcreate(tmp->temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()),
                     H5Fclose);
    if (!f.valid())
      throw IoError(detail::message("h5::File::create", "cannot create", tmp->temp_path(), ""));
    return File(std::move(f), path, std::move(tmp));
  }
  File(File&&) noexcept = default;
  File& operator=(File&&) noexcept = default;
  /// Closes; a created file that was not committed is removed.
  ~File() {
    root_.reset();
    file_.reset();
  }

  [[nodiscard]] const Group& root() const { return *root_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  /// Flushes, closes (every object still open in this file is closed too) and renames the
  /// temporary file onto the target. Only for files from `create`.
  void commit() {
    if (!atomic_)
      throw LogicError("h5::File::commit: file was not created with File::create ('" + path_ +
                       "')");
    if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0)
      throw IoError(detail::message("h5::File::commit", "cannot flush", path_, ""));
    root_.reset();
    const hid_t id = file_.get();
    const herr_t closed = H5Fclose(id);
    file_ = detail::Handle();  // closed (or, after a failed close, left to HDF5)
    if (closed < 0)            // never publish a file whose close failed
      throw IoError(detail::message("h5::File::commit", "cannot close", path_, ""));
    atomic_->commit();
    atomic_.reset();
  }

 private:
  File(detail::Handle f, std::string path, std::unique_ptr<AtomicFile> atomic)
      : file_(std::move(f)), path_(std::move(path)), atomic_(std::move(atomic)) {
    detail::Handle g(H5Gopen2(file_.get(), "/", H5P_DEFAULT), H5Gclose);
    if (!g.valid())
      throw DataError(detail::message("h5::File::open", "cannot open root group of", path_, ""));
    root_.emplace(std::move(g), path_, "/");
  }
  /// Strong close: closing the file closes every object of it, so commit() never leaves it open.
  static detail::Handle fapl() {
    detail::Handle p(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fclose_degree(p.get(), H5F_CLOSE_STRONG);
    return p;
  }
  std::optional<Group> root_;
  detail::Handle file_;
  std::string path_;
  std::unique_ptr<AtomicFile> atomic_;
};

}  // namespace synthrl::h5
