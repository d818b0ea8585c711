// Running gnuplot (Debian's gnuplot-nox) on a script and publishing the image atomically.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "synthrl/core/check.hpp"

namespace synthrl::app {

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

/// Writes `script` to `script_path`, runs gnuplot on it and renames the temporary image to `out`.
/// Throws IoError (and leaves no image) when gnuplot fails or writes nothing.
inline void run_gnuplot(const std::string& script, const std::filesystem::path& script_path,
                        const std::filesystem::path& out, const char* who) {
  namespace fs = std::filesystem;
  const fs::path tmp = gnuplot_temp_output(out);
  std::ofstream(script_path) << script;
  const std::string cmdline = "gnuplot '" + script_path.string() + "' 2>&1";
  if (std::system(cmdline.c_str()) != 0 || !fs::exists(tmp)) {
    fs::remove(tmp);
    fail<IoError>(who, "gnuplot failed (is gnuplot installed?) on " + script_path.string());
  }
  fs::rename(tmp, out);
}

}  // namespace synthrl::app
