#pragma once
/// @file synthrl.hpp
/// Umbrella header: the dependency-free part of synthrl (Eigen only).
/// HDF5 and MuJoCo parts are included separately (synthrl/data/*, synthrl/env/mujoco/*).

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/core/pcg64.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/mt19937.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/core/seed_sequence.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/synthetic/concepts.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/token_tasks.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/transitions.hpp"
#include "synthrl/synthetic/csv_io.hpp"
