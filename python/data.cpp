// Offline datasets (data/dataset.hpp) with D4RL and Minari files, dataset collection and the
// D4RL normalised scores. Dataset arrays are read-only views of the C++ storage.
#include <optional>

#include "common.hpp"
#include "synthrl/collect/collect.hpp"
#include "synthrl/data/dataset.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/eval/scores.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/data/d4rl.hpp"
#include "synthrl/data/format.hpp"
#include "synthrl/data/minari.hpp"
#endif

namespace synthrl::python {
namespace {

/// A numpy view of a kept file member (numbers), or its text (strings).
py::object extra_value(const NdArray& a, py::handle owner) {
  if (a.dtype == DType::String) return py::str(a.text);
  std::vector<py::ssize_t> shape(a.shape.begin(), a.shape.end());
  const py::dtype dt(dtype_name(a.dtype));
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t step = static_cast<py::ssize_t>(dtype_size(a.dtype));
  for (std::size_t i = shape.size(); i-- > 0;) {
    strides[i] = step;
    step *= shape[i];
  }
  py::array out(dt, shape, strides, a.bytes.data(), owner);
  out.attr("flags").attr("writeable") = false;
  return out;
}

Dataset dataset_from_arrays(
    const Floats& obs, const Floats& act, const Floats& rew,
    const py::array_t<std::uint8_t, py::array::forcecast>& term,
    const std::optional<py::array_t<std::uint8_t, py::array::forcecast>>& tout,
    const std::optional<Floats>& next_obs, Index max_episode_steps) {
  DatasetArrays a;
  a.observations = matrix_of(obs, "Dataset", "observations");
  if (act.ndim() == 1)
    a.actions = ConstMatMap<float>(act.data(), act.shape(0), 1);
  else
    a.actions = matrix_of(act, "Dataset", "actions");
  a.rewards = Eigen::Map<const Vec<float>>(rew.data(), rew.size());
  a.terminals.assign(term.data(), term.data() + term.size());
  if (tout) a.timeouts.assign(tout->data(), tout->data() + tout->size());
  if (next_obs) a.next_observations = matrix_of(*next_obs, "Dataset", "next_observations");
  a.max_episode_steps = max_episode_steps;
  return Dataset(std::move(a));
}

void bind_dataset(py::module_& m) {
  py::class_<Episode>(m, "Episode", "Steps [start, start + length) of one episode.")
      .def_readonly("start", &Episode::start, "first step")
      .def_readonly("length", &Episode::length, "steps")
      .def_readonly("terminal", &Episode::terminal, "ended by terminals[end-1]")
      .def_readonly("timeout", &Episode::timeout, "ended by timeouts[end-1]")
      .def_readonly("ret", &Episode::ret, "undiscounted return")
      .def("__repr__", [](const Episode& e) {
        return "Episode(start=" + std::to_string(e.start) + ", length=" + std::to_string(e.length) +
               ", terminal=" + (e.terminal ? "True" : "False") +
               ", timeout=" + (e.timeout ? "True" : "False") + ", ret=" + std::to_string(e.ret) +
               ")";
      });

  auto matrix_view = [](auto select) {
    return [select](py::object self) {
      const auto& mat = select(self.cast<const Dataset&>());
      return view(mat.data(), {mat.rows(), mat.cols()}, self);
    };
  };
  py::class_<Dataset>(
      m, "Dataset",
      "An offline RL dataset in the D4RL flat layout (float32, contiguous) with its "
      "episodes (data/dataset.hpp). Array properties are read-only views.")
      .def(py::init(&dataset_from_arrays), py::arg("observations"), py::arg("actions"),
           py::arg("rewards"), py::arg("terminals"), py::arg("timeouts") = py::none(),
           py::arg("next_observations") = py::none(), py::arg("max_episode_steps") = 0,
           "Validates and copies the arrays once into the Dataset's float32 storage.")
      .def_property_readonly("size", &Dataset::size, "Number of steps N.")
      .def("__len__", &Dataset::size, "Number of steps N.")
      .def_property_readonly("obs_dim", &Dataset::obs_dim, "Observation dimension.")
      .def_property_readonly("act_dim", &Dataset::act_dim, "Action dimension.")
      .def_property_readonly("observations", matrix_view([](const Dataset& d) -> const Mat<float>& {
                               return d.observations();
                             }),
                             "(N, obs_dim) float32 view.")
      .def_property_readonly(
          "actions", matrix_view([](const Dataset& d) -> const Mat<float>& { return d.actions(); }),
          "(N, act_dim) float32 view.")
      .def_property_readonly(
          "next_observations",
          [](py::object self) -> py::object {
            const auto& d = self.cast<const Dataset&>();
            if (!d.has_next_observations()) return py::none();
            const auto& x = d.next_observations();
            return view(x.data(), {x.rows(), x.cols()}, self);
          },
          "(N, obs_dim) float32 view, or None when the source had none.")
      .def_property_readonly(
          "rewards",
          [](py::object self) {
            const auto& r = self.cast<const Dataset&>().rewards();
            return view(r.data(), {r.size()}, self);
          },
          "(N,) float32 view.")
      .def_property_readonly(
          "terminals",
          [](py::object self) {
            const auto& t = self.cast<const Dataset&>().terminals();
            return bool_view(t.data(), static_cast<py::ssize_t>(t.size()), self);
          },
          "(N,) bool view.")
      .def_property_readonly(
          "timeouts",
          [](py::object self) {
            const auto& t = self.cast<const Dataset&>().timeouts();
            return bool_view(t.data(), static_cast<py::ssize_t>(t.size()), self);
          },
          "(N,) bool view (synthesized or all False when the source had no timeouts).")
      .def_property_readonly("has_timeouts", &Dataset::has_timeouts, "The source had timeouts.")
      .def_property_readonly(
          "extras",
          [](py::object self) {
            py::dict out;
            for (const auto& [key, arr] : self.cast<const Dataset&>().extras())
              out[py::str(key)] = extra_value(arr, self);
            return out;
          },
          "Every other file member (infos/*, metadata/*): read-only views, or str.")
      .def_property_readonly("episodes", &Dataset::episodes,
                             "Every episode in file order (a list of Episode).")
      .def(
          "episode_returns", [](const Dataset& d) { return own(d.episode_returns()); },
          "Undiscounted return of every episode, float64.")
      .def(
          "episode_lengths",
          [](const Dataset& d) {
            const auto v = d.episode_lengths();
            return own(std::vector<std::int64_t>(v.begin(), v.end()));
          },
          "Length of every episode, int64.")
      .def_property_readonly("complete_steps", &Dataset::complete_steps,
                             "Steps inside complete episodes (drops an unterminated tail).")
      .def(
          "returns_to_go",
          [](const Dataset& d, double gamma) { return own(d.returns_to_go(gamma)); },
          py::arg("gamma") = 1.0, "Per-step return-to-go inside each episode, (N,) float32.")
      .def(
          "obs_stats",
          [](const Dataset& d, float eps, bool complete_only) {
            const ObsStats s = d.obs_stats(eps, complete_only);
            return py::make_tuple(own(s.mean), own(s.std));
          },
          py::arg("eps") = 1e-6f, py::arg("complete_only") = false,
          "(mean, std + eps) per observation column, numpy float32 semantics.")
      .def(
          "qlearning_indices",
          [](const Dataset& d, bool terminate_on_end) {
            const Transitions tr = d.qlearning_transitions(terminate_on_end);
            const auto& rows = tr.rows();
            return own(std::vector<std::int64_t>(rows.begin(), rows.end()));
          },
          py::arg("terminate_on_end") = false,
          "Row i of every d4rl.qlearning_dataset transition (observation i, next observation i + "
          "1).")
      .def(
          "qlearning_dataset",
          [](const Dataset& d, bool terminate_on_end) {
            const Transitions tr = d.qlearning_transitions(terminate_on_end);
            const Index M = tr.size();
            Mat<float> obs(M, d.obs_dim()), next(M, d.obs_dim()), act(M, d.act_dim());
            std::vector<float> rew(static_cast<std::size_t>(M));
            std::vector<std::uint8_t> done(rew.size());
            for (Index k = 0; k < M; ++k) {
              obs.row(k) = tr.observation(k);
              next.row(k) = tr.next_observation(k);
              act.row(k) = tr.action(k);
              rew[static_cast<std::size_t>(k)] = tr.reward(k);
              done[static_cast<std::size_t>(k)] = tr.done(k) ? 1 : 0;
            }
            py::dict out;
            out["observations"] = own(std::move(obs));
            out["actions"] = own(std::move(act));
            out["next_observations"] = own(std::move(next));
            out["rewards"] = own(std::move(rew));
            out["terminals"] = own(std::move(done)).attr("astype")("bool");
            return out;
          },
          py::arg("terminate_on_end") = false,
          "d4rl.qlearning_dataset(env, terminate_on_end) as a dict of new arrays.")
      .def(
          "fraction",
          [](const Dataset& d, double x, const std::string& mode, std::uint64_t seed) {
            return d.fraction(x, parse_fraction_mode(mode), seed);
          },
          py::arg("x"), py::arg("mode") = "first", py::arg("seed") = 0,
          "A new Dataset of a fraction x of the episodes: mode 'first', 'random' (with seed) or "
          "'reference' (the paper's rule).")
      .def(
          "select_episodes",
          [](const Dataset& d, const std::vector<Index>& ids) { return d.select_episodes(ids); },
          py::arg("ids"), "A new Dataset holding the given episodes (ascending ids).")
      .def_property_readonly("problems", &Dataset::problems, "Non-fatal findings (list of str).")
      .def("__repr__", [](const Dataset& d) {
        return "Dataset(size=" + std::to_string(d.size()) +
               ", obs_dim=" + std::to_string(d.obs_dim()) +
               ", act_dim=" + std::to_string(d.act_dim()) +
               ", episodes=" + std::to_string(d.episodes().size()) + ")";
      });

  m.def(
      "reference_subset",
      [](Index n, double x) {
        const auto v = reference_subset(n, x);
        return own(std::vector<std::int64_t>(v.begin(), v.end()));
      },
      py::arg("n"), py::arg("x"),
      "np.random.seed(0); sorted(np.random.choice(n, int(n x), replace=False)) (the paper's "
      "rule).");

#ifdef SYNTHRL_HAVE_HDF5
  m.def(
      "read_d4rl",
      [](const std::string& path, Index max_episode_steps) {
        py::gil_scoped_release free;
        return read_d4rl(path, D4rlReadOptions{max_episode_steps});
      },
      py::arg("path"), py::arg("max_episode_steps") = 0,
      "Reads a D4RL-layout HDF5 file (every member kept; see data/d4rl.hpp).");
  m.def(
      "write_d4rl",
      [](const std::string& path, const Dataset& d, int gzip, bool write_extras) {
        py::gil_scoped_release free;
        write_d4rl(path, d, D4rlWriteOptions{gzip, write_extras});
      },
      py::arg("path"), py::arg("dataset"), py::arg("gzip") = 4, py::arg("write_extras") = true,
      "Writes the D4RL layout atomically (temporary file + rename).");
  m.def(
      "read_minari",
      [](const std::string& path) {
        py::gil_scoped_release free;
        return read_minari(path);
      },
      py::arg("path"), "Reads a Minari dataset (directory or main_data.hdf5) flattened to D4RL.");
  m.def(
      "write_minari",
      [](const std::string& out, const Dataset& d, int gzip, const std::string& dataset_id,
         const std::string& algorithm_name) {
        MinariWriteOptions o;
        o.gzip = gzip;
        o.dataset_id = dataset_id;
        o.algorithm_name = algorithm_name;
        py::gil_scoped_release free;
        return write_minari(out, d, o);
      },
      py::arg("out"), py::arg("dataset"), py::arg("gzip") = 0, py::arg("dataset_id") = "",
      py::arg("algorithm_name") = "",
      "Writes a Minari dataset (OUT/data/main_data.hdf5 + metadata.json); returns the problems.");
  m.def(
      "load_dataset",
      [](const std::string& path) {
        py::gil_scoped_release free;
        return load_dataset(path);
      },
      py::arg("path"), "Reads a D4RL file or a Minari dataset, whichever `path` is.");
  m.def(
      "detect_format",
      [](const std::string& path) { return std::string(format_name(detect_format(path))); },
      py::arg("path"), "'d4rl' or 'minari'.");
#endif

  m.def(
      "collect_dataset",
      [](const std::string& env, const std::string& kind, Index transitions, std::uint64_t seed,
         double action_noise, double max_seconds, Index max_iterations, bool legacy_mass) {
        CollectConfig cfg;
        cfg.kind = parse_dataset_kind(kind);
        cfg.transitions = transitions;
        cfg.seed = seed;
        cfg.action_noise = action_noise;
        cfg.max_seconds = max_seconds;
        cfg.max_iterations = max_iterations;
        const std::string name = resolve_env_name(env);
        const EnvOptions opt{legacy_mass};
        CollectReport rep;
        std::optional<Dataset> d;
        {
          py::gil_scoped_release free;
          d.emplace(collect_dataset([&] { return make_env(name, opt); }, name, cfg, &rep));
        }
        py::dict r;
        r["env"] = rep.env;
        r["kind"] = rep.kind;
        r["transitions"] = rep.transitions;
        r["episodes"] = rep.episodes;
        r["mean_episode_return"] = rep.mean_episode_return;
        r["behaviour_return"] = rep.behaviour_return;
        r["target"] = rep.target;
        r["target_reached"] = rep.target_reached;
        return py::make_tuple(std::move(*d), r);
      },
      py::arg("env"), py::arg("kind") = "medium", py::arg("transitions") = 1000000,
      py::arg("seed") = 0, py::arg("action_noise") = 0.05, py::arg("max_seconds") = 600.0,
      py::arg("max_iterations") = 2000, py::arg("legacy_mass") = false,
      "A D4RL-like dataset collected with synthrl's behaviour policies (collect/collect.hpp): "
      "(Dataset, report dict). kind: random, medium, expert, medium-replay, medium-expert.");
}

void bind_scores(py::module_& m) {
  m.def(
      "reference_scores",
      [](const std::string& name) {
        const ReferenceScores r = reference_scores(name);
        return py::make_tuple(r.min, r.max);
      },
      py::arg("name"), "(min, max) reference returns of an environment or D4RL dataset name.");
  m.def(
      "normalized_score",
      [](double ret, const std::string& name) { return normalized_score(ret, name); },
      py::arg("ret"), py::arg("name"), "100 (ret - min) / (max - min) for the named task.");
  m.def(
      "final_score", [](const std::vector<double>& v) { return final_score(v); },
      py::arg("evaluations"), "Mean of the last four evaluations.");
  m.def(
      "best_score", [](const std::vector<double>& v) { return best_score(v); },
      py::arg("evaluations"), "Best evaluation.");
}

}  // namespace

void bind_data(py::module_& m) {
  bind_dataset(m);
  bind_scores(m);
}

}  // namespace synthrl::python
