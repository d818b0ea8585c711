// Learning check with a known answer: next-token pre-training on a low-entropy Markov chain
// reaches a cross-entropy close to the chain's exact entropy rate
//   H = sum_x pi(x) H(P[x, .]),   pi = stationary distribution of P (power iteration).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/token_tasks.hpp"

using namespace synthrl;

TEST_CASE("NextTokenTrainer: a small GPT learns a V=10, tau=0.1 chain to within 5% of its entropy rate",
          "[dt][learning]") {
  MarkovChainConfig mc;
  mc.states = 10;
  mc.temperature = 0.1;
  mc.length = 32;
  mc.batch = 32;
  mc.streams = 8;
  MarkovChain<> chain(mc);
  const Index V = mc.states;
  // Exact entropy rate from the transition matrix.
  Mat<double> P(V, V);
  for (Index x = 0; x < V; ++x) {
    const std::int32_t ctx[1] = {static_cast<std::int32_t>(x)};
    chain.transition_row(ctx, P.row(x).data());
  }
  RowVec<double> pi = RowVec<double>::Constant(V, 1.0 / static_cast<double>(V));
  for (int it = 0; it < 10000; ++it) pi = pi * P;
  CHECK((pi * P - pi).cwiseAbs().maxCoeff() < 1e-12);
  double H = 0;
  for (Index x = 0; x < V; ++x)
    for (Index y = 0; y < V; ++y)
      if (P(x, y) > 0) H -= pi(x) * P(x, y) * std::log(P(x, y));
  INFO("entropy rate " << H << " nats (log V = " << std::log(static_cast<double>(V)) << ")");
  REQUIRE(H > 0.1);
  REQUIRE(H < 0.8 * std::log(static_cast<double>(V)));

  GptLmConfig lc;
  lc.vocab = V;
  lc.positions = mc.length;
  lc.gpt.n_embd = 32;
  lc.gpt.n_layer = 1;
  lc.gpt.n_head = 2;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  Rng rng(5);
  GptLm<float> lm(lc, rng);
  NextTokenConfig nc;
  nc.lr = 3e-3;
  AdamW<float> opt = make_pretrain_optimizer(lm, nc);
  const std::int64_t updates = 300;
  NextTokenTrainer<float> trainer(lm, opt, nc, LrSchedule::linear_warmup_decay(30, updates));
  StreamBatches<MarkovChain<>> train(chain, 16, mc.length);
  double first = 0;
  for (std::int64_t k = 0; k < updates; ++k) {
    const double l = trainer.step(train);
    if (k == 0) first = l;
  }
  // Held-out sequences far from the training stream.
  MarkovChain<> held(mc);
  held.seek(100000);
  StreamBatches<MarkovChain<>> test(held, 32, mc.length);
  const double ce = trainer.evaluate(test, 4);
  INFO("first loss " << first << ", held-out cross-entropy " << ce);
  CHECK(first > 1.5 * H);
  CHECK(ce < 1.05 * H);
  CHECK(ce > 0.9 * H);  // cannot beat the entropy rate by more than sampling noise
}

TEST_CASE("NextTokenTrainer: a streamed Mapping task trains on its targets and learns the map", "[dt][learning]") {
  MarkovChainConfig mc;
  mc.states = 10;
  mc.length = 16;
  mc.batch = 16;
  mc.streams = 8;
  MappingTask<MarkovChain<>> task(MarkovChain<>(mc), 16, 3);
  StreamBatches<MappingTask<MarkovChain<>>> src(task, 8, mc.length);
  REQUIRE(src.has_targets());
  GptLmConfig lc;
  lc.vocab = 16;  // targets live in the larger target vocabulary
  lc.positions = mc.length;
  lc.gpt.n_embd = 32;
  lc.gpt.n_layer = 1;
  lc.gpt.attn_pdrop = lc.gpt.resid_pdrop = lc.embd_pdrop = 0.0;
  Rng rng(8);
  GptLm<float> lm(lc, rng);
  NextTokenConfig nc;
  nc.lr = 3e-3;
  AdamW<float> opt = make_pretrain_optimizer(lm, nc);
  NextTokenTrainer<float> trainer(lm, opt, nc, LrSchedule::constant());
  const double first = trainer.step(src);
  for (int k = 0; k < 150; ++k) trainer.step(src);
  const double ce = trainer.evaluate(src, 2);
  INFO("first " << first << " after " << ce);
  CHECK(first > 2.0);  // about log 16 at initialisation
  CHECK(ce < 0.05);    // the map is deterministic: cross-entropy goes to 0
}
