#pragma once
/// @file synthrl.hpp
/// Umbrella header: everything in synthrl that needs only Eigen (link synthrl::synthrl):
/// RNGs, synthetic generators and their loss floors, layers and models, optimisers, the DT and
/// CQL trainers with both pre-training objectives, classic-control environments, in-memory
/// datasets (D4RL-like collection included), normalised scores and statistics.
/// The optional parts have their own umbrella headers:
///   <synthrl/hdf5.hpp>    D4RL / Minari files, checkpoints, run directories (synthrl::hdf5)
///   <synthrl/mujoco.hpp>  the MuJoCo locomotion tasks (synthrl::mujoco)

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/nd_array.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/seed_sequence.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/core/version.hpp"

#include "synthrl/synthetic/concepts.hpp"
#include "synthrl/synthetic/csv_io.hpp"
#include "synthrl/synthetic/forward_dynamics_floor.hpp"
#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/next_token_floor.hpp"
#include "synthrl/synthetic/sampling.hpp"
#include "synthrl/synthetic/token_tasks.hpp"
#include "synthrl/synthetic/transitions.hpp"

#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/nn/nn.hpp"
#include "synthrl/optim/adam.hpp"
#include "synthrl/optim/clip.hpp"
#include "synthrl/optim/schedule.hpp"

#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/algo/dt/evaluate.hpp"
#include "synthrl/algo/dt/model.hpp"
#include "synthrl/algo/dt/trainer.hpp"
#include "synthrl/algo/dt/trajectories.hpp"
#include "synthrl/algo/dt/transfer.hpp"
#include "synthrl/algo/pretrain/forward_dynamics.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"

#include "synthrl/collect/collect.hpp"
#include "synthrl/collect/scripted_dataset.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/env/rollout.hpp"

#include "synthrl/eval/scores.hpp"
#include "synthrl/eval/similarity.hpp"
