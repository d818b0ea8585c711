#pragma once
/// @file io/atomic_file.hpp
/// Write-then-rename: a file is never visible half-written.
///
///   AtomicFile f("run/summary.json");   // creates run/summary.json.tmp-XXXXXX (same directory)
///   write(f.temp_path(), ...);           // any writer: ofstream, HDF5, ...
///   f.commit();                          // rename(temp, target): atomic on POSIX file systems
///   // destroyed without commit(): the temporary file is removed, the target is untouched.
///
/// The temporary name is unique (created with O_EXCL), so concurrent writers of the same target
/// never share a temporary file; the last commit wins. Needs only POSIX and the standard library
/// (no HDF5).

#include <fcntl.h>   // open
#include <unistd.h>  // close, fsync

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#include "synthrl/core/error.hpp"

namespace synthrl {

/// A temporary file beside `target` that replaces `target` on `commit()`.
class AtomicFile {
 public:
  /// Creates the (empty) temporary file `<target>.tmp-XXXXXX`; throws IoError if the directory
  /// does not exist or is not writable.
  explicit AtomicFile(std::string target) : target_(std::move(target)) {
    if (target_.empty())
      throw IoError("AtomicFile::AtomicFile: empty path (got \"\", expected a file name)");
    // Like mkstemp (unique name, O_EXCL) but with mode 0666 minus the umask, as a plain open()
    // gives, where mkstemp would make every written file 0600.
    static std::atomic<std::uint64_t> counter{0};
    const auto clock =
        static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
    for (int attempt = 0;; ++attempt) {
      std::uint64_t h = clock ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^
                        (counter.fetch_add(1) * 0x9e3779b97f4a7c15ULL);
      h ^= h >> 29;
      h *= 0xbf58476d1ce4e5b9ULL;
      h ^= h >> 32;
      char suffix[8];
      std::snprintf(suffix, sizeof suffix, "%06llx", static_cast<unsigned long long>(h & 0xffffff));
      const std::string name = target_ + ".tmp-" + suffix;
      const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd >= 0) {
        ::close(fd);
        temp_ = name;
        break;
      }
      if (errno != EEXIST || attempt >= 100)
        throw IoError("AtomicFile::AtomicFile: cannot create a temporary file beside '" + target_ +
                      "' (" + std::strerror(errno) + ")");
    }
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&& o) noexcept
      : target_(std::move(o.target_)), temp_(std::move(o.temp_)), done_(o.done_) {
    o.done_ = true;
  }
  AtomicFile& operator=(AtomicFile&&) = delete;
  /// Removes the temporary file unless committed.
  ~AtomicFile() { discard(); }

  /// Path to write to (exists, empty, in the target's directory).
  [[nodiscard]] const std::string& temp_path() const { return temp_; }
  /// Final path.
  [[nodiscard]] const std::string& target() const { return target_; }
  [[nodiscard]] bool committed() const { return done_ && !temp_.empty(); }

  /// Renames the temporary file onto the target (flushing it to disk first).
  void commit() {
    if (done_)
      throw LogicError("AtomicFile::commit: already committed or discarded ('" + target_ + "')");
    sync_file(temp_);
    std::error_code ec;
    std::filesystem::rename(temp_, target_, ec);
    if (ec)
      throw IoError("AtomicFile::commit: cannot rename '" + temp_ + "' to '" + target_ + "' (" +
                    ec.message() + ")");
    done_ = true;
  }
  /// Removes the temporary file now (idempotent).
  void discard() noexcept {
    if (done_) return;
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    done_ = true;
    temp_.clear();
  }

 private:
  static void sync_file(const std::string& path) {
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
      ::fsync(::fileno(f));
      std::fclose(f);
    }
  }
  std::string target_, temp_;
  bool done_ = false;
};

/// Writes `content` to `path` atomically (temp file + rename). Throws IoError.
inline void write_file_atomic(const std::string& path, std::string_view content) {
  AtomicFile f(path);
  {
    std::ofstream os(f.temp_path(), std::ios::binary | std::ios::trunc);
    os.write(content.data(), static_cast<std::streamsize>(content.size()));
    os.flush();
    if (!os) throw IoError("write_file_atomic: cannot write '" + f.temp_path() + "'");
  }
  f.commit();
}

}  // namespace synthrl
