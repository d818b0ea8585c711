#pragma once
/// @file nn/nn.hpp
/// All neural-network layers, losses and initialisers (Eigen only).

#include "synthrl/nn/activations.hpp"
#include "synthrl/nn/causal_self_attention.hpp"
#include "synthrl/nn/dropout.hpp"
#include "synthrl/nn/embedding.hpp"
#include "synthrl/nn/fused_mlp.hpp"
#include "synthrl/nn/gpt.hpp"
#include "synthrl/nn/gpt_block.hpp"
#include "synthrl/nn/gpt_config.hpp"
#include "synthrl/nn/init.hpp"
#include "synthrl/nn/layer_norm.hpp"
#include "synthrl/nn/linear.hpp"
#include "synthrl/nn/losses.hpp"
#include "synthrl/nn/mlp.hpp"
#include "synthrl/nn/params.hpp"
#include "synthrl/nn/tanh_gaussian.hpp"
