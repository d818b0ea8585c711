#pragma once
/// @file run/lm_config.hpp
/// The sizes of a GPT LM in a `pretrain gpt` checkpoint, as int64 counters (io/checkpoint.hpp):
///   lm.vocab  lm.positions  lm.n_embd  lm.n_layer  lm.n_head  lm.n_inner
///   lm.activation (1 = GELU, 0 = ReLU)
/// `train dt --init` and run/load_run.hpp rebuild the LM from them before loading its weights.

#include <string>

#include "synthrl/core/error.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/nn/gpt_lm.hpp"

namespace synthrl {

/// The LM sizes stored in a pre-training checkpoint.
inline GptLmConfig read_lm_config(const CheckpointReader& r) {
  GptLmConfig c;
  for (const char* k : {"lm.vocab", "lm.positions", "lm.n_embd", "lm.n_layer", "lm.n_head",
                        "lm.n_inner", "lm.activation"})
    if (!r.has_counter(k))
      fail<DataError>(
          "read_lm_config",
          "'" + r.path() + "' is not a GPT pre-training checkpoint (no counter " + k + ")");
  c.vocab = r.counter("lm.vocab");
  c.positions = r.counter("lm.positions");
  c.gpt.n_embd = r.counter("lm.n_embd");
  c.gpt.n_layer = r.counter("lm.n_layer");
  c.gpt.n_head = r.counter("lm.n_head");
  c.gpt.n_inner = r.counter("lm.n_inner");
  c.gpt.activation = r.counter("lm.activation") == 1 ? Activation::kGelu : Activation::kRelu;
  return c;
}

/// Writes the LM sizes of `c` (what read_lm_config reads).
inline void write_lm_config(CheckpointWriter& w, const GptLmConfig& c) {
  w.set_counter("lm.vocab", c.vocab);
  w.set_counter("lm.positions", c.positions);
  w.set_counter("lm.n_embd", c.gpt.n_embd);
  w.set_counter("lm.n_layer", c.gpt.n_layer);
  w.set_counter("lm.n_head", c.gpt.n_head);
  w.set_counter("lm.n_inner", c.gpt.inner());
  w.set_counter("lm.activation", c.gpt.activation == Activation::kGelu ? 1 : 0);
}

}  // namespace synthrl
