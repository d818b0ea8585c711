#pragma once
/// @file algo/pretrain/next_token.hpp
/// Next-token pre-training of a `GptLm` on synthetic tokens (docs/reference.md section 2.1):
///   per update k:  tokens (B, L) [, targets (B, L)] = source.next()
///                  L = CE(model(tokens)) (next token, or the given targets for Identity/Mapping)
///                  lr_k = lr * schedule(k);  transformers.AdamW (eps 1e-6, decay on all params)
/// No gradient clipping (the reference has none). Dropout noise comes from one Rng stream that
/// is checkpointed with the model.
/// Threads: with threads = 2 a replica of the LM (given the current weights every update) takes
/// the second half of the batch's sequences on a second lane; dropout masks are the single-lane
/// ones (nn/dropout.hpp, lanes), the two loss shares and the gradients are summed, so 1 and 2
/// threads agree to float rounding.
///
/// Sources: anything with `void next(TokenMat& tokens, TokenMat* targets)` that fills a
/// (batch, length) block (streamed generators), or `TokenRows` over an in-memory matrix
/// (a token file): rows shuffled once with the seed, then served in that order every epoch
/// (the reference shuffles once and repeats the order; its Python `random` shuffle itself is not
/// reproduced). The row cursor depends only on the update index, so resuming is exact.
///
/// Schedules: `paper_schedule(updates)` is the reference's linear warm-up/decay stepped twice per
/// update under 2-process Accelerate, scaled to the run length: warm-up over updates/4, zero at
/// 2 x updates (20k updates -> warm-up 5k, zero at 40k, exactly the published trajectory).

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/two_lane.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/schedule.hpp"

namespace synthrl {

/// A source of pre-training batches.
template <class S>
concept TokenBatchSource = requires(S& s, TokenMat& tok, TokenMat* tgt) {
  s.next(tok, tgt);
};

/// Batches of rows of an in-memory token matrix (N, L) (+ optional targets), shuffled once.
class TokenRows {
 public:
  /// `batch` rows per call; `seed` fixes the one-time shuffle. Throws InvalidArgument on
  /// mismatched shapes or fewer rows than one batch.
  TokenRows(TokenMat tokens, TokenMat targets, Index batch, std::uint64_t seed)
      : tokens_(std::move(tokens)), targets_(std::move(targets)), batch_(batch) {
    constexpr const char* kWhere = "TokenRows::TokenRows";
    require(batch >= 1, kWhere, "batch", batch, ">= 1");
    require(tokens_.rows() >= batch, kWhere, "token rows", tokens_.rows(),
            ">= the batch size " + std::to_string(batch));
    if (targets_.size() > 0) check_same_shape(kWhere, "targets", targets_, tokens_);
    order_.resize(static_cast<std::size_t>(tokens_.rows()));
    std::iota(order_.begin(), order_.end(), Index{0});
    Rng rng(seed, streams::kTokenOrder);
    for (std::size_t i = order_.size(); i > 1; --i)  // Fisher-Yates
      std::swap(order_[i - 1], order_[static_cast<std::size_t>(rng.below(i))]);
  }
  TokenRows(TokenMat tokens, Index batch, std::uint64_t seed)
      : TokenRows(std::move(tokens), TokenMat(), batch, seed) {}

  bool has_targets() const { return targets_.size() > 0; }
  Index length() const { return tokens_.cols(); }
  Index rows() const { return tokens_.rows(); }
  /// Position of the next batch (rows served so far); settable for resuming.
  std::int64_t cursor() const { return cursor_; }
  void seek(std::int64_t batches_done) { cursor_ = batches_done * batch_; }

  void next(TokenMat& tokens, TokenMat* targets) {
    tokens.resize(batch_, tokens_.cols());
    if (targets && has_targets()) targets->resize(batch_, tokens_.cols());
    const auto N = static_cast<std::int64_t>(order_.size());
    for (Index b = 0; b < batch_; ++b) {
      const Index r = order_[static_cast<std::size_t>((cursor_ + b) % N)];
      tokens.row(b) = tokens_.row(r);
      if (targets && has_targets()) targets->row(b) = targets_.row(r);
    }
    cursor_ += batch_;
  }

 private:
  TokenMat tokens_, targets_;  // (N, L)
  Index batch_;
  std::vector<Index> order_;
  std::int64_t cursor_ = 0;
};

/// Batches of `batch` sequences pulled straight from a generator ("online" mode). `Gen` has
/// `next(Eigen::Ref<TokenMat>)` (next-token data) or `next(Ref<TokenMat> x, Ref<TokenMat> y)`
/// (Identity / Mapping tasks) and `seek(sequence)`, like the synthetic sources.
template <class Gen>
class StreamBatches {
 public:
  static constexpr bool kTargets = requires(Gen & g, Eigen::Ref<TokenMat> x) { g.next(x, x); };

  StreamBatches(Gen& gen, Index batch, Index length) : gen_(gen), batch_(batch), length_(length) {
    require(batch >= 1, "StreamBatches::StreamBatches", "batch", batch, ">= 1");
    require(length >= 1, "StreamBatches::StreamBatches", "length", length, ">= 1");
  }
  bool has_targets() const { return kTargets; }
  Index length() const { return length_; }
  /// Positions the generator after `batches_done` batches (resuming).
  void seek(std::int64_t batches_done) { gen_.seek(static_cast<Index>(batches_done * batch_)); }

  void next(TokenMat& tokens, TokenMat* targets) {
    tokens.resize(batch_, length_);
    if constexpr (kTargets) {
      TokenMat& y = targets ? *targets : scratch_;
      y.resize(batch_, length_);
      gen_.next(tokens, y);
    } else {
      gen_.next(tokens);
    }
  }

 private:
  Gen& gen_;
  Index batch_, length_;
  TokenMat scratch_;
};

/// Numbers of next-token pre-training (defaults: the paper's).
struct NextTokenConfig {
  double lr = 3e-4;
  double weight_decay = 0.01;
  double eps = 1e-6;
  std::uint64_t seed = 0;
  int threads = 1;  ///< 1, or 2 lanes splitting the batch (see file header)
  void validate(const char* where) const {
    require(threads == 1 || threads == 2, where, "threads", threads, "1 or 2");
    check_positive(where, "lr", lr);
    require(weight_decay >= 0, where, "weight_decay", weight_decay, ">= 0");
    require(eps >= 0, where, "eps", eps, ">= 0");
  }
};

/// The reference schedule scaled to `updates` (see file header).
inline LrSchedule paper_schedule(std::int64_t updates) {
  require(updates >= 1, "paper_schedule", "updates", updates, ">= 1");
  return LrSchedule::linear_warmup_decay(updates / 2, 4 * updates).stepped_per_update(2);
}

/// transformers.AdamW over every parameter of the LM.
template <std::floating_point T>
AdamW<T> make_pretrain_optimizer(GptLm<T>& lm, const NextTokenConfig& cfg) {
  AdamWConfig oc;
  oc.lr = cfg.lr;
  oc.weight_decay = cfg.weight_decay;
  oc.eps = cfg.eps;
  oc.variant = AdamWVariant::HuggingFace;
  return AdamW<T>(lm, oc);
}

/// Runs next-token updates on a borrowed LM and optimiser.
template <std::floating_point T>
class NextTokenTrainer {
 public:
  NextTokenTrainer(GptLm<T>& lm, AdamW<T>& opt, NextTokenConfig cfg, LrSchedule schedule)
      : lm_(lm),
        opt_(opt),
        cfg_((cfg.validate("NextTokenTrainer::NextTokenTrainer"), cfg)),
        schedule_(schedule),
        dropout_rng_(cfg.seed, streams::kPretrainDropout),
        lanes_(cfg_.threads) {
    if (cfg_.threads == 2) {
      replica_.emplace(lm_);
      params_ = collect_params<T>(lm_);
      replica_params_ = collect_params<T>(*replica_);
    }
  }

  /// One update on the next batch of `source`. Returns the loss before the update.
  template <TokenBatchSource Source>
  T step(Source& source) {
    source.next(tokens_, &targets_);
    const bool use_targets = targets_.rows() == tokens_.rows() &&
                             targets_.cols() == tokens_.cols() && targets_.size() > 0;
    return step(tokens_, use_targets ? &targets_ : nullptr);
  }

  /// One update on given tokens (B, L) [and targets].
  T step(const TokenMat& tokens, const TokenMat* targets = nullptr) {
    const std::int64_t k = opt_.steps();
    T loss;
    try {
      loss = replica_ && tokens.rows() >= 2 ? split_loss(tokens, targets)
                                            : one_lane_loss(tokens, targets);
    } catch (...) {
      lm_.eval();
      if (replica_) replica_->eval();
      throw;
    }
    lm_.eval();
    if (replica_) replica_->eval();
    if (!std::isfinite(static_cast<double>(loss)))
      fail<NumericalError>("NextTokenTrainer::step", "loss at update " + std::to_string(k), loss,
                           "a finite number");
    apply_schedule(opt_, schedule_, cfg_.lr, k);
    opt_.step(lanes_);  // one lane when threads = 1
    return loss;
  }

  /// Mean loss over `batches` batches of `source` without updating (dropout off).
  template <TokenBatchSource Source>
  double evaluate(Source& source, Index batches) {
    lm_.eval();
    double s = 0;
    for (Index i = 0; i < batches; ++i) {
      source.next(tokens_, &targets_);
      const bool use_targets = targets_.size() > 0 && targets_.rows() == tokens_.rows();
      s += static_cast<double>(lm_.loss(tokens_, use_targets ? &targets_ : nullptr, false));
    }
    return s / static_cast<double>(std::max<Index>(1, batches));
  }

  std::int64_t updates() const { return opt_.steps(); }
  double current_lr() const { return opt_.lr(); }
  Rng& dropout_rng() { return dropout_rng_; }
  const LrSchedule& schedule() const { return schedule_; }

 private:
  T one_lane_loss(const TokenMat& tokens, const TokenMat* targets) {
    lm_.train(dropout_rng_);
    lm_.zero_grad();
    return lm_.loss(tokens, targets, true);
  }

  // Lane 0: sequences [0, B0) on the LM, lane 1: [B0, B) on the replica.
  T split_loss(const TokenMat& tokens, const TokenMat* targets) {
    const detail::EigenSingleThread single;  // the lanes are the parallelism
    const Index B = tokens.rows(), B0 = B / 2, B1 = B - B0;
    copy_param_values(params_, replica_params_, lanes_);
    half_tokens_[0] = tokens.topRows(B0);
    half_tokens_[1] = tokens.bottomRows(B1);
    if (targets) {
      half_targets_[0] = targets->topRows(B0);
      half_targets_[1] = targets->bottomRows(B1);
    }
    replica_rng_ = dropout_rng_;
    lm_.train(dropout_rng_, SequenceLane{0, B0, B1});
    replica_->train(replica_rng_, SequenceLane{B0, B1, 0});
    T part[2];
    lanes_.run(
        [&] {
          lm_.zero_grad();
          part[0] = lm_.loss(half_tokens_[0], targets ? &half_targets_[0] : nullptr, true, B);
        },
        [&] {
          replica_->zero_grad();
          part[1] = replica_->loss(half_tokens_[1], targets ? &half_targets_[1] : nullptr, true, B);
        });
    add_param_grads(replica_params_, params_, lanes_);
    return part[0] + part[1];
  }

  GptLm<T>& lm_;
  AdamW<T>& opt_;
  NextTokenConfig cfg_;
  LrSchedule schedule_;
  Rng dropout_rng_;
  TokenMat tokens_, targets_;  // (B, L)
  // threads = 2: the replica, its Rng, parameter views of both and the half batches.
  detail::TwoLane lanes_;
  std::optional<GptLm<T>> replica_;
  std::vector<ParamRef<T>> params_, replica_params_;
  Rng replica_rng_;
  TokenMat half_tokens_[2], half_targets_[2];
};

}  // namespace synthrl
