// `synthrl version`: build information as JSON (which optional components are compiled in).
#include "command.hpp"
#include "synthrl/core/version.hpp"

namespace {
void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  auto* cmd = parent.add_subcommand("version", "Print version and compiled-in components as JSON");
  cmd->callback([&ctx] {
    nlohmann::json j;
    j["version"] = synthrl::kVersion;
#ifdef SYNTHRL_HAVE_HDF5
    j["hdf5"] = true;
#else
    j["hdf5"] = false;
#endif
#ifdef SYNTHRL_HAVE_MUJOCO
    j["mujoco"] = true;
#else
    j["mujoco"] = false;
#endif
    ctx.emit(j);
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(version, setup)
