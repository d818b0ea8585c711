// Compiled by ctest, never run: CqlTrainer borrows its data, so handing it a temporary must not
// compile (cql.embed_temporary_rejected, with SYNTHRL_PASS_TEMPORARY), while the same code with
// the data in a variable must (cql.embed_variable_accepted).
#include "synthrl/algo/cql/trainer.hpp"

using namespace synthrl;

CqlData<float> load();

void train(const CqlConfig& cfg) {
#ifdef SYNTHRL_PASS_TEMPORARY
  CqlTrainer<float> cql(cfg, load());
#else
  const CqlData<float> data = load();
  CqlTrainer<float> cql(cfg, data);
#endif
  cql.step();
}
