// synthrl: synthetic pre-training for offline RL, from the command line.
// Exit status: 0 success, 2 bad usage or invalid input, 1 runtime failure.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include "command.hpp"
#include "numeric_flags.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/version.hpp"

namespace {
// An error message as one line of sane length: control characters (a newline in a damaged
// file's text, say) are escaped, and more than 1000 bytes are cut.
std::string one_line(const char* what) {
  std::string out;
  const char* p = what;
  for (; *p && out.size() < 1000; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c == '\n')
      out += "\\n";
    else if (c == '\t')
      out += "\\t";
    else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (*p) out += "...";
  return out;
}

// " (the largest size given: --batch 4294967296)" for the integer flag given with the largest
// value, or "" when none was given: what an allocation failure most likely comes from.
std::string largest_size_flag(CLI::App& app) {
  std::string name;
  long double largest = 0;
  auto visit = [&](auto&& self, CLI::App& a) -> void {
    for (const CLI::Option* opt : a.get_options()) {
      const std::string full = opt->get_type_name();  // e.g. "INT:POSITIVE"
      const std::string type = full.substr(0, full.find(':'));
      if ((type != "INT" && type != "UINT") || opt->count() == 0 ||
          opt->get_name().find("seed") != std::string::npos)
        continue;
      for (const auto& text : opt->results()) {
        const long double v = std::strtold(text.c_str(), nullptr);
        if (v > largest) largest = v, name = opt->get_name() + " " + text;
      }
    }
    for (CLI::App* sub : a.get_subcommands([](CLI::App*) { return true; })) self(self, *sub);
  };
  visit(visit, app);
  return name.empty() ? "" : " (the largest size given: " + name + ")";
}
}  // namespace

int main(int argc, char** argv) {
  synthrl::app::Context ctx;
  CLI::App app{"synthrl: synthetic pre-training for offline reinforcement learning", "synthrl"};
  app.set_version_flag("--version", std::string("synthrl ") + synthrl::kVersion);
  app.add_flag("--quiet", ctx.quiet,
               "No progress output on stderr (before or after the sub-command)");
  app.require_subcommand(0, 1);
  app.fallthrough();  // sub-commands (created below) pass --quiet and --version up to here
  for (auto& [name, setup] : synthrl::app::registry()) setup(app, ctx);
  synthrl::app::check_numeric_flags(app);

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
    std::cerr << "synthrl: " << one_line(e.what()) << " (see --help)\n";
    return 2;
  } catch (const synthrl::InvalidArgument& e) {
    std::cerr << "synthrl: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const synthrl::OutOfRange& e) {
    std::cerr << "synthrl: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "synthrl: error: out of memory" << largest_size_flag(app) << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "synthrl: error: " << one_line(e.what()) << "\n";
    return 1;
  }
  // A result that could not be written (a full disk or a closed pipe on stdout) is a failure.
  if (std::fflush(stdout) != 0 || !std::cout.good()) {
    std::cerr << "synthrl: error: cannot write the result to stdout\n";
    return 1;
  }
  return 0;
}
