#pragma once
/// @file hdf5.hpp
/// Umbrella header of the HDF5 component (link synthrl::hdf5): everything in <synthrl/synthrl.hpp>
/// plus D4RL and Minari files, synthetic data in HDF5, checkpoints, run directories and the
/// run loops of the `synthrl` program (resume, evaluations, progress.csv, summary.json).

#include "synthrl/synthrl.hpp"

#include "synthrl/data/d4rl.hpp"
#include "synthrl/data/minari.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/run/cql.hpp"
#include "synthrl/run/dt.hpp"
#include "synthrl/run/load_run.hpp"
#include "synthrl/run/pretrain_cql.hpp"
#include "synthrl/run/pretrain_gpt.hpp"
#include "synthrl/synthetic/hdf5_io.hpp"
