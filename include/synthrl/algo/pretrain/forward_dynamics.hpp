#pragma once
/// @file algo/pretrain/forward_dynamics.hpp
/// Forward-dynamics pre-training of both CQL critics on synthetic transitions
/// (docs/reference.md section 5):
///
///   batch: B ids (s, a, s') drawn uniformly with replacement (or given: step(rows)), turned
///          into vectors by the index-to-vector tables:
///          x = concat(S_vec[s], A_vec[a]) (B, dS + dA),  y = S_vec[s'] (B, dS)
///   loss:  L = sum_{i=1,2} mean((hidden_to_next_obs_i(h_i(x)) - y)^2)    (mean over B x dS)
///          dL/dpred_i = 2 (pred_i - y) / (B dS)
///   step:  one Adam over the parameters of both critics (the CQL Q optimiser itself, so its
///          moments can carry over into fine-tuning). The Q heads get zero gradients and, with
///          zero Adam moments, stay exactly at their initial values.
/// Threads: critic 1 and critic 2 on two lanes (results independent of the thread count).
/// Transfer (run/cql.hpp): the whole critic is kept, targets are hard-copied.

#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synthrl/algo/cql/critic.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/two_lane.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/optim/adam.hpp"

namespace synthrl {

/// Numbers of a pre-training run.
struct ForwardDynamicsConfig {
  Index batch = 256;
  std::int64_t updates = 100'000;
  std::uint64_t seed = 0;
  int threads = 2;
  void validate() const {
    const char* w = "ForwardDynamicsConfig::validate";
    require(batch >= 1, w, "batch", batch, ">= 1");
    require(updates >= 0, w, "updates", updates, ">= 0");
    require(threads == 1 || threads == 2, w, "threads", threads, "1 or 2");
  }
};

/// Synthetic transitions as ids plus the tables that map ids to vectors (borrowed).
struct IndexedTransitions {
  std::span<const std::int32_t> states, actions, next_states;  // (N)
  const Mat<float>* state_table = nullptr;                     // (S, dS)
  const Mat<float>* action_table = nullptr;                    // (A, dA)
  Index size() const { return static_cast<Index>(states.size()); }
  /// Checks lengths and that every id has a table row.
  void validate(std::string_view where) const {
    require(state_table && action_table, where, "tables", "null", "state and action tables");
    require(!states.empty(), where, "transitions", 0, ">= 1");
    require(actions.size() == states.size() && next_states.size() == states.size(), where,
            "actions/next_states length", actions.size(), states.size());
    const Index S = state_table->rows(), A = action_table->rows();
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (states[i] < 0 || states[i] >= S || next_states[i] < 0 || next_states[i] >= S)
        fail<OutOfRange>(where, "state id at row " + std::to_string(i),
                         std::min(states[i], next_states[i]) < 0
                             ? std::min(states[i], next_states[i])
                             : std::max(states[i], next_states[i]),
                         "in [0, " + std::to_string(S) + ")");
      if (actions[i] < 0 || actions[i] >= A)
        fail<OutOfRange>(where, "action id at row " + std::to_string(i), actions[i],
                         "in [0, " + std::to_string(A) + ")");
    }
  }
};

/// Pre-trains two critics with the next-observation objective.
/// @tparam T float or double.
template <std::floating_point T>
class ForwardDynamicsPretrainer {
 public:
  /// Borrows the critics, the optimiser over both (e.g. CqlLearner::q_optimizer()) and the data.
  ForwardDynamicsPretrainer(CqlCritic<T>& c1, CqlCritic<T>& c2, Adam<T>& opt,
                            IndexedTransitions data, ForwardDynamicsConfig cfg)
      : critic_{&c1, &c2},
        opt_(opt),
        data_(data),
        cfg_(cfg),
        rng_(cfg.seed, streams::kForwardDynamics),
        lanes_(cfg.threads) {
    const char* w = "ForwardDynamicsPretrainer::ForwardDynamicsPretrainer";
    cfg_.validate();
    data_.validate(w);
    require(data_.state_table->cols() == c1.obs_dim(), w, "state vector dim",
            data_.state_table->cols(), c1.obs_dim());
    require(data_.action_table->cols() == c1.act_dim(), w, "action vector dim",
            data_.action_table->cols(), c1.act_dim());
    require(c2.obs_dim() == c1.obs_dim() && c2.act_dim() == c1.act_dim(), w, "critic 2 dims",
            c2.input_dim(), c1.input_dim());
    x_.resize(cfg_.batch, c1.input_dim());
    y_.resize(cfg_.batch, c1.obs_dim());
    rows_.resize(static_cast<std::size_t>(cfg_.batch));
  }

  /// One update on B transitions drawn uniformly with replacement; returns L (sum of both
  /// critics' MSE). NumericalError on a non-finite loss (before the optimiser step).
  double step() {
    const std::uint64_t N = static_cast<std::uint64_t>(data_.size());
    for (Index& k : rows_) k = static_cast<Index>(rng_.below(N));
    return step(rows_);
  }

  /// One update on the transitions `rows` (B indices into the data, repeats allowed); the
  /// gradients of its loss stay in the critics until the next step.
  double step(std::span<const Index> rows) {
    const detail::EigenSingleThread single;  // the lanes are the parallelism
    const Index B = cfg_.batch, dS = y_.cols();
    const char* where = "ForwardDynamicsPretrainer::step";
    require(static_cast<Index>(rows.size()) == B, where, "rows", rows.size(), B);
    const Mat<float>& St = *data_.state_table;
    const Mat<float>& At = *data_.action_table;
    for (Index i = 0; i < B; ++i) {
      const Index row = rows[static_cast<std::size_t>(i)];
      if (row < 0 || row >= data_.size())
        fail<OutOfRange>(where, "transition row", row,
                         "in [0, " + std::to_string(data_.size()) + ")");
      const std::size_t k = static_cast<std::size_t>(row);
      x_.row(i).head(dS) = St.row(data_.states[k]).template cast<T>();
      x_.row(i).tail(x_.cols() - dS) = At.row(data_.actions[k]).template cast<T>();
      y_.row(i) = St.row(data_.next_states[k]).template cast<T>();
    }
    auto one = [&](int c, detail::LaneHelp::Side& side) {
      CqlCritic<T>& q = *critic_[c];
      q.zero_grad();
      const Mat<T>& pred = q.forward_next_obs(x_, &side);
      d_[c] = pred - y_;
      loss_[c] = static_cast<double>(d_[c].squaredNorm()) / static_cast<double>(B * dS);
      d_[c] *= T(2) / static_cast<T>(B * dS);
      q.backward_next_obs(d_[c], &side);
    };
    help_.run(
        lanes_, [&](auto& side) { one(0, side); }, [&](auto& side) { one(1, side); });
    const double loss = loss_[0] + loss_[1];
    if (!std::isfinite(loss))
      fail<NumericalError>("ForwardDynamicsPretrainer::step",
                           "non-finite loss at update " + std::to_string(updates_ + 1));
    opt_.step(lanes_);  // critic 1 and critic 2 halves on the two lanes
    ++updates_;
    return loss;
  }

  Rng& rng() { return rng_; }
  std::int64_t updates() const { return updates_; }
  void set_updates(std::int64_t u) { updates_ = u; }
  const ForwardDynamicsConfig& config() const { return cfg_; }

 private:
  CqlCritic<T>* critic_[2];
  Adam<T>& opt_;
  IndexedTransitions data_;
  ForwardDynamicsConfig cfg_;
  Rng rng_;
  detail::TwoLane lanes_;
  detail::LaneHelp help_;    // a lane done with its critic helps the other's
  std::vector<Index> rows_;  // (B) transitions of the drawn batch
  Mat<T> x_;                 // (B, dS + dA)
  Mat<T> y_;                 // (B, dS)
  Mat<T> d_[2];              // (B, dS)
  double loss_[2] = {0, 0};
  std::int64_t updates_ = 0;
};

/// After pre-training, the Q heads never had a gradient: set their Adam step counts back to 0
/// so that, when the moments are kept, they start like torch's untouched parameters.
template <std::floating_point T>
void reset_q_head_steps(Adam<T>& q_opt) {
  q_opt.visit_state([](std::string_view name, auto&, auto&, std::int64_t& step) {
    if (name.find("last_fc_layer") != std::string_view::npos) step = 0;
  });
}

}  // namespace synthrl
