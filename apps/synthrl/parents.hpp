#pragma once
// The shared parent sub-commands `pretrain` and `train`: every algorithm file (cmd_cql.cpp,
// cmd_dt.cpp, ...) asks for the parent and adds its own child (`pretrain cql`, `train dt`).
#include <CLI/CLI.hpp>

#include <string>

namespace synthrl::app {

/// The existing sub-command `name` of `app`, or a new one requiring exactly one child.
inline CLI::App* parent_command(CLI::App& app, const std::string& name,
                                const std::string& description) {
  for (CLI::App* sub : app.get_subcommands([&](CLI::App* s) { return s->get_name() == name; }))
    return sub;
  CLI::App* p = app.add_subcommand(name, description);
  p->require_subcommand(1);
  return p;
}
inline CLI::App* pretrain_command(CLI::App& app) {
  return parent_command(app, "pretrain", "Pre-train a model on synthetic data");
}
inline CLI::App* train_command(CLI::App& app) {
  return parent_command(app, "train", "Train (fine-tune) an offline RL agent on a dataset");
}

}  // namespace synthrl::app
