#pragma once
/// @file optim/adam.hpp
/// Adam (arXiv:1412.6980) and AdamW (arXiv:1711.05101), reproducing the update rules of
/// torch.optim.Adam / torch.optim.AdamW 1.13 and of transformers.AdamW 4.12 (correct_bias=True).
///
/// Per element of a parameter p with gradient g, at that tensor's step count t (after increment),
/// bc1 = 1 - beta1^t, bc2 = 1 - beta2^t:
///
///   Adam (L2 decay, torch):    g' = g + wd p
///                              m  = beta1 m + (1 - beta1) g'
///                              v  = beta2 v + (1 - beta2) g'^2
///                              p -= (lr / bc1) m / (sqrt(v) / sqrt(bc2) + eps)
///   AdamW, Torch variant:      p *= 1 - lr wd                          (decay first)
///                              then the Adam rule with g' = g
///   AdamW, HuggingFace variant: m, v as above with g' = g
///                              p -= (lr sqrt(bc2) / bc1) m / (sqrt(v) + eps)   (eps not corrected)
///                              p -= lr wd p                            (decay last, updated p)
///
/// Arithmetic happens in the parameter type T with the library's scalars rounded to T, one
/// operation at a time, in the order the reference kernels use (torch's AVX2 kernels fuse some
/// multiply-adds, so float results agree to about 1e-6 relative, double to about 1e-12).
///
/// State: m and v live in two flat buffers allocated at construction, one slice per distinct
/// tensor, addressed by index; `step()` allocates nothing.
///
/// Repeated tensors (the reference DT lists the timestep/position table twice): an entry whose
/// value pointer equals an earlier entry's shares that entry's state (m, v and step count), and
/// each occurrence applies a full update in list order, advancing the shared step count, exactly
/// like torch 1.13's per-tensor `state['step']` (and transformers' integer step). For distinct
/// tensors the per-tensor count equals `steps()`, the number of `step()` calls.
/// Step counts are int64; torch keeps them in a float32 tensor, which is the same number up to
/// 2^24 = 16.7M increments (the reference runs stay below 2.1M).

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/params.hpp"
#include "synthrl/optim/param_module.hpp"

namespace synthrl {

/// Which decoupled weight-decay rule AdamW follows.
enum class AdamWVariant {
  Torch,        ///< torch.optim.AdamW: p *= 1 - lr wd before the Adam update.
  HuggingFace,  ///< transformers.AdamW: uncorrected eps, p -= lr wd p after the update.
};

/// Hyper-parameters of `Adam` (torch.optim.Adam defaults).
struct AdamConfig {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;  ///< L2: added to the gradient as wd * p.
};

/// Hyper-parameters of `AdamW` (torch.optim.AdamW defaults; transformers uses eps 1e-6, wd 0).
struct AdamWConfig {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 1e-2;  ///< Decoupled decay, see `AdamWVariant`.
  AdamWVariant variant = AdamWVariant::Torch;
};

/// Chooses, by parameter name, which entries get weight decay (called once per entry at
/// construction). An empty filter decays every entry.
using DecayFilter = std::function<bool(std::string_view name)>;

namespace detail {

enum class AdamRule { L2, DecoupledTorch, DecoupledHuggingFace };

/// Shared state and bookkeeping of Adam and AdamW; not used directly.
template <std::floating_point T>
class AdamBase {
 public:
  /// "Adam" or "AdamW" (recorded in checkpoints).
  const std::string& kind() const { return cls_; }
  /// Current learning rate.
  double lr() const { return lr_; }
  /// Sets the learning rate used by the next `step()` (schedules call this every update).
  void set_lr(double lr) {
    require(lr >= 0.0 && std::isfinite(lr), cls_ + "::set_lr", "lr", lr, ">= 0 and finite");
    lr_ = lr;
  }
  double weight_decay() const { return wd_; }
  double beta1() const { return beta1_; }
  double beta2() const { return beta2_; }
  double eps() const { return eps_; }

  /// Number of `step()` calls so far.
  std::int64_t steps() const { return steps_; }

  /// Sets every gradient to zero (each distinct tensor once).
  void zero_grad() {
    for (std::size_t i = 0; i < params_.size(); ++i)
      if (state_param_[slot_[i]] == i) params_[i].flat_grad().setZero();
  }

  /// The parameter list in update order, repeated tensors included.
  const std::vector<ParamRef<T>>& params() const { return params_; }
  /// Whether entry `i` of `params()` receives weight decay.
  bool decays(std::size_t i) const { return decay_.at(i) != 0; }
  /// Index of the state slot used by entry `i` of `params()`.
  std::size_t state_index(std::size_t i) const { return slot_.at(i); }
  /// Number of distinct tensors (state slots).
  std::size_t num_states() const { return state_param_.size(); }

  /// Visits every state slot: f(std::string_view name, Eigen::Map<Mat<T>> m,
  /// Eigen::Map<Mat<T>> v, std::int64_t& step). The name is that of the first entry using the
  /// slot; m and v have the parameter's shape; `step` is the slot's own count (writable, for
  /// restoring a checkpoint).
  template <class F>
  void visit_state(F&& f) {
    for (std::size_t s = 0; s < state_param_.size(); ++s) {
      const ParamRef<T>& p = params_[state_param_[s]];
      Eigen::Map<Mat<T>> m(m_.data() + offset_[s], p.rows, p.cols);
      Eigen::Map<Mat<T>> v(v_.data() + offset_[s], p.rows, p.cols);
      f(std::string_view(p.name), m, v, state_step_[s]);
    }
  }

  /// Restores the `step()` call count (checkpoints).
  void set_steps(std::int64_t steps) {
    require(steps >= 0, cls_ + "::set_steps", "steps", steps, ">= 0");
    steps_ = steps;
  }

  /// Forgets m, v and every step count (a fresh optimiser over the same parameters).
  void reset_state() {
    m_.setZero();
    v_.setZero();
    for (auto& s : state_step_) s = 0;
    steps_ = 0;
  }

 protected:
  AdamBase(std::string cls, std::vector<ParamRef<T>> params, double lr, double beta1, double beta2,
           double eps, double weight_decay, const DecayFilter& decay)
      : cls_(std::move(cls)),
        params_(std::move(params)),
        lr_(lr),
        beta1_(beta1),
        beta2_(beta2),
        eps_(eps),
        wd_(weight_decay) {
    const std::string where = cls_ + "::" + cls_;
    require(lr >= 0.0 && std::isfinite(lr), where, "lr", lr, ">= 0 and finite");
    require(beta1 >= 0.0 && beta1 < 1.0, where, "beta1", beta1, "in [0, 1)");
    require(beta2 >= 0.0 && beta2 < 1.0, where, "beta2", beta2, "in [0, 1)");
    require(eps >= 0.0 && std::isfinite(eps), where, "eps", eps, ">= 0 and finite");
    require(weight_decay >= 0.0 && std::isfinite(weight_decay), where, "weight_decay", weight_decay,
            ">= 0 and finite");
    require(!params_.empty(), where, "number of parameters", 0, ">= 1");
    build_slots(where, decay);
  }

  /// One update of every entry with `rule`; the caller has checked nothing, so this only reads.
  void step_impl(AdamRule rule) {
    step_entries(rule, 0, params_.size());
    ++steps_;
  }
  /// The same update with entries [0, cut) on lane 0 and [cut, n) on lane 1, where `cut`
  /// halves the elements without splitting a repeated tensor: every entry sees the same
  /// operations as in step_impl(rule), so the results are identical.
  template <class Lanes>
  void step_impl(AdamRule rule, Lanes& lanes) {
    lanes.run([&] { step_entries(rule, 0, cut_); },
              [&] { step_entries(rule, cut_, params_.size()); });
    ++steps_;
  }

 private:
  // Element-wise update of one entry; p, g: (size), m, v: the entry's state slice (size).
  // Processed in blocks of kBlock elements: pass 1 updates m and v (and applies the decay that
  // precedes the step), sqrt(v) goes into a stack buffer with an IEEE vector sqrt, pass 2
  // updates p. Every element sees exactly the scalar operation sequence of the file comment;
  // the split only lets the compiler vectorise (std::sqrt's errno path would block it).
  void update(AdamRule rule, const ParamRef<T>& ref, T* m, T* v, std::int64_t t, double wd) const {
    const Index n = ref.size();
    T* p = ref.value;
    const T* g = ref.grad;
    const double bc1 = 1.0 - std::pow(beta1_, static_cast<double>(t));
    const double bc2 = 1.0 - std::pow(beta2_, static_cast<double>(t));
    Coefs c;
    c.b1 = static_cast<T>(beta1_);
    c.one_b1 = static_cast<T>(1.0 - beta1_);
    c.b2 = static_cast<T>(beta2_);
    c.one_b2 = static_cast<T>(1.0 - beta2_);
    c.eps = static_cast<T>(eps_);
    c.l2 = static_cast<T>(wd);
    c.shrink = static_cast<T>(1.0 - lr_ * wd);
    c.neg_decay = static_cast<T>(-lr_ * wd);
    const bool hf = rule == AdamRule::DecoupledHuggingFace;
    c.neg_step = hf ? static_cast<T>(-(lr_ * std::sqrt(bc2) / bc1)) : static_cast<T>(-(lr_ / bc1));
    c.sqrt_bc2 = static_cast<T>(std::sqrt(bc2));
    T root[kBlock];  // sqrt(v) of the current block
    for (Index j0 = 0; j0 < n; j0 += kBlock) {
      const Index len = std::min<Index>(kBlock, n - j0);
      T *pb = p + j0, *mb = m + j0, *vb = v + j0;
      const T* gb = g + j0;
      if (rule == AdamRule::DecoupledTorch) {
        moments<true, false>(c, pb, gb, mb, vb, len);
      } else if (rule == AdamRule::L2 && wd != 0.0) {
        moments<false, true>(c, pb, gb, mb, vb, len);
      } else {
        moments<false, false>(c, pb, gb, mb, vb, len);
      }
      sqrt_block(vb, root, len);
      if (!hf) {
        for (Index j = 0; j < len; ++j)
          pb[j] = pb[j] + c.neg_step * mb[j] / (root[j] / c.sqrt_bc2 + c.eps);
      } else {
        for (Index j = 0; j < len; ++j) pb[j] = pb[j] + c.neg_step * mb[j] / (root[j] + c.eps);
        if (wd > 0.0)
          for (Index j = 0; j < len; ++j) pb[j] = pb[j] + c.neg_decay * pb[j];
      }
    }
  }

  static constexpr Index kBlock = 256;
  struct Coefs {
    T b1, one_b1, b2, one_b2, eps, l2, shrink, neg_decay, neg_step, sqrt_bc2;
  };

  // Pass 1 on a block: optional torch AdamW shrink, optional L2 term, then m and v.
  template <bool Shrink, bool L2>
  static void moments(const Coefs& c, T* p, const T* g, T* m, T* v, Index len) {
    for (Index j = 0; j < len; ++j) {
      if constexpr (Shrink) p[j] = p[j] * c.shrink;
      T gj = g[j];
      if constexpr (L2) gj = gj + c.l2 * p[j];
      m[j] = m[j] * c.b1;
      m[j] = m[j] + c.one_b1 * gj;
      v[j] = v[j] * c.b2;
      v[j] = v[j] + c.one_b2 * gj * gj;
    }
  }

  // out = sqrt(in), correctly rounded (SSE2 sqrtps/sqrtpd where available: no errno branch).
  static void sqrt_block(const T* in, T* out, Index len) {
    Index j = 0;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<T, float>) {
      for (; j + 4 <= len; j += 4) _mm_storeu_ps(out + j, _mm_sqrt_ps(_mm_loadu_ps(in + j)));
    } else if constexpr (std::is_same_v<T, double>) {
      for (; j + 2 <= len; j += 2) _mm_storeu_pd(out + j, _mm_sqrt_pd(_mm_loadu_pd(in + j)));
    }
#endif
    for (; j < len; ++j) out[j] = std::sqrt(in[j]);
  }

  void step_entries(AdamRule rule, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t s = slot_[i];
      const std::int64_t t = ++state_step_[s];
      const double wd = decay_[i] ? wd_ : 0.0;
      update(rule, params_[i], m_.data() + offset_[s], v_.data() + offset_[s], t, wd);
    }
  }

  void build_slots(const std::string& where, const DecayFilter& decay) {
    slot_.resize(params_.size());
    decay_.resize(params_.size());
    Index total = 0;
    for (std::size_t i = 0; i < params_.size(); ++i) {
      const ParamRef<T>& p = params_[i];
      if (p.rows < 0 || p.cols < 0 || (p.size() > 0 && (p.value == nullptr || p.grad == nullptr)))
        fail<InvalidArgument>(where, "parameter '" + p.name + "' is not a valid tensor",
                              shape_str(p.rows, p.cols), "non-null value and grad");
      if (p.value == p.grad && p.size() > 0)
        fail<InvalidArgument>(where, "parameter '" + p.name + "' uses its value as gradient");
      decay_[i] = (!decay || decay(p.name)) ? 1 : 0;
      std::size_t s = state_param_.size();
      for (std::size_t k = 0; k < state_param_.size(); ++k) {
        const ParamRef<T>& q = params_[state_param_[k]];
        if (q.value == p.value && p.size() > 0) {
          if (q.grad != p.grad || q.rows != p.rows || q.cols != p.cols)
            fail<InvalidArgument>(where,
                                  "repeated parameter '" + p.name + "' differs from '" + q.name +
                                      "' (shape or gradient buffer)",
                                  shape_str(p.rows, p.cols), shape_str(q.rows, q.cols));
          s = k;
          break;
        }
        if (overlaps(p.value, p.size(), q.value, q.size()) ||
            overlaps(p.grad, p.size(), q.grad, q.size()))
          fail<InvalidArgument>(where, "parameters '" + p.name + "' and '" + q.name +
                                           "' overlap in memory without being the same tensor");
      }
      if (s == state_param_.size()) {
        state_param_.push_back(i);
        offset_.push_back(total);
        state_step_.push_back(0);
        total += p.size();
      }
      slot_[i] = s;
    }
    m_ = Vec<T>::Zero(total);
    v_ = Vec<T>::Zero(total);
    cut_ = half_split(params_);  // no tensor (state slot) on both lanes
  }

  static bool overlaps(const T* a, Index na, const T* b, Index nb) {
    if (na == 0 || nb == 0) return false;
    const std::less<const T*> lt;
    return lt(a, b + nb) && lt(b, a + na);
  }

  std::string cls_;
  std::vector<ParamRef<T>> params_;       // update order, repeats included
  std::vector<std::size_t> slot_;         // entry -> state slot
  std::vector<char> decay_;               // entry -> weight decay on/off
  std::vector<std::size_t> state_param_;  // slot -> first entry using it
  std::vector<Index> offset_;             // slot -> offset into m_, v_
  std::vector<std::int64_t> state_step_;  // slot -> its own step count
  std::size_t cut_ = 0;                   // lane split of the entries (step_impl with lanes)
  Vec<T> m_, v_;                          // (sum of distinct parameter sizes)
  double lr_, beta1_, beta2_, eps_, wd_;
  std::int64_t steps_ = 0;
};

}  // namespace detail

/// torch.optim.Adam (1.13): L2 weight decay added to the gradient.
/// @tparam T float or double, the parameters' scalar type.
template <std::floating_point T>
class Adam : public detail::AdamBase<T> {
 public:
  /// Optimises `params` (repeated tensors share state, see the file comment).
  Adam(std::vector<ParamRef<T>> params, AdamConfig cfg = {}, const DecayFilter& decay = {})
      : detail::AdamBase<T>("Adam", std::move(params), cfg.lr, cfg.beta1, cfg.beta2, cfg.eps,
                            cfg.weight_decay, decay) {}
  /// Optimises every parameter `module.visit_params` lists, in that order.
  template <ParamModule Module>
  Adam(Module& module, AdamConfig cfg = {}, const DecayFilter& decay = {})
      : Adam(collect_params<T>(module), cfg, decay) {}

  /// One update of every parameter from its current gradient. Allocates nothing.
  void step() { this->step_impl(detail::AdamRule::L2); }
  /// The same update, half of the parameters on each of two lanes (`lanes.run(f0, f1)`, e.g.
  /// detail::TwoLane); results identical to step().
  template <class Lanes>
  void step(Lanes& lanes) {
    this->step_impl(detail::AdamRule::L2, lanes);
  }
};

/// AdamW with decoupled weight decay, torch (1.13) or transformers (4.12) flavour.
/// @tparam T float or double, the parameters' scalar type.
template <std::floating_point T>
class AdamW : public detail::AdamBase<T> {
 public:
  /// Optimises `params` (repeated tensors share state, see the file comment).
  AdamW(std::vector<ParamRef<T>> params, AdamWConfig cfg = {}, const DecayFilter& decay = {})
      : detail::AdamBase<T>("AdamW", std::move(params), cfg.lr, cfg.beta1, cfg.beta2, cfg.eps,
                            cfg.weight_decay, decay),
        variant_(cfg.variant) {
    if (variant_ != AdamWVariant::Torch && variant_ != AdamWVariant::HuggingFace)
      fail<InvalidArgument>("AdamW::AdamW", "variant", static_cast<int>(variant_),
                            "Torch or HuggingFace");
  }
  /// Optimises every parameter `module.visit_params` lists, in that order.
  template <ParamModule Module>
  AdamW(Module& module, AdamWConfig cfg = {}, const DecayFilter& decay = {})
      : AdamW(collect_params<T>(module), cfg, decay) {}

  /// One update of every parameter from its current gradient. Allocates nothing.
  void step() {
    this->step_impl(variant_ == AdamWVariant::Torch ? detail::AdamRule::DecoupledTorch
                                                    : detail::AdamRule::DecoupledHuggingFace);
  }
  /// The same update on two lanes (see Adam::step(lanes)).
  template <class Lanes>
  void step(Lanes& lanes) {
    this->step_impl(variant_ == AdamWVariant::Torch ? detail::AdamRule::DecoupledTorch
                                                    : detail::AdamRule::DecoupledHuggingFace,
                    lanes);
  }
  AdamWVariant variant() const { return variant_; }

 private:
  AdamWVariant variant_;
};

}  // namespace synthrl
