#pragma once
/// @file synthetic/csv_io.hpp
/// CSV files of synthetic data (the formats of the `synthrl generate` program), written
/// atomically (temp file + rename) and read back with full validation.
///
///   tokens      : one sequence per line, comma-separated ids, no header; with targets
///                 (identity/mapping) two lines per sequence: inputs, then targets.
///   transitions : header `trajectory,step,state,action,next_state` (+ `,target_state,
///                 target_action` when targets are present), one transition per line.

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/io/atomic_file.hpp"

namespace synthrl {

/// Buffered writer of a CSV file that appears only on `commit()`.
class CsvSink {
 public:
  explicit CsvSink(const std::string& path) : file_(path) {
    fp_ = std::fopen(file_.temp_path().c_str(), "wb");
    if (!fp_) throw IoError("CsvSink::CsvSink: cannot write '" + file_.temp_path() + "'");
    buf_.reserve(kFlush + 4096);
  }
  CsvSink(const CsvSink&) = delete;
  CsvSink& operator=(const CsvSink&) = delete;
  ~CsvSink() {
    if (fp_) std::fclose(fp_);
  }
  void text(std::string_view s) {
    buf_.append(s);
    maybe_flush();
  }
  /// ids joined by commas, then a newline.
  void line(const std::int32_t* v, Index n) {
    char tmp[16];
    for (Index i = 0; i < n; ++i) {
      if (i) buf_.push_back(',');
      const auto r = std::to_chars(tmp, tmp + sizeof tmp, v[i]);
      buf_.append(tmp, r.ptr);
    }
    buf_.push_back('\n');
    maybe_flush();
  }
  /// Flushes, closes and renames onto the target.
  void commit() {
    flush();
    if (std::fclose(fp_) != 0) {
      fp_ = nullptr;
      throw IoError("CsvSink::commit: cannot close '" + file_.temp_path() + "'");
    }
    fp_ = nullptr;
    file_.commit();
  }

 private:
  static constexpr std::size_t kFlush = 1 << 20;
  void maybe_flush() {
    if (buf_.size() >= kFlush) flush();
  }
  void flush() {
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), fp_) != buf_.size())
      throw IoError("CsvSink: write failed on '" + file_.temp_path() + "' (disk full?)");
    buf_.clear();
  }
  AtomicFile file_;
  std::FILE* fp_ = nullptr;
  std::string buf_;
};

namespace detail {
/// Parses one line of comma-separated non-negative int32 ids.
inline void parse_ids(const std::string& line, std::vector<std::int32_t>& out,
                      const std::string& path, Index lineno) {
  out.clear();
  const char* p = line.data();
  const char* end = p + line.size();
  if (end > p && end[-1] == '\r') --end;
  while (p < end) {
    std::int32_t v = 0;
    const auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc() || v < 0 || (r.ptr != end && *r.ptr != ','))
      throw DataError("read_csv: bad id in '" + path + "' line " + std::to_string(lineno) +
                      " (got '" + std::string(p, std::min<std::size_t>(12, end - p)) +
                      "', expected a non-negative 32-bit integer)");
    out.push_back(v);
    p = r.ptr == end ? end : r.ptr + 1;
    if (p == end && r.ptr != end)
      throw DataError("read_csv: trailing comma in '" + path + "' line " + std::to_string(lineno));
  }
}
}  // namespace detail

/// Tokens (and targets) read from a CSV file.
struct TokenData {
  TokenMat tokens;   ///< (N, L)
  TokenMat targets;  ///< (N, L) or empty
};

/// Reads a token CSV; `with_targets`: two lines per sequence. Every line must have the same
/// number of ids; DataError names the file and line otherwise.
inline TokenData read_token_csv(const std::string& path, bool with_targets = false) {
  std::ifstream in(path);
  if (!in) throw IoError("read_token_csv: cannot open '" + path + "'");
  std::vector<std::int32_t> ids, all;
  std::string line;
  Index L = -1, lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    detail::parse_ids(line, ids, path, lines);
    if (ids.empty())
      throw DataError("read_token_csv: empty line " + std::to_string(lines) + " in '" + path + "'");
    if (L < 0) L = static_cast<Index>(ids.size());
    if (static_cast<Index>(ids.size()) != L)
      throw DataError("read_token_csv: line " + std::to_string(lines) + " of '" + path + "' has " +
                      std::to_string(ids.size()) + " ids (expected " + std::to_string(L) + ")");
    all.insert(all.end(), ids.begin(), ids.end());
  }
  if (lines == 0) throw DataError("read_token_csv: no sequences in '" + path + "'");
  if (with_targets && lines % 2)
    throw DataError("read_token_csv: odd number of lines (" + std::to_string(lines) + ") in '" +
                    path + "' (expected input and target lines)");
  TokenData d;
  const Index N = with_targets ? lines / 2 : lines;
  d.tokens.resize(N, L);
  if (with_targets) d.targets.resize(N, L);
  for (Index r = 0; r < lines; ++r) {
    const std::int32_t* src = all.data() + r * L;
    auto dst =
        with_targets ? (r % 2 ? d.targets.row(r / 2) : d.tokens.row(r / 2)) : d.tokens.row(r);
    for (Index c = 0; c < L; ++c) dst(c) = src[c];
  }
  return d;
}

/// Transitions read from a CSV file.
struct TransitionData {
  std::vector<std::int32_t> trajectory, step, states, actions, next_states;  ///< (N,)
  std::vector<std::int32_t> target_states, target_actions;                   ///< (N,) or empty
};

/// Reads a transition CSV with its header (5 or 7 columns).
inline TransitionData read_transition_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("read_transition_csv: cannot open '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw DataError("read_transition_csv: empty file '" + path + "'");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::string base = "trajectory,step,state,action,next_state";
  Index cols = 0;
  if (line == base)
    cols = 5;
  else if (line == base + ",target_state,target_action")
    cols = 7;
  else
    throw DataError("read_transition_csv: header of '" + path + "' (got '" + line +
                    "', expected '" + base + "[,target_state,target_action]')");
  TransitionData d;
  std::vector<std::int32_t> ids;
  Index lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    detail::parse_ids(line, ids, path, lineno);
    if (static_cast<Index>(ids.size()) != cols)
      throw DataError("read_transition_csv: line " + std::to_string(lineno) + " of '" + path +
                      "' has " + std::to_string(ids.size()) + " fields (expected " +
                      std::to_string(cols) + ")");
    d.trajectory.push_back(ids[0]);
    d.step.push_back(ids[1]);
    d.states.push_back(ids[2]);
    d.actions.push_back(ids[3]);
    d.next_states.push_back(ids[4]);
    if (cols == 7) {
      d.target_states.push_back(ids[5]);
      d.target_actions.push_back(ids[6]);
    }
  }
  return d;
}

}  // namespace synthrl
