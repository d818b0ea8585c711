#pragma once
/// @file algo/cql/learner.hpp
/// One SAC+CQL update exactly in the order of docs/reference.md section 6.1, with every random
/// number supplied by the caller (`CqlNoise`), so the update can be compared with an independent
/// implementation fed the same noise (tools/cql_oracle.py).
///
/// With a batch (s, a, r, s', d) of B rows and n = cql_n_actions:
///   1. (a~, log pi) = pi(s; eps_pi)                                   reparameterised
///   2. L_alpha = -mean(log alpha * (log pi + target_entropy))         alpha = exp(log alpha)
///   3. L_pi    = mean(alpha log pi - min(Q1, Q2)(s, a~))
///   4. Q_i(s, a)
///   5. a' = pi(s'; eps_next); y = rule(min(Q1', Q2')(s', a')) [- alpha log pi(a'|s')];
///      td = r + (1 - d) gamma y (no gradient);  L_td_i = mean((Q_i(s, a) - td)^2)
///   6. n uniform actions, n from pi(.|s'), n from pi(.|s), all evaluated by Q_i *at s*;
///      L_cql_i = regulariser (policies.hpp)
///   7. L_Q = L_td_1 + L_td_2 + L_cql_1 + L_cql_2
///   8. Adam steps in the order alpha, policy, Q (gradients of L_pi in the critics are discarded),
///      then target <- (1 - tau) target + tau Q.
/// All losses use the parameters at the start of the update.
///
/// Critic rows, shared by both critics (one forward pass each):
///   X (R, S + A), R = (2 + 3n) B:  [data | n uniform | n pi(s') | n pi(s) | a~]
/// The first (1 + 3n) B rows add into the critic gradients; the last B rows (policy loss) only
/// back-propagate to a~ (nn/fused_mlp.hpp).
/// Threads: with threads = 2, critic 1 (+ target 1) and critic 2 (+ target 2) run on two lanes,
/// as do the actor at s and at s', and (in update()) the actor's backward and steps beside the Q
/// step and target update; each piece's arithmetic is the same either way, so results do not
/// depend on the thread count.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <numbers>
#include <utility>
#include <vector>

#include "synthrl/algo/cql/actor.hpp"
#include "synthrl/algo/cql/config.hpp"
#include "synthrl/algo/cql/critic.hpp"
#include "synthrl/algo/cql/policies.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/detail/lane_help.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/optim/adam.hpp"

namespace synthrl {

/// A minibatch of transitions: obs, next_obs (B, S); act (B, A); rew, done (B).
template <std::floating_point T>
struct CqlBatch {
  Mat<T> obs, act, next_obs;
  Vec<T> rew, done;
  void resize(Index B, Index S, Index A) {
    obs.resize(B, S);
    next_obs.resize(B, S);
    act.resize(B, A);
    rew.resize(B);
    done.resize(B);
  }
};

/// Every random number of one update. Blocks of n*B rows are k-major: row k*B + i is the k-th
/// action of state i.
template <std::floating_point T>
struct CqlNoise {
  Mat<T> eps_pi;    // (B, A)    N(0,1), the policy-loss sample at s
  Mat<T> eps_next;  // (B, A)    N(0,1), a' at s' for the target
  Mat<T> rand_act;  // (nB, A)   U[-1, 1), CQL uniform actions
  Mat<T> eps_cur;   // (nB, A)   N(0,1), CQL actions from pi(.|s)
  Mat<T> eps_nxt;   // (nB, A)   N(0,1), CQL actions from pi(.|s')
  void resize(Index B, Index A, Index n) {
    eps_pi.resize(B, A);
    eps_next.resize(B, A);
    rand_act.resize(n * B, A);
    eps_cur.resize(n * B, A);
    eps_nxt.resize(n * B, A);
  }
  /// Draws in the order eps_pi, eps_next, rand_act, eps_cur, eps_nxt (row-major each).
  void draw(Rng& rng) {
    rng.fill_normal(eps_pi, 0.0, 1.0);
    rng.fill_normal(eps_next, 0.0, 1.0);
    rng.fill_uniform(rand_act, -1.0, 1.0);
    rng.fill_normal(eps_cur, 0.0, 1.0);
    rng.fill_normal(eps_nxt, 0.0, 1.0);
  }
};

/// Losses and diagnostics of one update.
struct CqlStats {
  double alpha_loss = 0, policy_loss = 0, qf1_loss = 0, qf2_loss = 0, cql1 = 0, cql2 = 0;
  double alpha = 0, log_pi = 0, q1_data = 0, target_q = 0;
  bool finite() const {
    for (double v : {alpha_loss, policy_loss, qf1_loss, qf2_loss, cql1, cql2, alpha, log_pi})
      if (!std::isfinite(v)) return false;
    return true;
  }
};

/// log alpha as a one-parameter module ("log_alpha").
template <std::floating_point T>
struct LogAlpha {
  RowVec<T> value = RowVec<T>::Zero(1), grad = RowVec<T>::Zero(1);
  template <class F>
  void visit_params(F&& f) {
    f("log_alpha", value, grad);
  }
};

/// Networks, optimisers and the update of SAC+CQL.
/// @tparam T float or double.
/// @tparam Reg a `ConservativeRegulariser` (default CQL(H) with importance sampling).
/// @tparam Target a `TargetRule` (default Safe Q; q_max = +inf disables it; any rule works, and
///         set_q_max exists for the rules with a bound, `BoundedTargetRule`).
template <std::floating_point T, ConservativeRegulariser<T> Reg = CqlH,
          TargetRule<T> Target = SafeQTarget>
class CqlLearner {
 public:
  /// Builds fresh networks from `rng` (critic 1, critic 2, actor; targets are copies); the
  /// regulariser from the configuration (regulariser_from, policies.hpp), a default target rule.
  CqlLearner(const CqlConfig& cfg, Rng& rng)
      : CqlLearner(cfg, rng, regulariser_from<Reg>(cfg), Target{}) {}
  /// The same with the user's regulariser and target rule (cfg's min_q_weight, cql_temp and
  /// importance_sampling are then the regulariser's business, not the learner's).
  CqlLearner(const CqlConfig& cfg, Rng& rng, Reg regulariser, Target target_rule)
      : cfg_((cfg.validate("CqlLearner::CqlLearner"), cfg)),
        critic_{CqlCritic<T>(cfg.obs_dim, cfg.act_dim, cfg.critic_hidden, rng),
                CqlCritic<T>(cfg.obs_dim, cfg.act_dim, cfg.critic_hidden, rng)},
        target_{critic_[0], critic_[1]},
        actor_(cfg.obs_dim, cfg.act_dim, cfg.actor_hidden, rng, cfg.log_std_multiplier_init,
               cfg.log_std_offset_init),
        reg_(std::move(regulariser)),
        target_rule_(std::move(target_rule)),
        lanes_(cfg.threads) {
    build_optimisers();
  }
  CqlLearner(const CqlLearner&) = delete;
  CqlLearner& operator=(const CqlLearner&) = delete;

  const CqlConfig& config() const { return cfg_; }
  CqlCritic<T>& critic(int i) { return critic_[i]; }
  CqlCritic<T>& target(int i) { return target_[i]; }
  CqlActor<T>& actor() { return actor_; }
  LogAlpha<T>& log_alpha() { return log_alpha_; }
  Adam<T>& alpha_optimizer() { return opt_alpha_.front(); }
  Adam<T>& policy_optimizer() { return opt_pi_.front(); }
  Adam<T>& q_optimizer() { return opt_q_.front(); }
  Target& target_rule() { return target_rule_; }
  const Target& target_rule() const { return target_rule_; }
  Reg& regulariser() { return reg_; }
  /// Safe-Q bound (+inf: off); only for target rules that have one.
  void set_q_max(double q_max) requires BoundedTargetRule<Target> { target_rule_.q_max = q_max; }

  /// Targets <- critics (after pre-training or loading critics).
  void hard_update_targets() {
    for (int i = 0; i < 2; ++i) {
      auto& qs = qref_[i];
      auto& ts = tref_[i];
      for (std::size_t k = 0; k < qs.size(); ++k) ts[k].flat_value() = qs[k].flat_value();
    }
  }

  /// One full update (section 6.1 steps 1-8). Throws NumericalError on a non-finite loss
  /// *before* any parameter changes.
  /// The actor's backward pass computes its weight gradients on the second lane beside its
  /// input-side products; then its optimiser steps (alpha, policy) run on one lane while the Q
  /// step and the soft target update run on the other: the three optimisers own disjoint
  /// parameters, so the result is that of compute_gradients() then apply_gradients().
  CqlStats update(const CqlBatch<T>& batch, const CqlNoise<T>& noise) {
    CqlStats st = critic_pass(batch, noise);
    if (!st.finite())
      fail<NumericalError>("CqlLearner::update",
                           "non-finite loss (alpha " + std::to_string(st.alpha_loss) + ", policy " +
                               std::to_string(st.policy_loss) + ", Q " +
                               std::to_string(st.qf1_loss + st.qf2_loss + st.cql1 + st.cql2) +
                               "); parameters left unchanged");
    const detail::EigenSingleThread single;
    help_.run(
        lanes_, [&](auto& side) { actor_backward(&side); }, [](auto&) {});
    // The actor and alpha steps are the shorter task: that lane then takes half of the Q step
    // and one soft target update.
    help_.run(
        lanes_, [&](auto&) { step_actor_and_alpha(); },
        [&](auto& side) {
          q_optimizer().step(side);
          side.split([&] { soft_update_target(1); }, [&] { soft_update_target(0); });
        });
    return st;
  }

  /// Steps 1-7: every loss and gradient, no parameter change. Gradients are left in the
  /// networks (critics: L_Q only; actor: L_pi; log_alpha: L_alpha).
  CqlStats compute_gradients(const CqlBatch<T>& b, const CqlNoise<T>& nz) {
    CqlStats st = critic_pass(b, nz);
    const detail::EigenSingleThread single;
    actor_backward();
    return st;
  }

  /// Step 8: alpha, policy and Q optimiser steps, then the soft target update.
  void apply_gradients() {
    step_actor_and_alpha();
    q_optimizer().step(lanes_);  // critic 1 and critic 2 halves on the two lanes
    soft_update_targets();
  }

  /// target <- (1 - tau) target + tau critic, for every parameter.
  void soft_update_targets() {
    lanes_.run([&] { soft_update_target(0); }, [&] { soft_update_target(1); });
  }

  /// Deterministic action tanh(mean) for obs (N, S) -> (N, A).
  void act(const Eigen::Ref<const Mat<T>>& obs, Mat<T>& action) const {
    actor_.act_deterministic(obs, action);
  }

  /// Visits every module of the agent by checkpoint name.
  template <class F>
  void visit_modules(F&& f) {
    f("qf1", critic_[0]);
    f("qf2", critic_[1]);
    f("target_qf1", target_[0]);
    f("target_qf2", target_[1]);
    f("policy", actor_);
    f("log_alpha", log_alpha_);
  }
  template <class F>
  void visit_optimizers(F&& f) {
    f("alpha_opt", alpha_optimizer());
    f("policy_opt", policy_optimizer());
    f("qf_opt", q_optimizer());
  }

 private:
  // Steps 1-7 but the actor's backward pass: losses, critic and alpha gradients.
  CqlStats critic_pass(const CqlBatch<T>& b, const CqlNoise<T>& nz) {
    const Index B = cfg_.batch, S = cfg_.obs_dim, A = cfg_.act_dim, n = cfg_.cql_n_actions;
    check_inputs(b, nz);
    const detail::EigenSingleThread single;  // the lanes are the parallelism
    const Index nb = 3 * n;                  // OOD blocks
    const Index grad_rows = (1 + nb) * B;
    const Index R = grad_rows + B;
    CqlStats st;

    // Actor at s (cached for backward): a~ with gradient, then the n pi(.|s) CQL actions; on
    // the other lane the actor at s' (no gradient, own buffers): a' for the target and the n
    // pi(.|s') CQL actions.
    const Mat<T>* a_new_p = nullptr;
    lanes_.run(
        [&] {
          actor_.forward(b.obs);
          a_new_p = &actor_.sample(nz.eps_pi);
          actor_.sample_repeat(nz.eps_cur, cur_act_, cur_logp_);
        },
        [&] {
          actor_.forward_detached(b.next_obs, next_pass_);
          actor_.sample_repeat(next_pass_, next_draw_[0], nz.eps_next, next_act_, next_logp_);
          actor_.sample_repeat(next_pass_, next_draw_[1], nz.eps_nxt, nxt_act_, nxt_logp_);
        });
    const Mat<T>& a_new = *a_new_p;
    const Vec<T>& logp = actor_.log_prob();

    // Step 2: alpha.
    const T log_alpha = log_alpha_.value(0);
    const double mean_logp = static_cast<double>(logp.mean());
    const double tgt_ent = cfg_.effective_target_entropy();
    T alpha;
    if (cfg_.automatic_entropy) {
      alpha = std::exp(log_alpha);
      st.alpha_loss = -static_cast<double>(log_alpha) * (mean_logp + tgt_ent);
      log_alpha_.grad(0) = static_cast<T>(-(mean_logp + tgt_ent));
    } else {
      alpha = static_cast<T>(cfg_.fixed_alpha);
      log_alpha_.grad(0) = T(0);
    }
    alpha_ = alpha;
    st.alpha = static_cast<double>(alpha);
    st.log_pi = mean_logp;

    // Critic inputs, shared by both critics.
    X_.resize(R, S + A);
    for (Index blk = 0; blk < 2 + nb; ++blk) X_.block(blk * B, 0, B, S) = b.obs;
    X_.block(0, S, B, A) = b.act;
    X_.block(B, S, n * B, A) = nz.rand_act;
    X_.block((1 + n) * B, S, n * B, A) = nxt_act_;
    X_.block((1 + 2 * n) * B, S, n * B, A) = cur_act_;
    X_.block(grad_rows, S, B, A) = a_new;
    Xt_.resize(B, S + A);
    Xt_.leftCols(S) = b.next_obs;
    Xt_.rightCols(A) = next_act_;
    log_density_.resize(nb * B);
    log_density_.head(n * B).setConstant(
        static_cast<T>(-static_cast<double>(A) * std::numbers::ln2));
    log_density_.segment(n * B, n * B) = nxt_logp_;
    log_density_.segment(2 * n * B, n * B) = cur_logp_;

    // Steps 3-5 forward: both critics and targets (one lane each; a lane done first takes row
    // blocks of the other's critic, so the target goes first).
    auto fwd = [&](int i, detail::LaneHelp::Side& side) {
      target_[i].predict(Xt_, tq_[i]);
      critic_[i].zero_grad();
      critic_[i].forward(X_, &side);
    };
    help_.run(
        lanes_, [&](auto& side) { fwd(0, side); }, [&](auto& side) { fwd(1, side); });

    // Target and policy-loss selection (main thread, O(B)).
    const Mat<T>& q1 = critic_[0].net().output();
    const Mat<T>& q2 = critic_[1].net().output();
    y_.resize(B);
    for (Index i = 0; i < B; ++i) y_(i) = std::min(tq_[0](i, 0), tq_[1](i, 0));
    target_rule_.apply(y_);
    if (cfg_.backup_entropy) y_ -= alpha * next_logp_;
    td_.resize(B);
    const T gamma = static_cast<T>(cfg_.discount);
    for (Index i = 0; i < B; ++i) td_(i) = b.rew(i) + (T(1) - b.done(i)) * gamma * y_(i);
    sel_[0].resize(B);
    sel_[1].resize(B);
    double pl = 0;
    for (Index i = 0; i < B; ++i) {
      const T a = q1(grad_rows + i, 0), c = q2(grad_rows + i, 0);
      sel_[0](i) = a < c ? T(1) : (a == c ? T(0.5) : T(0));
      sel_[1](i) = T(1) - sel_[0](i);
      pl += static_cast<double>(alpha * logp(i) - std::min(a, c));
    }
    st.policy_loss = pl / static_cast<double>(B);
    st.target_q = static_cast<double>(y_.mean());

    // Steps 5-7 backward: L_Q into each critic; -min(Q1,Q2) of L_pi only to a~ (one lane
    // each; a lane done first computes weight gradients of the other's).
    auto bwd = [&](int i, detail::LaneHelp::Side& side) {
      const Mat<T>& q = critic_[i].net().output();
      Mat<T>& dq = dq_[i];
      dq.resize(R, 1);
      double td_loss = 0;
      const T inv_b = T(1) / static_cast<T>(B);
      for (Index r = 0; r < B; ++r) {
        const T e = q(r, 0) - td_(r);
        td_loss += static_cast<double>(e * e);
        dq(r, 0) = T(2) * e * inv_b;
      }
      td_loss_[i] = td_loss / static_cast<double>(B);
      CqlRegInput<T> in{&q, &log_density_, B, nb};
      cql_loss_[i] = static_cast<double>(reg_(in, dq));
      for (Index r = 0; r < B; ++r) dq(grad_rows + r, 0) = -sel_[i](r) * inv_b;
      critic_[i].backward(dq, grad_rows, grad_rows, &side);
    };
    help_.run(
        lanes_, [&](auto& side) { bwd(0, side); }, [&](auto& side) { bwd(1, side); });
    st.qf1_loss = td_loss_[0];
    st.qf2_loss = td_loss_[1];
    st.cql1 = cql_loss_[0];
    st.cql2 = cql_loss_[1];
    st.q1_data = static_cast<double>(q1.topRows(B).mean());
    return st;
  }

  // Actor backward: dL_pi/da~ = -(1/B) sum_i sel_i dQ_i/da;  dL_pi/dlog pi = alpha / B.
  void actor_backward(detail::LaneHelp::Side* side = nullptr) {
    da_ = critic_[0].action_grad() + critic_[1].action_grad();
    dlogp_.setConstant(cfg_.batch, alpha_ / static_cast<T>(cfg_.batch));
    actor_.zero_grad();
    actor_.backward(da_, dlogp_, side);
  }

  void step_actor_and_alpha() {
    if (cfg_.automatic_entropy) alpha_optimizer().step();
    policy_optimizer().step();
  }

  void soft_update_target(int i) {
    const T tau = static_cast<T>(cfg_.soft_target_tau);
    const T keep = static_cast<T>(1.0 - cfg_.soft_target_tau);
    for (std::size_t k = 0; k < qref_[i].size(); ++k)
      tref_[i][k].flat_value() = keep * tref_[i][k].flat_value() + tau * qref_[i][k].flat_value();
  }

  void build_optimisers() {
    AdamConfig a;
    a.lr = cfg_.alpha_lr;
    opt_alpha_.emplace_back(log_alpha_, a);
    a.lr = cfg_.policy_lr;
    opt_pi_.emplace_back(actor_, a);
    a.lr = cfg_.qf_lr;
    std::vector<ParamRef<T>> qp = collect_params<T>(critic_[0]);
    std::vector<ParamRef<T>> q2 = collect_params<T>(critic_[1]);
    for (auto& p : q2) p.name = "qf2." + p.name;
    for (auto& p : qp) p.name = "qf1." + p.name;
    qp.insert(qp.end(), q2.begin(), q2.end());
    opt_q_.emplace_back(std::move(qp), a);
    for (int i = 0; i < 2; ++i) {
      qref_[i] = collect_params<T>(critic_[i]);
      tref_[i] = collect_params<T>(target_[i]);
    }
  }

  void check_inputs(const CqlBatch<T>& b, const CqlNoise<T>& nz) const {
    const Index B = cfg_.batch, S = cfg_.obs_dim, A = cfg_.act_dim, n = cfg_.cql_n_actions;
    const char* w = "CqlLearner::update";
    check_shape(w, "batch.obs", b.obs, B, S);
    check_shape(w, "batch.next_obs", b.next_obs, B, S);
    check_shape(w, "batch.act", b.act, B, A);
    require(b.rew.size() == B, w, "batch.rew size", b.rew.size(), B);
    require(b.done.size() == B, w, "batch.done size", b.done.size(), B);
    check_shape(w, "noise.eps_pi", nz.eps_pi, B, A);
    check_shape(w, "noise.eps_next", nz.eps_next, B, A);
    check_shape(w, "noise.rand_act", nz.rand_act, n * B, A);
    check_shape(w, "noise.eps_cur", nz.eps_cur, n * B, A);
    check_shape(w, "noise.eps_nxt", nz.eps_nxt, n * B, A);
  }

  CqlConfig cfg_;
  CqlCritic<T> critic_[2];
  CqlCritic<T> target_[2];
  CqlActor<T> actor_;
  LogAlpha<T> log_alpha_;
  // Optimisers live in one-element vectors so they can be built after the networks.
  std::vector<Adam<T>> opt_alpha_, opt_pi_, opt_q_;
  std::vector<ParamRef<T>> qref_[2], tref_[2];
  [[no_unique_address]] Reg reg_;
  [[no_unique_address]] Target target_rule_;
  detail::TwoLane lanes_;
  detail::LaneHelp help_;  // work sharing between the lanes inside a phase

  Mat<T> next_act_, nxt_act_, cur_act_;  // (B, A), (nB, A), (nB, A)
  Vec<T> next_logp_, nxt_logp_, cur_logp_;
  typename CqlActor<T>::Detached next_pass_;     // the actor at s' (second lane)
  typename CqlActor<T>::Sampling next_draw_[2];  // its samples: a' (B), the CQL actions (nB)
  Mat<T> X_;                                     // (R, S + A)
  Mat<T> Xt_;                                    // (B, S + A)
  Vec<T> log_density_;                           // (3n B)
  Mat<T> tq_[2];                                 // (B, 1) target Q
  Vec<T> y_, td_, sel_[2];                       // (B)
  Mat<T> dq_[2];                                 // (R, 1)
  double td_loss_[2] = {0, 0}, cql_loss_[2] = {0, 0};
  Mat<T> da_;     // (B, A)
  Vec<T> dlogp_;  // (B)
  T alpha_ = 0;   // alpha of the current update
};

}  // namespace synthrl
