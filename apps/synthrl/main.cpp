// synthrl: synthetic pre-training for offline RL, from the command line.
// Exit status: 0 success, 2 bad usage or invalid input, 1 runtime failure.
#include <exception>
#include <iostream>

#include "command.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/version.hpp"

int main(int argc, char** argv) {
  synthrl::app::Context ctx;
  CLI::App app{"synthrl: synthetic pre-training for offline reinforcement learning", "synthrl"};
  app.set_version_flag("--version", std::string("synthrl ") + synthrl::kVersion);
  app.add_flag("--quiet", ctx.quiet, "No progress output on stderr (before or after the sub-command)");
  app.require_subcommand(0, 1);
  app.fallthrough();  // sub-commands (created below) pass --quiet and --version up to here
  for (auto& [name, setup] : synthrl::app::registry()) setup(app, ctx);

  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      std::cerr << "synthrl: a sub-command is required (see --help)\n";
      return 2;
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One clear line naming the flag and what was expected.
    std::cerr << "synthrl: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const synthrl::InvalidArgument& e) {
    std::cerr << "synthrl: " << e.what() << "\n";
    return 2;
  } catch (const synthrl::OutOfRange& e) {
    std::cerr << "synthrl: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "synthrl: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
