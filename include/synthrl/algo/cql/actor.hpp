#pragma once
/// @file algo/cql/actor.hpp
/// SAC tanh-Gaussian actor of the reference CQL (docs/reference.md section 6.1):
///
///   [mu | r] = MLP(s)                    (N, 2A)   obs -> 256 -> 256 -> 2A, ReLU;
///                                                  last layer xavier(0.01), bias 0
///   l = m r + o                          (N, A)    learnable scalars m ("log_std_multiplier",
///                                                  init 1) and o ("log_std_offset", init -1)
///   a = tanh(mu + exp(clamp(l, -20, 2)) eps),  log pi(a|s) with the tanh correction
///                                                  (nn/tanh_gaussian.hpp)
///   deterministic action (evaluation): tanh(mu)
/// Backward: dmu, dl from TanhGaussian;  dr = m dl;  dm += sum(r dl);  do += sum(dl);
///           d[mu | r] back through the MLP (nn/fused_mlp.hpp, nn/mlp.hpp).

#include <cmath>
#include <concepts>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/tanh_gaussian.hpp"

namespace synthrl {

/// Tanh-Gaussian policy with a learnable affine map of the log-std output.
/// @tparam T floating-point scalar (`std::floating_point`).
template <std::floating_point T>
class CqlActor {
 public:
  CqlActor() = default;
  CqlActor(Index obs_dim, Index act_dim, const std::vector<Index>& hidden, Rng& rng,
           double log_std_multiplier = 1.0, double log_std_offset = -1.0)
      : obs_dim_(obs_dim), act_dim_(act_dim) {
    require(obs_dim >= 1, "CqlActor::CqlActor", "obs_dim", obs_dim, ">= 1");
    require(act_dim >= 1, "CqlActor::CqlActor", "act_dim", act_dim, ">= 1");
    net_ = FusedMlp<T>(obs_dim, hidden, 2 * act_dim, rng);
    init_xavier_uniform(net_.head().weight(), 0.01, rng);
    net_.head().bias().setZero();
    mult_.setConstant(1, static_cast<T>(log_std_multiplier));
    offset_.setConstant(1, static_cast<T>(log_std_offset));
    dmult_.setZero(1);
    doffset_.setZero(1);
  }

  Index obs_dim() const { return obs_dim_; }
  Index act_dim() const { return act_dim_; }
  /// The network obs (N, S) -> [mu | r] (N, 2A).
  FusedMlp<T>& net() { return net_; }
  const FusedMlp<T>& net() const { return net_; }

  /// Runs the network on obs (N, S) and keeps mean and log-std (before the clamp) for the
  /// sampling calls below. Caches for backward().
  void forward(const Eigen::Ref<const Mat<T>>& obs) {
    const Mat<T>& y = net_.forward(obs);
    split(y);
  }

  /// Reparameterised sample with gradient: eps (N, A) -> action (N, A); log_prob() (N).
  const Mat<T>& sample(const Eigen::Ref<const Mat<T>>& eps) {
    return tg_.forward(mean_, log_std_, eps);
  }
  const Vec<T>& log_prob() const { return tg_.log_prob(); }

  /// K samples per state without gradient: eps (K*N, A) with row k*N + i for state i ->
  /// action (K*N, A), logp (K*N).
  void sample_repeat(const Eigen::Ref<const Mat<T>>& eps, Mat<T>& action, Vec<T>& logp) {
    repeat(mean_, log_std_, eps, rep_mean_, rep_log_std_, tg_nograd_, action, logp);
  }

  /// Buffers of a pass that leaves this actor's caches alone (one per concurrent pass).
  struct Detached {
    detail::GemmWorkspace<T> ws;
    Mat<T> y, work[2], mean, raw, log_std;  // as the actor's own
  };
  /// Buffers of one sample_repeat from a detached pass: one per call of a different K, so that
  /// no call resizes another's (no allocation once warm).
  struct Sampling {
    Mat<T> rep_mean, rep_log_std;  // (K*N, A)
    TanhGaussian<T> tg;
  };
  /// No-gradient pass at obs (N, S) into `d` (the s' pass of an update): same values as
  /// forward(obs), but it reads only the weights, so it may run on another thread while
  /// forward/sample/backward run here.
  void forward_detached(const Eigen::Ref<const Mat<T>>& obs, Detached& d) const {
    net_.predict(obs, d.y, d.work, d.ws);
    split(d.y, d.mean, d.raw, d.log_std);
  }
  /// sample_repeat from a detached pass, with the buffers `s`.
  void sample_repeat(const Detached& d, Sampling& s, const Eigen::Ref<const Mat<T>>& eps,
                     Mat<T>& action, Vec<T>& logp) const {
    repeat(d.mean, d.log_std, eps, s.rep_mean, s.rep_log_std, s.tg, action, logp);
  }

  /// Gradients of the last sample(): da (N, A), dlogp (N). Adds into every parameter. Given a
  /// LaneHelp side, the weight gradients may run on the other lane beside the input-side
  /// products (same bits as one lane).
  void backward(const Eigen::Ref<const Mat<T>>& da, const Eigen::Ref<const Vec<T>>& dlogp,
                detail::LaneHelp::Side* side = nullptr) {
    tg_.backward(da, dlogp);
    const Mat<T>& dl = tg_.log_std_grad();  // (N, A)
    const Index N = dl.rows(), A = act_dim_;
    dy_.resize(N, 2 * A);
    dy_.leftCols(A) = tg_.mean_grad();
    dy_.rightCols(A) = dl * mult_(0);
    dmult_(0) += (raw_.array() * dl.array()).sum();
    doffset_(0) += dl.sum();
    net_.backward(dy_, N, N, 0, side);
  }

  /// Deterministic action tanh(mu) for evaluation, without touching the caches.
  void act_deterministic(const Eigen::Ref<const Mat<T>>& obs, Mat<T>& action) const {
    net_.predict(obs, pred_, work_);
    action = pred_.leftCols(act_dim_).array().tanh().matrix();
  }

  void zero_grad() {
    net_.zero_grad();
    dmult_.setZero();
    doffset_.setZero();
  }
  /// "fc0.*", "fc1.*", "last_fc_layer.*", "log_std_multiplier", "log_std_offset".
  template <class F>
  void visit_params(F&& f) {
    net_.visit_params(f, "last_fc_layer.");
    f("log_std_multiplier", mult_, dmult_);
    f("log_std_offset", offset_, doffset_);
  }

  const Mat<T>& mean() const { return mean_; }
  const Mat<T>& log_std() const { return log_std_; }

 private:
  void split(const Mat<T>& y) { split(y, mean_, raw_, log_std_); }
  void split(const Mat<T>& y, Mat<T>& mean, Mat<T>& raw, Mat<T>& log_std) const {
    const Index A = act_dim_;
    mean = y.leftCols(A);
    raw = y.rightCols(A);
    log_std = (raw.array() * mult_(0) + offset_(0)).matrix();
  }
  void repeat(const Mat<T>& mean, const Mat<T>& log_std, const Eigen::Ref<const Mat<T>>& eps,
              Mat<T>& rep_mean, Mat<T>& rep_log_std, TanhGaussian<T>& tg, Mat<T>& action,
              Vec<T>& logp) const {
    const Index N = mean.rows();
    require(N > 0 && eps.rows() % N == 0 && eps.cols() == act_dim_, "CqlActor::sample_repeat",
            "eps shape", shape_str(eps.rows(), eps.cols()),
            "(K*" + std::to_string(N) + ", " + std::to_string(act_dim_) + ")");
    const Index K = eps.rows() / N;
    rep_mean.resize(K * N, act_dim_);
    rep_log_std.resize(K * N, act_dim_);
    for (Index k = 0; k < K; ++k) {
      rep_mean.middleRows(k * N, N) = mean;
      rep_log_std.middleRows(k * N, N) = log_std;
    }
    action = tg.forward(rep_mean, rep_log_std, eps);
    logp = tg.log_prob();
  }

  Index obs_dim_ = 0, act_dim_ = 0;
  FusedMlp<T> net_;
  RowVec<T> mult_, dmult_, offset_, doffset_;  // (1, 1)
  Mat<T> mean_, raw_, log_std_;                // (N, A)
  Mat<T> rep_mean_, rep_log_std_;              // (K*N, A)
  Mat<T> dy_;                                  // (N, 2A)
  TanhGaussian<T> tg_, tg_nograd_;
  mutable Mat<T> pred_;     // (N, 2A)
  mutable Mat<T> work_[2];  // predict() scratch
};

}  // namespace synthrl
