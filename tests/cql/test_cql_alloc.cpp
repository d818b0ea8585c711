// After warm-up, a full CQL update allocates nothing, on one lane or two, also when the critic
// rows do not fill whole 256-row blocks (operator new counted, Eigen's allocator forbidden; see
// tests/nn/alloc_counter.hpp).
#include "../nn/alloc_counter.hpp"

#include <catch2/catch.hpp>

#include "synthrl/algo/cql/learner.hpp"

using namespace synthrl;

TEST_CASE("No allocation: CqlLearner::update after warm-up", "[cql][alloc]") {
  for (const int threads : {1, 2}) {
    CAPTURE(threads);
    CqlConfig cfg;
    cfg.obs_dim = 5;
    cfg.act_dim = 2;
    cfg.critic_hidden = cfg.actor_hidden = {48, 40};
    cfg.batch = 100;  // 11 x 100 critic rows: four full blocks and a partial one
    cfg.threads = threads;
    Rng rng(4);
    CqlLearner<float> L(cfg, rng);
    CqlBatch<float> b;
    b.resize(cfg.batch, cfg.obs_dim, cfg.act_dim);
    rng.fill_normal(b.obs, 0.0, 1.0);
    rng.fill_normal(b.next_obs, 0.0, 1.0);
    rng.fill_uniform(b.act, -0.9, 0.9);
    b.rew.setConstant(0.5f);
    b.done.setZero();
    CqlNoise<float> nz;
    nz.resize(cfg.batch, cfg.act_dim, cfg.cql_n_actions);
    nz.draw(rng);
    L.update(b, nz);  // warm-up: buffers take their shapes
    L.update(b, nz);
    const Counted c = counted([&] { L.update(b, nz); });
    CHECK(c.news == 0);
    CHECK(c.eigen == 0);
  }
}
