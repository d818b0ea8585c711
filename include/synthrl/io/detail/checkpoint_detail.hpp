#pragma once
/// @file io/detail/checkpoint_detail.hpp
/// Internals of io/checkpoint.hpp: name rules, layout checks and opening a checkpoint.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/io/hdf5.hpp"
#include "synthrl/optim/adam.hpp"

namespace synthrl::ckpt_detail {

/// Value of the root attribute `synthrl_checkpoint`. Version 2 adds the attribute `checksum`
/// to every dataset; version 1 files (no checksums) are still read, unverified.
inline constexpr std::int64_t kFormatVersion = 2;
inline constexpr std::int64_t kFirstVersionWithChecksums = 2;
/// Attribute of every dataset (version 2): the int64 checksum of its values as written.
inline constexpr const char* kChecksum = "checksum";

/// 64-bit checksum of `n` bytes (8-byte words mixed as in MurmurHash3's finaliser), stored as
/// int64. Any change of a byte changes it with probability 1 - 2^-64 or so.
inline std::int64_t checksum(const void* data, std::size_t n) {
  auto mix = [](std::uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
  };
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = 0x9e3779b97f4a7c15ULL ^ static_cast<std::uint64_t>(n);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, p + i, 8);
    h = mix(h ^ mix(w + 0x632be59bd9b4e019ULL)) + 0x9e3779b97f4a7c15ULL;
  }
  std::uint64_t tail = 0;
  for (std::size_t k = 0; i + k < n; ++k) tail |= static_cast<std::uint64_t>(p[i + k]) << (8 * k);
  h = mix(h ^ mix(tail + 0x632be59bd9b4e019ULL + n));
  std::int64_t out = 0;
  std::memcpy(&out, &h, sizeof out);
  return out;
}

/// Checks the values read from dataset `d` against its stored checksum (files of version >= 2):
/// DataError naming the object when it is missing or differs.
inline void verify_checksum(std::string_view where, const h5::Dataset& d, std::int64_t version,
                            const std::string& what, const void* data, std::size_t bytes) {
  if (version < kFirstVersionWithChecksums) return;
  if (!d.has_attr(kChecksum))
    fail<DataError>(where, "no checksum on '" + what + "' in '" + d.file() + "'");
  const std::int64_t stored = d.read_attr<std::int64_t>(kChecksum);
  const std::int64_t actual = checksum(data, bytes);
  if (stored != actual)
    fail<DataError>(where, "checksum of '" + what + "' in '" + d.file() + "' (the file is damaged)",
                    actual, stored);
}
/// Reserved top-level group of the integer counters.
inline constexpr const char* kCounters = "counters";

/// Object and dataset names: non-empty, no '/', not "." or "..".
inline void check_name(std::string_view where, std::string_view what, std::string_view name) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string_view::npos)
    fail<InvalidArgument>(where, what, "'" + std::string(name) + "'",
                          "a non-empty name without '/'");
}

/// `name` must not be used yet at the top level (nor be the reserved counters group).
inline void check_free(const h5::Group& root, std::string_view where, const std::string& name) {
  if (name == kCounters || root.exists(name))
    fail<InvalidArgument>(where, "name", "'" + name + "'",
                          "a top-level name not used yet (and not 'counters')");
}

/// "torch"/"huggingface" for AdamW, "none" for optimisers without variants.
template <class Optimizer>
std::string variant_name(const Optimizer& opt) {
  if constexpr (requires { opt.variant(); })
    return opt.variant() == AdamWVariant::Torch ? "torch" : "huggingface";
  else
    return "none";
}

/// "(3, 4)" / "()" for a scalar.
inline std::string shape_text(const h5::Shape& s) {
  std::string out = "(";
  for (std::size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + ")";
}

/// Opens a checkpoint: IoError for a missing or non-HDF5 file, DataError if it is HDF5 but not
/// a synthrl checkpoint of a known version.
inline h5::File open(const std::string& path) {
  const char* where = "CheckpointReader::CheckpointReader";
  std::optional<h5::File> f;
  try {
    f.emplace(h5::File::open(path));
  } catch (const IoError& e) {
    throw IoError(std::string(where) + ": cannot open checkpoint (" + e.what() + ")");
  } catch (const DataError& e) {
    throw IoError(std::string(where) + ": cannot open checkpoint (" + e.what() + ")");
  }
  if (!f->root().has_attr("synthrl_checkpoint"))
    fail<DataError>(where, "'" + path +
                               "' is an HDF5 file but not a synthrl checkpoint "
                               "(no 'synthrl_checkpoint' attribute)");
  const auto version = f->root().read_attr<std::int64_t>("synthrl_checkpoint");
  if (version < 1 || version > kFormatVersion)
    fail<DataError>(where, "format version of '" + path + "'", version,
                    "1 to " + std::to_string(kFormatVersion));
  return std::move(*f);
}

/// Top-level object `name` must exist, be a group or dataset as `h5kind` says, and carry the
/// attribute kind = `kind`.
inline void check_kind(std::string_view where, const h5::File& file, const std::string& name,
                       const char* kind, h5::Kind h5kind) {
  const h5::Group& root = file.root();
  if (name == kCounters || !root.exists(name))
    fail<DataError>(where,
                    "missing " + std::string(kind) + " '" + name + "' in '" + file.path() + "'");
  std::string stored = "unknown";
  if (root.kind(name) == h5::Kind::Group) {
    const h5::Group g = root.group(name);
    if (g.has_attr("kind")) stored = g.read_attr<std::string>("kind");
  } else if (root.kind(name) == h5::Kind::Dataset) {
    const h5::Dataset d = root.dataset(name);
    if (d.has_attr("kind")) stored = d.read_attr<std::string>("kind");
  }
  if (stored != kind || root.kind(name) != h5kind)
    fail<DataError>(where, "object '" + name + "' kind", stored, kind);
}

/// Every member of `g` must be in `expected` (a module or optimiser with fewer tensors than
/// the file is a mismatch, not a partial load).
inline void check_no_extra(std::string_view where, const h5::Group& g, const std::string& owner,
                           const std::vector<std::string>& expected) {
  for (const auto& m : g.members())
    if (std::find(expected.begin(), expected.end(), m) == expected.end())
      fail<DataError>(where, "tensor '" + owner + "/" + m + "' in '" + g.file() +
                                 "' has no counterpart in the object being loaded");
}

/// Dataset `rel` of `g` must be an int64 scalar.
inline void check_scalar_int(std::string_view where, const h5::Group& g, const std::string& rel) {
  const std::string name = rel.substr(rel.rfind('/') == std::string::npos ? 0 : rel.rfind('/') + 1);
  if (!g.exists(name) || g.kind(name) != h5::Kind::Dataset)
    fail<DataError>(where, "missing '" + rel + "' in '" + g.file() + "'");
  const h5::Dataset d = g.dataset(name);
  if (d.dtype() != DType::Int64 || !d.shape().empty())
    fail<DataError>(where, "'" + rel + "' layout",
                    std::string(dtype_name(d.dtype())) + " " + shape_text(d.shape()),
                    "int64 scalar ()");
}

}  // namespace synthrl::ckpt_detail
