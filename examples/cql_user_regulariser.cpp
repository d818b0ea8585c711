// A conservative regulariser and a target rule of your own in CQL (algo/cql/policies.hpp):
//   `UniformOnlyCql` penalises logsumexp over the n uniform random actions only,
//     L = w mean_i [ log sum_{k<n} exp(Q(s_i, a_k) - log mu(a_k)) - Q(s_i, a_i) ],
//     mu = U[-1, 1]^d, instead of CQL(H)'s 3n actions (uniform, pi(s'), pi(s));
//   `PlainTarget` leaves the bootstrapped target unclamped (no Safe Q).
// Both are passed to CqlTrainer as objects; the built-in CQL(H) + Safe Q runs beside it on the
// same Pendulum dataset (the scripted expert with action noise sigma = 1) and seed.
//
//   example_cql_user_regulariser [--smoke] [--updates N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <synthrl/algo/cql/trainer.hpp>
#include <synthrl/collect/scripted_dataset.hpp>
#include <synthrl/env/registry.hpp>
#include <synthrl/eval/scores.hpp>

using namespace synthrl;

// Rows of in.q: [0, B) data, then blocks k = 0..3n-1 of B rows; blocks 0..n-1 are the uniform
// actions. dq's data rows hold the TD gradient (add to them); every OOD row must be written.
struct UniformOnlyCql {
  double weight = 5.0;
  template <class T>
  T operator()(const CqlRegInput<T>& in, Mat<T>& dq) const {
    const Index B = in.batch, n = in.blocks / 3;
    const Mat<T>& q = *in.q;
    const T scale = static_cast<T>(weight) / static_cast<T>(B);
    dq.middleRows(B, in.blocks * B).setZero();
    double total = 0;
    for (Index i = 0; i < B; ++i) {
      T zmax = -std::numeric_limits<T>::infinity();
      for (Index k = 0; k < n; ++k)
        zmax = std::max(zmax, q(B + k * B + i, 0) - (*in.log_density)(k * B + i));
      T sum = 0;
      for (Index k = 0; k < n; ++k) {
        const T e = std::exp(q(B + k * B + i, 0) - (*in.log_density)(k * B + i) - zmax);
        dq(B + k * B + i, 0) = e;
        sum += e;
      }
      for (Index k = 0; k < n; ++k) dq(B + k * B + i, 0) *= scale / sum;
      dq(i, 0) -= scale;
      total += static_cast<double>(zmax + std::log(sum) - q(i, 0));
    }
    return static_cast<T>(weight * total / static_cast<double>(B));
  }
};
static_assert(ConservativeRegulariser<UniformOnlyCql, float>);

struct Course {
  std::vector<double> scores;  // normalised, one per evaluation
  double cql = 0;              // the regulariser's value (both critics) at the last update
};

template <class Trainer>
Course train(Trainer& tr, AnyEnv& env, std::int64_t updates, std::int64_t every, Index episodes) {
  Course c;
  for (std::int64_t u = 1; u <= updates; ++u) {
    const CqlStats s = tr.step();
    c.cql = s.cql1 + s.cql2;
    if (u % every == 0)
      c.scores.push_back(normalized_score(tr.evaluate(env, episodes, u / every), "pendulum"));
  }
  return c;
}

int main(int argc, char** argv) {
  bool smoke = false;
  std::int64_t updates = 6000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--smoke")) {
      smoke = true;
    } else if (!std::strcmp(argv[i], "--updates") && i + 1 < argc) {
      updates = std::stoll(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: example_cql_user_regulariser [--smoke] [--updates N]\n");
      return 2;
    }
  }
  if (smoke) updates = 40;
  const std::int64_t every = smoke ? 20 : 1000;
  const Index episodes = smoke ? 1 : 5;

  const Dataset ds = scripted_expert_dataset("pendulum", smoke ? 4 : 50, 1000, 1.0);
  AnyEnv env = make_env("pendulum");
  CqlConfig cfg;
  cfg.obs_dim = env.obs_dim();
  cfg.act_dim = env.act_dim();
  const Index hidden = smoke ? 16 : 64;
  cfg.critic_hidden = cfg.actor_hidden = {hidden, hidden};
  cfg.batch = smoke ? 32 : 128;
  cfg.threads = 1;
  const CqlData<float> data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);

  CqlTrainer<float, UniformOnlyCql, PlainTarget> mine(cfg, data, UniformOnlyCql{5.0});
  CqlTrainer<float> builtin(cfg, data);  // CQL(H), Safe Q
  const Course a = train(mine, env, updates, every, episodes);
  const Course b = train(builtin, env, updates, every, episodes);
  std::printf("%-28s final %6.1f  best %6.1f  regulariser %8.3f\n", "uniform-only CQL, no Safe Q",
              final_score(a.scores), best_score(a.scores), a.cql);
  std::printf("%-28s final %6.1f  best %6.1f  regulariser %8.3f\n", "CQL(H), Safe Q",
              final_score(b.scores), best_score(b.scores), b.cql);
  return std::isfinite(final_score(a.scores)) && std::isfinite(final_score(b.scores)) ? 0 : 1;
}
