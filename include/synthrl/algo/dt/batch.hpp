#pragma once
/// @file algo/dt/batch.hpp
/// A Decision Transformer minibatch and the window sampler of the reference (docs/reference.md
/// section 3, `get_batch`).
///
/// Sampling (`LengthWeightedWindows`): the reference draws a trajectory with probability
/// proportional to its length, then a start index uniform over [0, len - 1]. That pair is uniform
/// over all N steps of the dataset, so one uniform draw g in [0, N) gives (trajectory of g, g).
/// The window is [g, min(g + K, end)); shorter windows are left-padded:
///   states   -> -mean/std (zeros padded before normalisation)    actions -> -10
///   rtg      -> 0                                                  timestep -> 0, mask -> 0
/// Row b*K + k of every buffer is step k of sample b.

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <vector>

#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// One DT minibatch of B windows of K steps.
template <std::floating_point T>
struct DtBatch {
  Index B = 0, K = 0;
  Mat<T> states;                        ///< (B*K, S), normalised
  Mat<T> actions;                       ///< (B*K, A), also the targets
  Mat<T> rtg;                           ///< (B*K, 1), scaled returns-to-go
  std::vector<std::int32_t> timesteps;  ///< (B*K)
  Vec<T> mask;                          ///< (B*K), 1 = real step, 0 = padding

  /// Sizes every buffer (no allocation when the shape is unchanged).
  void resize(Index b, Index k, Index S, Index A) {
    B = b;
    K = k;
    states.resize(b * k, S);
    actions.resize(b * k, A);
    rtg.resize(b * k, 1);
    timesteps.resize(static_cast<std::size_t>(b * k));
    mask.resize(b * k);
  }
};

/// Padding value of actions in training windows (the reference's -10).
inline constexpr double kDtActionPad = -10.0;

/// A window sampler fills `batch` with `B` windows of `K` steps drawn with `rng`.
template <class S, class T>
concept DtWindowSampler = requires(S& s, const DtTrajectories<T>& data, Index n, Rng& rng,
                                   DtBatch<T>& batch) {
  s.sample(data, n, n, rng, batch);
};

/// Copies the window of `K` steps starting at global step `g` (clipped at its trajectory's end)
/// into sample `b` of `batch`, left-padded.
template <std::floating_point T>
void fill_window(const DtTrajectories<T>& data, Index g, Index b, DtBatch<T>& batch) {
  const Index K = batch.K;
  const Index e = data.trajectory_of(g);
  const Index end = data.start(e) + data.length(e);
  const Index n = std::min(K, end - g);
  const Index pad = K - n;
  const Index row0 = b * K;
  for (Index k = 0; k < pad; ++k) {
    const Index r = row0 + k;
    batch.states.row(r) = data.pad_state();
    batch.actions.row(r).setConstant(static_cast<T>(kDtActionPad));
    batch.rtg(r, 0) = T(0);
    batch.timesteps[static_cast<std::size_t>(r)] = 0;
    batch.mask(r) = T(0);
  }
  for (Index k = 0; k < n; ++k) {
    const Index r = row0 + pad + k, i = g + k;
    batch.states.row(r) = data.states().row(i);
    batch.actions.row(r) = data.actions().row(i);
    batch.rtg(r, 0) = data.rtg()(i);
    batch.timesteps[static_cast<std::size_t>(r)] = data.timesteps()[static_cast<std::size_t>(i)];
    batch.mask(r) = T(1);
  }
}

/// The reference's sampler: trajectories proportional to length, uniform start, left padding.
struct LengthWeightedWindows {
  template <std::floating_point T>
  void sample(const DtTrajectories<T>& data, Index B, Index K, Rng& rng, DtBatch<T>& batch) const {
    require(B > 0 && K > 0, "LengthWeightedWindows::sample", "batch, context", shape_str(B, K),
            "both >= 1");
    require(data.size() > 0, "LengthWeightedWindows::sample", "dataset size", data.size(), ">= 1");
    batch.resize(B, K, data.state_dim(), data.act_dim());
    for (Index b = 0; b < B; ++b) {
      const Index g = static_cast<Index>(rng.below(static_cast<std::uint64_t>(data.size())));
      fill_window(data, g, b, batch);
    }
  }
};

}  // namespace synthrl
