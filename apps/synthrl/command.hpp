#pragma once
// Sub-command registry of the `synthrl` program. A file cmd_<name>.cpp defines
//
//   static void setup(CLI::App& parent, synthrl::app::Context& ctx) { ... }
//   SYNTHRL_REGISTER_COMMAND(name, setup)
//
// and main.cpp adds every registered command in name order. Commands write one JSON object to
// stdout (ctx.emit), progress to stderr, and throw synthrl exceptions; main maps
// InvalidArgument/OutOfRange (bad input) to exit 2 and everything else to exit 1.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <iostream>
#include <map>
#include <string>

namespace synthrl::app {

struct Context {
  bool quiet = false;  ///< --quiet: no progress output on stderr
  /// Writes the machine-readable result of a command: one JSON object on stdout.
  void emit(const nlohmann::json& j) const { std::cout << j.dump() << std::endl; }
};

using Setup = std::function<void(CLI::App&, Context&)>;

inline std::map<std::string, Setup>& registry() {
  static std::map<std::string, Setup> r;
  return r;
}

struct Registrar {
  Registrar(const std::string& name, Setup s) { registry().emplace(name, std::move(s)); }
};

}  // namespace synthrl::app

#define SYNTHRL_REGISTER_COMMAND(name, fn) \
  static const ::synthrl::app::Registrar synthrl_registrar_##name(#name, fn);
