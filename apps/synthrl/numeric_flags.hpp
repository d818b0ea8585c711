#pragma once
// One rule for every numeric flag of every sub-command (docs/cli.md "Conventions"), checked on
// the text before CLI11 converts it: integers are decimal digits (a '-' only for signed flags),
// within the 64-bit range (no wrap-around: a seed is 0 to 18446744073709551615); numbers are
// never empty and never NaN. CLI11 itself would accept '-1' for unsigned flags (wrapping it),
// saturate out-of-range values and read a leading 0 as octal.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace synthrl::app {

/// "" when `text` is a valid value for a flag of CLI11 type `type` (INT, UINT, FLOAT), else
/// what was expected.
inline std::string numeric_flag_problem(const std::string& type, const std::string& text) {
  if (type == "INT" || type == "UINT") {
    const bool sign = !text.empty() && (text[0] == '-' || text[0] == '+');
    const std::string digits = sign ? text.substr(1) : text;
    const bool decimal = !digits.empty() &&
                         digits.find_first_not_of("0123456789") == std::string::npos &&
                         (digits.size() == 1 || digits[0] != '0');
    if (!decimal || (type == "UINT" && text[0] == '-'))
      return type == "UINT" ? "a whole number >= 0" : "a whole number";
    errno = 0;
    if (type == "UINT")
      (void)std::strtoull(text.c_str(), nullptr, 10);
    else
      (void)std::strtoll(text.c_str(), nullptr, 10);
    if (errno == ERANGE)
      return type == "UINT" ? "a whole number in [0, 18446744073709551615]"
                            : "a whole number in [-9223372036854775808, 9223372036854775807]";
    return "";
  }
  if (type == "FLOAT") {
    char* end = nullptr;
    const double v = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || std::isnan(v)) return "a number";
  }
  return "";
}

/// Adds the numeric_flag_problem check to every INT, UINT and FLOAT option of `app` and of its
/// sub-commands, recursively. A bad value is a usage error naming the flag (exit 2).
inline void check_numeric_flags(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    const std::string full = opt->get_type_name();  // e.g. "INT:POSITIVE"
    const std::string type = full.substr(0, full.find(':'));
    if (type != "INT" && type != "UINT" && type != "FLOAT") continue;
    opt->check(CLI::Validator(
        [type](std::string& text) {
          const std::string want = numeric_flag_problem(type, text);
          return want.empty() ? want : "got '" + text + "', expected " + want;
        },
        "", "numeric"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    check_numeric_flags(*sub);
}

}  // namespace synthrl::app
