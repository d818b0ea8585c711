#pragma once
/// @file algo/dt/transfer.hpp
/// Moving a pre-trained GPT LM into a Decision Transformer (docs/reference.md section 2.2):
///   kept:      every transformer block and ln_f (names h.<i>.*, ln_f.* -> transformer.*),
///              wpe (P, C) -> the DT's timestep table embed_timestep (indexed by env timestep);
///   dropped:   wte (V, C) and the LM head tied to it;
///   new:       embed_return / embed_state / embed_action / embed_ln (PyTorch default init, as
///              constructed) and the head.
/// Shapes must agree exactly; a mismatch names the tensor and both shapes.

#include <concepts>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>

#include "synthrl/algo/dt/model.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/gpt_lm.hpp"

namespace synthrl {

/// The DT model config that receives a given LM: same transformer sizes, timestep table = wpe.
inline DtModelConfig dt_config_from_lm(const GptLmConfig& lm, Index state_dim, Index act_dim) {
  DtModelConfig c;
  c.state_dim = state_dim;
  c.act_dim = act_dim;
  c.max_timestep = lm.positions;
  c.gpt = lm.gpt;
  c.gpt.attn_pdrop = 0.1;  // the reference sets these when loading the checkpoint
  c.gpt.resid_pdrop = 0.2;
  c.embd_pdrop = lm.embd_pdrop;
  return c;
}

/// Copies the LM's blocks, ln_f and wpe into `dt` (see file header). Throws InvalidArgument
/// when a tensor is missing or has another shape.
template <std::floating_point T, class Dt>
void transfer_lm_to_dt(GptLm<T>& lm, Dt& dt) {
  constexpr const char* kWhere = "transfer_lm_to_dt";
  std::map<std::string, const Mat<T>*> mats;
  std::map<std::string, const RowVec<T>*> rows;
  lm.stack().visit_params([&](std::string_view name, auto& value, auto&) {
    using V = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<V, Mat<T>>)
      mats[std::string(name)] = &value;
    else
      rows[std::string(name)] = &value;
  });
  std::size_t copied = 0;
  dt.transformer().visit_params([&](std::string_view name, auto& value, auto&) {
    using V = std::decay_t<decltype(value)>;
    const std::string key(name);
    const V* src = nullptr;
    if constexpr (std::is_same_v<V, Mat<T>>) {
      auto it = mats.find(key);
      if (it != mats.end()) src = it->second;
    } else {
      auto it = rows.find(key);
      if (it != rows.end()) src = it->second;
    }
    if (!src) fail<InvalidArgument>(kWhere, "pre-trained model has no tensor '" + key + "'");
    if (src->rows() != value.rows() || src->cols() != value.cols())
      fail<InvalidArgument>(kWhere, "shape of '" + key + "'", shape_str(src->rows(), src->cols()),
                            shape_str(value.rows(), value.cols()));
    value = *src;
    ++copied;
  });
  if (copied != mats.size() + rows.size())
    fail<InvalidArgument>(kWhere, "transformer tensors copied", copied, mats.size() + rows.size());
  Mat<T>& table = dt.tokens().timestep().weight();
  const Mat<T>& wpe = lm.wpe().weight();
  if (table.rows() != wpe.rows() || table.cols() != wpe.cols())
    fail<InvalidArgument>(kWhere, "shape of wpe -> embed_timestep",
                          shape_str(wpe.rows(), wpe.cols()), shape_str(table.rows(), table.cols()));
  table = wpe;
}

}  // namespace synthrl
