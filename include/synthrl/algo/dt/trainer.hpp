#pragma once
/// @file algo/dt/trainer.hpp
/// One Decision Transformer update, as in the reference's `SequenceTrainer.train_step`
/// (docs/reference.md section 3):
///   batch  = sampler(data, B, K, Rng(seed, stream = update))     fresh, seekable noise per update
///   p      = model(batch)                                         (B*K, A)
///   L      = loss(p, batch.actions, batch.mask)                   masked MSE by default
///   grads  = dL/dθ;  clip to global norm 0.25;  lr_k = lr * schedule(k);  AdamW step
///
/// Threads: with threads = 2 the batch is split into two halves of sequences; a replica of the
/// model (given the current weights at the start of every step) runs the second half on a
/// second lane and the gradients are summed. Dropout masks, the batch and the loss are those
/// of one lane (nn/dropout.hpp, lanes); only the weight-gradient sums (over rows) are added in
/// another order, so 1 and 2 threads agree to float rounding, and a fixed thread count is
/// bit-reproducible.
///
/// The optimiser is built by `make_dt_optimizer`: torch AdamW on every parameter (the
/// reference's "LM parameter group" exemption never fires, docs/reference.md section 3 QUIRK) and,
/// when `double_update_timestep` is set, the timestep table listed twice so it receives two
/// AdamW updates per step like the pre-trained `wpe` in the reference.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "synthrl/algo/dt/batch.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/two_lane.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/losses.hpp"
#include "synthrl/nn/params.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

namespace synthrl {

/// Numbers of DT fine-tuning (defaults: the paper's).
struct DtTrainConfig {
  Index batch = 64;
  Index context = 20;  ///< K
  double lr = 1e-4;
  double weight_decay = 1e-4;
  double eps = 1e-6;           ///< 1e-6 with a pre-trained model, 1e-8 for the baseline
  std::int64_t warmup = 5000;  ///< LambdaLR min((k+1)/W, 1)
  double clip_norm = 0.25;
  bool double_update_timestep = true;  ///< reference quirk for the pre-trained wpe
  std::uint64_t seed = 0;
  int threads = 1;  ///< 1, or 2 lanes splitting the batch (see file header)

  void validate(const char* where) const {
    require(threads == 1 || threads == 2, where, "threads", threads, "1 or 2");
    require(batch >= 1, where, "batch", batch, ">= 1");
    require(context >= 1, where, "context", context, ">= 1");
    // Three tokens per step of every window: sizes whose batch would overflow are refused.
    require(
        3.0L * static_cast<long double>(batch) * static_cast<long double>(context) <= 2147483648.0L,
        where, "batch x context", std::to_string(batch) + " x " + std::to_string(context),
        "3 x batch x context <= 2^31 tokens");
    check_positive(where, "lr", lr);
    require(weight_decay >= 0, where, "weight_decay", weight_decay, ">= 0");
    require(eps >= 0, where, "eps", eps, ">= 0");
    require(warmup >= 1, where, "warmup", warmup, ">= 1");
    check_positive(where, "clip_norm", clip_norm);
  }
};

/// Masked action MSE: mean over unpadded positions x act_dim.
struct MaskedActionMse {
  template <std::floating_point T>
  T operator()(const Mat<T>& pred, const Mat<T>& target, const Vec<T>& mask, Mat<T>& dpred) const {
    return mse_loss<T>(pred, target, mask, dpred);
  }
};

/// An action-loss policy: returns the mean loss and writes dL/dpred.
template <class L, class T>
concept DtActionLoss = requires(const L& l, const Mat<T>& p, const Vec<T>& m, Mat<T>& d) {
  { l(p, p, m, d) } -> std::convertible_to<T>;
};

/// torch AdamW over every parameter of `model` (see file header).
template <class Model, std::floating_point T = typename Model::Scalar>
AdamW<T> make_dt_optimizer(Model& model, const DtTrainConfig& cfg) {
  std::vector<ParamRef<T>> params = collect_params<T>(model);
  if (cfg.double_update_timestep) {
    for (std::size_t i = 0, n = params.size(); i < n; ++i)
      if (params[i].name == "embed_timestep.weight") params.push_back(params[i]);
  }
  AdamWConfig oc;
  oc.lr = cfg.lr;
  oc.weight_decay = cfg.weight_decay;
  oc.eps = cfg.eps;
  oc.variant = AdamWVariant::Torch;
  return AdamW<T>(std::move(params), oc);
}

/// Runs DT updates on a borrowed model and optimiser.
/// @tparam Model a DecisionTransformer. @tparam Loss a `DtActionLoss`.
/// @tparam Sampler a `DtWindowSampler`.
template <class Model, class Loss = MaskedActionMse, class Sampler = LengthWeightedWindows>
class DtTrainer {
 public:
  using T = typename Model::Scalar;
  static_assert(DtActionLoss<Loss, T>);
  static_assert(DtWindowSampler<Sampler, T>);

  DtTrainer(Model& model, AdamW<T>& opt, DtTrainConfig cfg, Loss loss = {}, Sampler sampler = {})
      : model_(model),
        opt_(opt),
        cfg_((cfg.validate("DtTrainer::DtTrainer"), cfg)),
        loss_(loss),
        sampler_(sampler),
        schedule_(LrSchedule::warmup_constant(cfg.warmup)),
        params_(collect_params<T>(model)),
        dropout_rng_(cfg.seed, streams::kDtDropout),
        lanes_(cfg_.threads) {
    if (cfg_.threads == 2) {
      replica_.emplace(model_);
      replica_params_ = collect_params<T>(*replica_);
    }
  }

  /// One update (the `updates()`-th, 0-based) on a freshly sampled batch. Returns its loss.
  T step(const DtTrajectories<T>& data) {
    require(data.state_dim() == model_.config().state_dim, "DtTrainer::step", "state_dim",
            data.state_dim(), model_.config().state_dim);
    require(data.act_dim() == model_.config().act_dim, "DtTrainer::step", "act_dim", data.act_dim(),
            model_.config().act_dim);
    Rng batch_rng(cfg_.seed, streams::kDtBatchBase + static_cast<std::uint64_t>(opt_.steps()));
    sampler_.sample(data, cfg_.batch, cfg_.context, batch_rng, batch_);
    return step(batch_);
  }

  /// One update on a given batch. Returns its loss (before the update).
  T step(const DtBatch<T>& batch) {
    const std::int64_t k = opt_.steps();
    const bool split = replica_ && batch.B >= 2;
    T loss;
    if (!split) {
      model_.train(dropout_rng_);
      model_.zero_grad();
      const Mat<T>& pred = model_.forward(batch);
      loss = checked_loss(pred, batch, k);
      model_.backward(dpred_);
    } else {
      loss = split_forward_backward(batch, k);
    }
    last_grad_norm_ = clip_grad_norm(params_, cfg_.clip_norm);
    apply_schedule(opt_, schedule_, cfg_.lr, k);
    opt_.step(lanes_);  // one lane when threads = 1
    model_.eval();
    if (replica_) replica_->eval();
    return loss;
  }

  /// Updates done so far.
  std::int64_t updates() const { return opt_.steps(); }
  T last_grad_norm() const { return last_grad_norm_; }
  const DtTrainConfig& config() const { return cfg_; }
  Rng& dropout_rng() { return dropout_rng_; }
  const DtBatch<T>& last_batch() const { return batch_; }

 private:
  T checked_loss(const Mat<T>& pred, const DtBatch<T>& batch, std::int64_t k) {
    const T loss = loss_(pred, batch.actions, batch.mask, dpred_);
    if (!std::isfinite(static_cast<double>(loss))) {
      model_.eval();
      if (replica_) replica_->eval();
      fail<NumericalError>("DtTrainer::step", "loss at update " + std::to_string(k), loss,
                           "a finite number");
    }
    return loss;
  }

  // Lane 0: sequences [0, B0) on the model; lane 1: [B0, B) on the replica. The loss is taken
  // over the whole batch, so it and dL/dpred are those of one lane.
  T split_forward_backward(const DtBatch<T>& batch, std::int64_t k) {
    const detail::EigenSingleThread single;  // the lanes are the parallelism
    const Index B = batch.B, K = batch.K, B0 = B / 2, B1 = B - B0;
    copy_param_values(params_, replica_params_, lanes_);  // the replica gets the current weights
    slice(batch, 0, B0, half_[0]);
    slice(batch, B0, B1, half_[1]);
    replica_rng_ = dropout_rng_;
    model_.train(dropout_rng_, SequenceLane{0, B0, B1});
    replica_->train(replica_rng_, SequenceLane{B0, B1, 0});
    const Mat<T>* pred[2] = {nullptr, nullptr};
    lanes_.run(
        [&] {
          model_.zero_grad();
          pred[0] = &model_.forward(half_[0]);
        },
        [&] {
          replica_->zero_grad();
          pred[1] = &replica_->forward(half_[1]);
        });
    pred_.resize(B * K, pred[0]->cols());
    pred_.topRows(B0 * K) = *pred[0];
    pred_.bottomRows(B1 * K) = *pred[1];
    const T loss = checked_loss(pred_, batch, k);
    lanes_.run([&] { model_.backward(dpred_.topRows(B0 * K)); },
               [&] { replica_->backward(dpred_.bottomRows(B1 * K)); });
    add_param_grads(replica_params_, params_, lanes_);
    return loss;
  }

  // out = sequences [b0, b0 + n) of `in`.
  static void slice(const DtBatch<T>& in, Index b0, Index n, DtBatch<T>& out) {
    const Index K = in.K, r0 = b0 * K, rows = n * K;
    out.resize(n, K, in.states.cols(), in.actions.cols());
    out.states = in.states.middleRows(r0, rows);
    out.actions = in.actions.middleRows(r0, rows);
    out.rtg = in.rtg.middleRows(r0, rows);
    out.mask = in.mask.segment(r0, rows);
    std::copy_n(in.timesteps.begin() + r0, rows, out.timesteps.begin());
  }

  Model& model_;
  AdamW<T>& opt_;
  DtTrainConfig cfg_;
  [[no_unique_address]] Loss loss_;
  [[no_unique_address]] Sampler sampler_;
  LrSchedule schedule_;
  std::vector<ParamRef<T>> params_;  // de-duplicated list for clipping
  Rng dropout_rng_;
  DtBatch<T> batch_;
  Mat<T> dpred_;  // (B*K, A)
  T last_grad_norm_ = 0;
  // threads = 2: the replica (same weights after every step), its Rng and the two half-batches.
  detail::TwoLane lanes_;
  std::optional<Model> replica_;
  std::vector<ParamRef<T>> replica_params_;
  Rng replica_rng_;
  DtBatch<T> half_[2];
  Mat<T> pred_;  // (B*K, A) both lanes' predictions
};

}  // namespace synthrl
