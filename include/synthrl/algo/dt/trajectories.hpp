#pragma once
/// @file algo/dt/trajectories.hpp
/// The Decision Transformer's view of an offline dataset: whole trajectories with normalised
/// states, actions, and scaled returns-to-go, stored once, contiguously.
///
///   state_norm[i]  = (s_i - mean) / std,         mean/std over all N observations, std + 1e-6
///   rtg[i]         = (sum_{j = i}^{end(e)} r_j) / rtg_scale    (undiscounted suffix sum within the
///                                                               trajectory e that holds step i)
///   timestep[i]    = i - start(e)
///
/// A trajectory ends at a terminal or a timeout (every step kept, docs/reference.md section 3); the
/// last one may end with neither. Memory: (N, S) + (N, A) + 2 N scalars of T.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Trajectories prepared for DT training and evaluation.
/// @tparam T float or double.
template <std::floating_point T>
class DtTrajectories {
 public:
  DtTrajectories() = default;

  /// Builds from raw arrays. observations: (N, S), actions: (N, A), rewards, terminals,
  /// timeouts: (N). Throws InvalidArgument on size mismatches, empty data or non-finite values.
  DtTrajectories(Eigen::Ref<const Mat<T>> observations, Eigen::Ref<const Mat<T>> actions,
                 std::span<const T> rewards, std::span<const std::uint8_t> terminals,
                 std::span<const std::uint8_t> timeouts, double rtg_scale) {
    constexpr const char* kWhere = "DtTrajectories::DtTrajectories";
    const Index N = observations.rows();
    require(N > 0, kWhere, "transitions", N, ">= 1");
    require(actions.rows() == N, kWhere, "actions rows", actions.rows(), N);
    require(static_cast<Index>(rewards.size()) == N, kWhere, "rewards size", rewards.size(), N);
    require(static_cast<Index>(terminals.size()) == N, kWhere, "terminals size", terminals.size(),
            N);
    require(static_cast<Index>(timeouts.size()) == N, kWhere, "timeouts size", timeouts.size(), N);
    require(observations.cols() > 0 && actions.cols() > 0, kWhere, "obs/act dims",
            shape_str(observations.cols(), actions.cols()), "both >= 1");
    check_positive(kWhere, "rtg_scale", rtg_scale);
    check_finite(kWhere, "observations", observations);
    check_finite(kWhere, "actions", actions);
    for (Index i = 0; i < N; ++i)
      if (!std::isfinite(static_cast<double>(rewards[static_cast<std::size_t>(i)])))
        fail<DataError>(kWhere, "rewards entry " + std::to_string(i),
                        rewards[static_cast<std::size_t>(i)], "a finite number");
    rtg_scale_ = rtg_scale;
    actions_ = actions;
    // Trajectory boundaries.
    starts_.clear();
    Index s = 0;
    for (Index i = 0; i < N; ++i) {
      if (terminals[static_cast<std::size_t>(i)] || timeouts[static_cast<std::size_t>(i)] ||
          i == N - 1) {
        starts_.push_back(s);
        s = i + 1;
      }
    }
    starts_.push_back(N);
    // Normalisation statistics in double.
    const Index S = observations.cols();
    mean_.setZero(S);
    std_.setZero(S);
    for (Index i = 0; i < N; ++i) mean_ += observations.row(i).template cast<double>().transpose();
    mean_ /= static_cast<double>(N);
    for (Index i = 0; i < N; ++i)
      std_ += (observations.row(i).template cast<double>().transpose() - mean_)
                  .array()
                  .square()
                  .matrix();
    std_ = (std_ / static_cast<double>(N)).array().sqrt() + 1e-6;
    states_.resize(N, S);
    for (Index i = 0; i < N; ++i)
      for (Index j = 0; j < S; ++j)
        states_(i, j) =
            static_cast<T>((static_cast<double>(observations(i, j)) - mean_(j)) / std_(j));
    pad_state_.resize(S);
    for (Index j = 0; j < S; ++j) pad_state_(j) = static_cast<T>(-mean_(j) / std_(j));
    // Returns-to-go and timesteps.
    rtg_.resize(N);
    timestep_.resize(static_cast<std::size_t>(N));
    max_len_ = 0;
    for (std::size_t e = 0; e + 1 < starts_.size(); ++e) {
      double acc = 0.0;
      for (Index i = starts_[e + 1] - 1; i >= starts_[e]; --i) {
        acc += static_cast<double>(rewards[static_cast<std::size_t>(i)]);
        rtg_(i) = static_cast<T>(acc / rtg_scale);
      }
      for (Index i = starts_[e]; i < starts_[e + 1]; ++i)
        timestep_[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(i - starts_[e]);
      max_len_ = std::max(max_len_, starts_[e + 1] - starts_[e]);
      returns_.push_back(acc);
    }
  }

  Index size() const { return states_.rows(); }
  Index state_dim() const { return states_.cols(); }
  Index act_dim() const { return actions_.cols(); }
  Index num_trajectories() const { return static_cast<Index>(starts_.size()) - 1; }
  Index start(Index e) const { return starts_[static_cast<std::size_t>(e)]; }
  Index length(Index e) const {
    return starts_[static_cast<std::size_t>(e) + 1] - starts_[static_cast<std::size_t>(e)];
  }
  /// Longest trajectory (must fit the timestep table).
  Index max_length() const { return max_len_; }
  /// Index of the trajectory holding global step `i` (binary search).
  Index trajectory_of(Index i) const {
    auto it = std::upper_bound(starts_.begin(), starts_.end(), i);
    return static_cast<Index>(it - starts_.begin()) - 1;
  }
  double rtg_scale() const { return rtg_scale_; }
  /// Undiscounted return of trajectory `e`.
  double trajectory_return(Index e) const { return returns_[static_cast<std::size_t>(e)]; }

  const Mat<T>& states() const { return states_; }                          ///< (N, S), normalised
  const Mat<T>& actions() const { return actions_; }                        ///< (N, A)
  const Vec<T>& rtg() const { return rtg_; }                                ///< (N), scaled
  const std::vector<std::int32_t>& timesteps() const { return timestep_; }  ///< (N)
  /// What normalising an all-zero state gives, -mean/std (the reference pads states with zeros
  /// before normalising). (1, S)
  const RowVec<T>& pad_state() const { return pad_state_; }
  const Vec<double>& state_mean() const { return mean_; }  ///< (S)
  const Vec<double>& state_std() const { return std_; }    ///< (S), includes the + 1e-6

 private:
  Mat<T> states_, actions_;
  Vec<T> rtg_;
  RowVec<T> pad_state_;
  std::vector<std::int32_t> timestep_;
  std::vector<Index> starts_;
  std::vector<double> returns_;
  Vec<double> mean_, std_;
  double rtg_scale_ = 1000.0;
  Index max_len_ = 0;
};

}  // namespace synthrl
