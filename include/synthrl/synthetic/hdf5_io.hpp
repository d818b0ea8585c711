#pragma once
/// @file synthetic/hdf5_io.hpp
/// HDF5 files of synthetic data (needs `synthrl::hdf5`), written atomically.
///
///   tokens      : `tokens` (N, L) int32, `targets` (N, L) int32 for identity/mapping
///   transitions : `states`, `actions`, `next_states` (N,) int32; optionally
///                 `observations` (N, dS), `actions_vec` (N, dA), `next_observations` (N, dS)
///                 float32 from the index tables; `target_states`, `target_actions` (N,) and
///                 `targets` (N, dS + dA) for identity/mapping
///   attributes on the root group: every generator parameter and `synthrl_version`.

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/io/hdf5.hpp"
#include "synthrl/synthetic/csv_io.hpp"

namespace synthrl {

/// One root attribute of a synthetic-data file.
struct DataAttribute {
  std::string name;
  std::variant<std::int64_t, double, std::string> value;
};

namespace detail {
inline void write_attributes(const h5::Group& root, const std::vector<DataAttribute>& attrs) {
  for (const auto& a : attrs) {
    if (auto* i = std::get_if<std::int64_t>(&a.value))
      root.write_attr(a.name, *i);
    else if (auto* d = std::get_if<double>(&a.value))
      root.write_attr(a.name, *d);
    else
      root.write_attr(a.name, std::get<std::string>(a.value));
  }
  root.write_attr("synthrl_version", std::string(kVersion));
}
inline h5::Shape shape2(Index r, Index c) {
  return h5::Shape{static_cast<std::size_t>(r), static_cast<std::size_t>(c)};
}
}  // namespace detail

/// Writes tokens (and targets, if non-empty) to `path` atomically. tokens, targets: (N, L)
inline void write_token_hdf5(const std::string& path, const TokenMat& tokens,
                             const TokenMat& targets, const std::vector<DataAttribute>& attrs) {
  if (targets.size() != 0) check_same_shape("write_token_hdf5", "targets", targets, tokens);
  auto f = h5::File::create(path);
  const h5::WriteOptions opt{4, 0};
  f.root().write("tokens", tokens.data(), detail::shape2(tokens.rows(), tokens.cols()), opt);
  if (targets.size() != 0)
    f.root().write("targets", targets.data(), detail::shape2(targets.rows(), targets.cols()), opt);
  detail::write_attributes(f.root(), attrs);
  f.commit();
}

/// Reads `tokens` (and `targets` when present).
inline TokenData read_token_hdf5(const std::string& path) {
  auto f = h5::File::open(path);
  TokenData d;
  auto read = [&](const char* name, TokenMat& m) {
    const auto ds = f.root().dataset(name);
    const auto s = ds.shape();
    if (s.size() != 2)
      throw DataError("read_token_hdf5: '" + std::string(name) + "' in '" + path + "' has rank " +
                      std::to_string(s.size()) + " (expected 2)");
    m.resize(static_cast<Index>(s[0]), static_cast<Index>(s[1]));
    ds.read_into(m.data(), static_cast<std::size_t>(m.size()));
    for (Index i = 0; i < m.size(); ++i)
      if (m.data()[i] < 0)
        throw DataError("read_token_hdf5: negative id in '" + std::string(name) + "' of '" + path +
                        "' (got " + std::to_string(m.data()[i]) + ", expected >= 0)");
  };
  read("tokens", d.tokens);
  if (f.root().exists("targets")) {
    read("targets", d.targets);
    check_same_shape("read_token_hdf5", "targets", d.targets, d.tokens);
  }
  return d;
}

/// Transition arrays (and optional vectors) for `write_transition_hdf5`.
struct TransitionArrays {
  std::span<const std::int32_t> states, actions, next_states;   ///< (N,)
  std::span<const std::int32_t> target_states, target_actions;  ///< (N,) or empty
  const Mat<float>* observations = nullptr;                     ///< (N, dS) or null
  const Mat<float>* actions_vec = nullptr;                      ///< (N, dA) or null
  const Mat<float>* next_observations = nullptr;                ///< (N, dS) or null
  const Mat<float>* targets = nullptr;                          ///< (N, dS + dA) or null
};

/// Writes transitions to `path` atomically.
inline void write_transition_hdf5(const std::string& path, const TransitionArrays& t,
                                  const std::vector<DataAttribute>& attrs) {
  const std::size_t N = t.states.size();
  require(t.actions.size() == N && t.next_states.size() == N, "write_transition_hdf5",
          "array lengths", t.actions.size(), N);
  auto f = h5::File::create(path);
  const h5::WriteOptions opt{4, 0};
  auto ids = [&](const char* name, std::span<const std::int32_t> v) {
    require(v.size() == N, "write_transition_hdf5", std::string(name) + " length", v.size(), N);
    f.root().write(name, v.data(), h5::Shape{N}, opt);
  };
  auto mat = [&](const char* name, const Mat<float>* m) {
    if (!m) return;
    require(static_cast<std::size_t>(m->rows()) == N, "write_transition_hdf5",
            std::string(name) + " rows", m->rows(), N);
    f.root().write(name, m->data(), detail::shape2(m->rows(), m->cols()), opt);
  };
  ids("states", t.states);
  ids("actions", t.actions);
  ids("next_states", t.next_states);
  if (!t.target_states.empty()) {
    ids("target_states", t.target_states);
    ids("target_actions", t.target_actions);
  }
  mat("observations", t.observations);
  mat("actions_vec", t.actions_vec);
  mat("next_observations", t.next_observations);
  mat("targets", t.targets);
  detail::write_attributes(f.root(), attrs);
  f.commit();
}

/// Reads the id arrays of a transition file (trajectory/step are not stored in HDF5).
inline TransitionData read_transition_hdf5(const std::string& path) {
  auto f = h5::File::open(path);
  TransitionData d;
  auto read = [&](const char* name, std::vector<std::int32_t>& v) {
    v = f.root().dataset(name).read<std::int32_t>();
  };
  read("states", d.states);
  read("actions", d.actions);
  read("next_states", d.next_states);
  if (d.actions.size() != d.states.size() || d.next_states.size() != d.states.size())
    throw DataError("read_transition_hdf5: states/actions/next_states lengths differ in '" + path +
                    "'");
  if (f.root().exists("target_states")) {
    read("target_states", d.target_states);
    read("target_actions", d.target_actions);
  }
  return d;
}

}  // namespace synthrl
