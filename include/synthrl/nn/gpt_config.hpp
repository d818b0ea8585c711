#pragma once
/// @file nn/gpt_config.hpp
/// Runtime sizes and switches of the GPT-2-style transformer (HF `GPT2Config` names).

#include <limits>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/activations.hpp"

namespace synthrl {

/// GPT-2 hyper-parameters. Defaults are the paper's pre-training model (docs/reference.md
/// section 2.1).
struct GptConfig {
  Index n_embd = 128;                         ///< C
  Index n_head = 1;                           ///< H (C % H == 0)
  Index n_layer = 3;                          ///< number of blocks
  Index n_inner = 0;                          ///< MLP width; 0 means 4 * n_embd
  Activation activation = Activation::kRelu;  ///< kRelu or kGelu
  double attn_pdrop = 0.1;                    ///< dropout on attention probabilities
  double resid_pdrop = 0.1;                   ///< dropout on attention and MLP outputs
  double layer_norm_epsilon = 1e-5;
  double initializer_range = 0.02;  ///< GPT-2 init stddev

  /// (Saturates instead of overflowing for sizes validate refuses.)
  Index inner() const {
    if (n_inner > 0) return n_inner;
    return n_embd > std::numeric_limits<Index>::max() / 4 ? std::numeric_limits<Index>::max()
                                                          : 4 * n_embd;
  }
  Index head_dim() const { return n_embd / n_head; }

  /// Throws InvalidArgument on inconsistent values.
  void validate(const char* where) const {
    require(n_embd >= 1, where, "n_embd", n_embd, ">= 1");
    require(n_head >= 1, where, "n_head", n_head, ">= 1");
    require(n_embd % n_head == 0, where, "n_embd % n_head", n_embd % n_head, 0);
    require(n_layer >= 1, where, "n_layer", n_layer, ">= 1");
    require(n_inner >= 0, where, "n_inner", n_inner, ">= 0 (0 = 4 * n_embd)");
    require(activation == Activation::kRelu || activation == Activation::kGelu, where, "activation",
            static_cast<int>(activation), "relu or gelu");
    for (double p : {attn_pdrop, resid_pdrop})
      require(p >= 0.0 && p < 1.0, where, "dropout probability", p, "in [0, 1)");
    check_positive(where, "layer_norm_epsilon", layer_norm_epsilon);
    check_positive(where, "initializer_range", initializer_range);
    // Sizes whose weights could never be allocated (or whose products would overflow) are
    // refused here, before any allocation: at most 2^30 block parameters.
    const long double c = static_cast<long double>(n_embd);
    const long double per_block = 4.0L * c * c + 2.0L * c * static_cast<long double>(inner());
    require(per_block * static_cast<long double>(n_layer) <= kMaxParameters, where,
            "transformer parameters (n_layer x (4 n_embd^2 + 2 n_embd n_inner))",
            static_cast<double>(per_block * static_cast<long double>(n_layer)), "<= 2^30");
  }
  /// Largest parameter count of a model the library builds (4 GiB of float32 weights).
  static constexpr long double kMaxParameters = 1073741824.0L;
};

}  // namespace synthrl
