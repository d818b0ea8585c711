// `synthrl dataset info FILE` and `synthrl dataset convert IN OUT`: inspect and convert offline
// datasets between the D4RL and Minari layouts.
#include "command.hpp"
#include "synthrl/core/error.hpp"

#ifdef SYNTHRL_HAVE_HDF5
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "synthrl/data/format.hpp"
#include "synthrl/data/minari.hpp"
#include "synthrl/io/paths.hpp"
#endif

namespace {

#ifdef SYNTHRL_HAVE_HDF5
nlohmann::json stats(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  double sum = 0;
  for (double x : v) sum += x;
  const double mean = sum / static_cast<double>(v.size());
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  return {{"mean", mean},
          {"std", std::sqrt(var / static_cast<double>(v.size()))},
          {"min", *std::min_element(v.begin(), v.end())},
          {"max", *std::max_element(v.begin(), v.end())}};
}

/// Steps inside an episode whose stored next observation differs from the following observation.
synthrl::Index next_obs_mismatches(const synthrl::Dataset& d) {
  if (!d.has_next_observations()) return 0;
  synthrl::Index bad = 0;
  for (const auto& e : d.episodes())
    for (synthrl::Index t = e.start; t + 1 < e.end(); ++t)
      bad += d.next_observations().row(t) != d.observations().row(t + 1);
  return bad;
}

void info(const std::string& path, const synthrl::app::Context& ctx) {
  nlohmann::json j;
  j["file"] = path;
  const auto format = synthrl::detect_format(path);
  j["format"] = synthrl::format_name(format);
  nlohmann::json keys = nlohmann::json::array(), shapes = nlohmann::json::object(),
                 dtypes = nlohmann::json::object();
  for (const auto& m : synthrl::describe_members(path)) {
    keys.push_back(m.path);
    shapes[m.path] = m.shape;
    dtypes[m.path] = m.dtype;
  }
  j["keys"] = keys;
  j["shapes"] = shapes;
  j["dtypes"] = dtypes;
  try {
    const synthrl::Dataset d = synthrl::load_dataset(path);
    std::vector<double> lengths;
    synthrl::Index terminated = 0, timed_out = 0;
    for (const auto& e : d.episodes()) {
      lengths.push_back(static_cast<double>(e.length));
      terminated += e.terminal;
      timed_out += e.timeout && !e.terminal;
    }
    j["obs_dim"] = d.obs_dim();
    j["act_dim"] = d.act_dim();
    j["transitions"] = d.size();
    j["qlearning_transitions"] = d.qlearning_transitions().size();
    j["episodes"] = d.episodes().size();
    j["episodes_terminated"] = terminated;
    j["episodes_timed_out"] = timed_out;
    j["episodes_unterminated"] =
        static_cast<synthrl::Index>(d.episodes().size()) - terminated - timed_out;
    j["episode_lengths"] = stats(lengths);
    j["returns"] = stats(d.episode_returns());
    std::vector<double> r(d.rewards().data(), d.rewards().data() + d.size());
    j["rewards"] = stats(r);
    auto problems = d.problems();
    if (const auto bad = next_obs_mismatches(d); bad > 0)
      problems.push_back(
          std::to_string(bad) +
          " steps have next_observations differing from the next step's observations");
    j["problems"] = problems;
    j["valid"] = true;
    ctx.emit(j);
  } catch (const synthrl::DataError& e) {
    j["problems"] = {e.what()};
    j["valid"] = false;
    ctx.emit(j);
    throw;
  }
}

void convert(const std::string& in, const std::string& out, const std::string& to,
             const synthrl::app::Context& ctx) {
  const auto from = synthrl::detect_format(in);
  synthrl::DataFormat target =
      from == synthrl::DataFormat::D4rl ? synthrl::DataFormat::Minari : synthrl::DataFormat::D4rl;
  if (to == "d4rl") target = synthrl::DataFormat::D4rl;
  if (to == "minari") target = synthrl::DataFormat::Minari;
  const auto ext = std::filesystem::path(out).extension();
  if (target == synthrl::DataFormat::D4rl && ext != ".h5" && ext != ".hdf5")
    throw synthrl::InvalidArgument("dataset convert: OUT for the D4RL layout (got '" + out +
                                   "', expected a .h5 or .hdf5 file)");
  // Nothing may be written over the input (also through links): OUT and the files it holds.
  namespace fs = std::filesystem;
  std::vector<synthrl::NamedPath> outputs = {{"OUT", out}};
  const bool out_is_file = ext == ".h5" || ext == ".hdf5";
  if (target == synthrl::DataFormat::Minari) {
    const fs::path data = out_is_file ? fs::path(out).parent_path() : fs::path(out) / "data";
    if (!out_is_file) outputs.push_back({"OUT", data / "main_data.hdf5"});
    outputs.push_back({"OUT", data / "metadata.json"});
  }
  std::vector<synthrl::NamedPath> inputs = {{"IN", in}};
  if (from == synthrl::DataFormat::Minari) {
    const auto paths = synthrl::MinariPaths::resolve(in);
    inputs.push_back({"IN", paths.hdf5});
    inputs.push_back({"IN", paths.metadata_json});
  }
  synthrl::check_outputs_not_inputs("dataset convert", outputs, inputs);
  const synthrl::Dataset d = synthrl::load_dataset(in);
  auto problems = d.problems();
  if (target == synthrl::DataFormat::D4rl) {
    synthrl::write_d4rl(out, d);
  } else {
    for (auto& p : synthrl::write_minari(out, d)) problems.push_back(std::move(p));
  }
  ctx.emit({{"in", in},
            {"out", out},
            {"from", synthrl::format_name(from)},
            {"to", synthrl::format_name(target)},
            {"episodes", d.episodes().size()},
            {"transitions", d.size()},
            {"problems", problems}});
}
#endif

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  auto* cmd = parent.add_subcommand(
      "dataset", "Inspect and convert offline datasets (D4RL and Minari layouts)");
  cmd->require_subcommand(1);

  auto* info_cmd = cmd->add_subcommand(
      "info", "JSON summary: format, keys, shapes, dtypes, episodes, returns, problems");
  auto file = std::make_shared<std::string>();
  info_cmd->add_option("FILE", *file, "D4RL .hdf5 file, Minari dataset directory or main_data.hdf5")
      ->required()
      ->check(CLI::ExistingPath);

  auto* conv_cmd = cmd->add_subcommand("convert", "Convert D4RL <-> Minari layout (atomic writes)");
  auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>(),
       to = std::make_shared<std::string>();
  conv_cmd->add_option("IN", *in, "input dataset (either layout)")
      ->required()
      ->check(CLI::ExistingPath);
  conv_cmd->add_option("OUT", *out, "output: .hdf5 file (D4RL) or directory (Minari)")->required();
  conv_cmd->add_option("--to", *to, "target layout (default: the other one)")
      ->check(CLI::IsMember({"d4rl", "minari"}));

#ifdef SYNTHRL_HAVE_HDF5
  info_cmd->callback([file, &ctx] { info(*file, ctx); });
  conv_cmd->callback([in, out, to, &ctx] { convert(*in, *out, *to, ctx); });
#else
  auto unavailable = [] { throw synthrl::IoError("dataset: this synthrl was built without HDF5"); };
  info_cmd->callback(unavailable);
  conv_cmd->callback(unavailable);
  (void)ctx;
#endif
}

}  // namespace
SYNTHRL_REGISTER_COMMAND(dataset, setup)
