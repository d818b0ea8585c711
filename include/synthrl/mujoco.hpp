#pragma once
/// @file mujoco.hpp
/// Umbrella header of the MuJoCo component (link synthrl::mujoco): everything in
/// <synthrl/synthrl.hpp> plus the locomotion tasks (HalfCheetah, Hopper, Walker2d, Ant), which
/// `make_env` then also knows.

#include "synthrl/synthrl.hpp"

#include "synthrl/env/mujoco/locomotion.hpp"
#include "synthrl/env/registry.hpp"
