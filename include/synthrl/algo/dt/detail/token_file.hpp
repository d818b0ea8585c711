#pragma once
/// @file algo/dt/detail/token_file.hpp
/// Loading pre-training tokens from a file (formats of `synthrl generate tokens`, docs/cli.md):
///   .csv          one sequence per line, comma-separated ids; with targets two lines per
///                 sequence (inputs, then targets)
///   .h5 / .hdf5   dataset `tokens` (N, L) int32 and optional `targets`; optional root
///                 attributes `states` / `target_states` give the vocabulary sizes
///   text          any other file with `text = true`: bytes as tokens (V = 256), cut into
///                 non-overlapping sequences of `length` bytes (the tail is dropped)
/// Needs `synthrl::hdf5` for HDF5 files (guarded by SYNTHRL_HAVE_HDF5).

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/io/hdf5.hpp"
#endif

namespace synthrl::detail {

/// Tokens of a pre-training file.
struct TokenFile {
  TokenMat tokens;   ///< (N, L)
  TokenMat targets;  ///< (N, L) or empty
  Index vocab = 0;   ///< max(declared sizes, largest id + 1)
};

inline bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

inline Index max_id_plus_one(const TokenMat& m) { return m.size() ? Index{m.maxCoeff()} + 1 : 0; }

inline void check_ids(const TokenMat& m, const std::string& path, const char* what) {
  if (m.size() && m.minCoeff() < 0)
    fail<DataError>("load_tokens", std::string(what) + " in '" + path + "' has a negative id",
                    m.minCoeff(), ">= 0");
}

inline TokenFile read_token_csv_file(const std::string& path, bool with_targets) {
  std::ifstream in(path);
  if (!in) fail<IoError>("load_tokens", "cannot open '" + path + "'");
  std::vector<std::int32_t> all;
  std::string line;
  Index L = -1, lines = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    ++lines;
    Index n = 0;
    std::size_t pos = 0;
    while (pos <= line.size()) {
      const std::size_t comma = std::min(line.find(',', pos), line.size());
      const std::string cell = line.substr(pos, comma - pos);
      std::size_t used = 0;
      long long v = -1;
      try {
        v = std::stoll(cell, &used);
      } catch (...) {
        used = 0;
      }
      if (cell.empty() || used != cell.size() || v < 0 || v > 2147483647)
        fail<DataError>("load_tokens",
                        "line " + std::to_string(lines) + " of '" + path + "' has a bad id",
                        "'" + cell + "'", "a non-negative int32");
      all.push_back(static_cast<std::int32_t>(v));
      ++n;
      pos = comma + 1;
    }
    if (L < 0) L = n;
    if (n != L)
      fail<DataError>("load_tokens", "ids on line " + std::to_string(lines) + " of '" + path + "'",
                      n, L);
  }
  if (lines == 0) fail<DataError>("load_tokens", "no sequences in '" + path + "'");
  if (with_targets && lines % 2)
    fail<DataError>("load_tokens", "lines in '" + path + "' (inputs and targets alternate)", lines,
                    "an even number");
  TokenFile f;
  const Index N = with_targets ? lines / 2 : lines;
  f.tokens.resize(N, L);
  if (with_targets) f.targets.resize(N, L);
  for (Index r = 0; r < lines; ++r) {
    const std::int32_t* src = all.data() + r * L;
    for (Index c = 0; c < L; ++c) {
      if (!with_targets)
        f.tokens(r, c) = src[c];
      else if (r % 2 == 0)
        f.tokens(r / 2, c) = src[c];
      else
        f.targets(r / 2, c) = src[c];
    }
  }
  return f;
}

inline TokenFile read_text_bytes(const std::string& path, Index length) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail<IoError>("load_tokens", "cannot open '" + path + "'");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  require(length >= 2, "load_tokens", "sequence length for text", length, ">= 2");
  const Index N = static_cast<Index>(bytes.size()) / length;
  if (N < 1)
    fail<DataError>("load_tokens", "bytes in '" + path + "'", bytes.size(),
                    ">= one sequence of " + std::to_string(length));
  TokenFile f;
  f.tokens.resize(N, length);
  for (Index i = 0; i < N * length; ++i) f.tokens.data()[i] = bytes[static_cast<std::size_t>(i)];
  f.vocab = 256;
  return f;
}

/// Loads `path` (see file header). `text_length` > 0 reads it as text with that length.
inline TokenFile load_tokens(const std::string& path, bool with_targets_csv = false,
                             Index text_length = 0) {
  TokenFile f;
  if (text_length > 0) return read_text_bytes(path, text_length);
  if (ends_with(path, ".csv")) {
    f = read_token_csv_file(path, with_targets_csv);
  } else if (ends_with(path, ".h5") || ends_with(path, ".hdf5")) {
#ifdef SYNTHRL_HAVE_HDF5
    const auto file = h5::File::open(path);
    const auto& root = file.root();
    if (!root.exists("tokens"))
      fail<DataError>("load_tokens", "no dataset 'tokens' in '" + path + "'");
    f.tokens = root.dataset("tokens").read_matrix<std::int32_t>();
    if (root.exists("targets")) {
      f.targets = root.dataset("targets").read_matrix<std::int32_t>();
      if (f.targets.rows() != f.tokens.rows() || f.targets.cols() != f.tokens.cols())
        fail<DataError>("load_tokens", "shape of 'targets' in '" + path + "'",
                        shape_str(f.targets.rows(), f.targets.cols()),
                        shape_str(f.tokens.rows(), f.tokens.cols()));
    }
    for (const char* key : {"states", "target_states"})
      if (root.has_attr(key)) f.vocab = std::max<Index>(f.vocab, root.read_attr<std::int64_t>(key));
#else
    fail<InvalidArgument>("load_tokens",
                          "HDF5 token file '" + path + "' needs synthrl built with HDF5");
#endif
  } else {
    fail<InvalidArgument>("load_tokens", "token file extension of '" + path + "'", path,
                          ".csv, .h5 or .hdf5 (or --text)");
  }
  check_ids(f.tokens, path, "tokens");
  check_ids(f.targets, path, "targets");
  f.vocab = std::max({f.vocab, max_id_plus_one(f.tokens), max_id_plus_one(f.targets)});
  return f;
}

/// Splits every sequence of length L into floor(L / length) non-overlapping pieces.
inline TokenMat split_rows(const TokenMat& m, Index length) {
  const Index per = m.cols() / length;
  require(per >= 1, "split_rows", "sequence length of the data", m.cols(),
          ">= the context " + std::to_string(length));
  TokenMat out(m.rows() * per, length);
  for (Index r = 0; r < m.rows(); ++r)
    for (Index p = 0; p < per; ++p) out.row(r * per + p) = m.row(r).segment(p * length, length);
  return out;
}

}  // namespace synthrl::detail
