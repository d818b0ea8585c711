// Running gnuplot (Debian's gnuplot-nox) on a script and publishing the image atomically.
// No shell is involved: gnuplot is started with an argument vector, and every label or path
// that goes into a script is a single-quoted gnuplot string (gnuplot_quote), where gnuplot
// expands neither backquotes nor @macros.
#pragma once
#include <fcntl.h>
#include <spawn.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "process.hpp"
#include "synthrl/core/check.hpp"
#include "synthrl/io/atomic_file.hpp"

namespace synthrl::app {

/// `s` as a gnuplot single-quoted string: a quote is written '', and control characters
/// (newlines above all, which would end the command) become spaces.
inline std::string gnuplot_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\'')
      q += "''";
    else if (u < 0x20 || u == 0x7f)
      q += ' ';
    else
      q += c;
  }
  return q + "'";
}

/// The gnuplot terminal line for an image path: pngcairo for .png, svg for .svg.
/// `width` x `height` in pixels. Throws InvalidArgument for any other extension.
inline std::string gnuplot_terminal(const std::filesystem::path& out, int width, int height,
                                    const char* who) {
  const std::string ext = out.extension().string();
  if (ext != ".png" && ext != ".svg")
    fail<InvalidArgument>(who, "--out extension", ext, ".png or .svg");
  return "set terminal " + std::string(ext == ".png" ? "pngcairo" : "svg") + " size " +
         std::to_string(width) + "," + std::to_string(height) +
         (ext == ".png" ? " enhanced font 'Sans,10'" : "") + "\n";
}

/// The temporary image a script must write (`set output`) before `run_gnuplot` renames it to `out`.
inline std::filesystem::path gnuplot_temp_output(const std::filesystem::path& out) {
  const auto dir = out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path();
  return dir / (out.stem().string() + ".tmp" + out.extension().string());
}

/// Runs `gnuplot script_path` (found on PATH; stdin /dev/null, its output on our stderr) and
/// returns its exit status (127 when it cannot be started).
inline int gnuplot_exit_status(const std::filesystem::path& script_path) {
  const std::string exe = "gnuplot", script = script_path.string();
  std::vector<char*> argv = {const_cast<char*>(exe.c_str()), const_cast<char*>(script.c_str()),
                             nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, STDERR_FILENO, STDOUT_FILENO);  // keep our stdout JSON
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc != 0 ? 127 : wait_exit(pid);
}

/// Writes `script` to `script_path`, runs gnuplot on it and renames the temporary image to `out`.
/// Throws IoError (and leaves no image) when the script cannot be written, or gnuplot fails or
/// writes nothing.
inline void run_gnuplot(const std::string& script, const std::filesystem::path& script_path,
                        const std::filesystem::path& out, const char* who) {
  namespace fs = std::filesystem;
  const fs::path tmp = gnuplot_temp_output(out);
  write_file_atomic(script_path.string(), script);
  const int status = gnuplot_exit_status(script_path);
  std::error_code ec;
  if (status != 0 || !fs::is_regular_file(tmp, ec) || fs::file_size(tmp, ec) == 0) {
    fs::remove(tmp, ec);
    if (status == 127)
      fail<IoError>(who, "cannot run gnuplot (is gnuplot installed?) on " + script_path.string());
    fail<IoError>(
        who, "gnuplot failed (exit " + std::to_string(status) + ") on " + script_path.string());
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    fs::remove(tmp);
    fail<IoError>(
        who, "cannot rename " + tmp.string() + " to " + out.string() + " (" + ec.message() + ")");
  }
}

}  // namespace synthrl::app
