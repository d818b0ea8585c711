// Environments by name (env/registry.hpp): reset/step and seeded rollouts of a policy (uniform
// random, the scripted expert, or any Python callable obs -> action).
#include <functional>

#include "common.hpp"
#include "synthrl/env/policy.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/env/rollout.hpp"

namespace synthrl::python {
namespace {

py::dict info_dict(const EnvInfo& i) {
  py::dict d;
  d["name"] = i.name;
  d["gym_id"] = i.gym_id;
  d["obs_dim"] = i.obs_dim;
  d["act_dim"] = i.act_dim;
  d["horizon"] = i.max_steps;
  d["ref_min_score"] = i.ref_min;
  d["ref_max_score"] = i.ref_max;
  d["needs_mujoco"] = i.needs_mujoco;
  d["available"] = !i.needs_mujoco || kHaveMujoco;
  return d;
}

Vec<double> action_of(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  return Eigen::Map<const Vec<double>>(a.data(), a.size());
}

}  // namespace

void bind_env(py::module_& m) {
  py::class_<AnyEnv>(m, "Env",
                     "An environment by registry name, Gym id or D4RL dataset name (env/env.hpp): "
                     "reset(seed) -> obs, step(action) -> (obs, reward, terminated, truncated).")
      .def(py::init([](const std::string& name, bool legacy_mass) {
             return make_env(name, EnvOptions{legacy_mass});
           }),
           py::arg("name"), py::arg("legacy_mass") = false,
           "make_env(name): hopper, halfcheetah, walker2d, ant (MuJoCo), pendulum, mountaincar.")
      .def_property_readonly("obs_dim", &AnyEnv::obs_dim, "Observation dimension.")
      .def_property_readonly("act_dim", &AnyEnv::act_dim, "Action dimension.")
      .def_property_readonly("max_steps", &AnyEnv::max_steps, "Time limit (truncation).")
      .def_property_readonly(
          "action_low", [](const AnyEnv& e) { return own(e.action_low()); },
          "Lower action bounds, float64.")
      .def_property_readonly(
          "action_high", [](const AnyEnv& e) { return own(e.action_high()); },
          "Upper action bounds, float64.")
      .def_property_readonly(
          "name", [](const AnyEnv& e) { return e.info().name; }, "Registry name.")
      .def_property_readonly(
          "info", [](const AnyEnv& e) { return info_dict(e.info()); },
          "name, gym_id, dims, horizon, reference scores.")
      .def(
          "reset", [](AnyEnv& e, std::uint64_t seed) { return own(e.reset(seed)); },
          py::arg("seed") = 0, "Starts an episode; returns the first observation, float64.")
      .def(
          "step",
          [](AnyEnv& e, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
            const Vec<double> action = action_of(a);
            StepResult r = e.step(as_span(action));
            return py::make_tuple(own(std::move(r.obs)), r.reward, r.terminated, r.truncated);
          },
          py::arg("action"),
          "One step with the (clipped) action: (obs, reward, terminated, truncated).")
      .def(
          "qpos", [](const AnyEnv& e) { return own(e.qpos()); },
          "Simulator positions (MuJoCo tasks).")
      .def(
          "qvel", [](const AnyEnv& e) { return own(e.qvel()); },
          "Simulator velocities (MuJoCo tasks).")
      .def("__repr__", [](const AnyEnv& e) { return "Env('" + e.info().name + "')"; });

  m.def(
      "make_env",
      [](const std::string& name, bool legacy_mass) {
        return make_env(name, EnvOptions{legacy_mass});
      },
      py::arg("name"), py::arg("legacy_mass") = false, "Env(name).");
  m.def(
      "list_envs",
      [] {
        py::list out;
        for (const auto& i : list_envs()) out.append(info_dict(i));
        return out;
      },
      "Every registered environment, as `synthrl env list` prints them.");
  m.def(
      "env_info", [](const std::string& name) { return info_dict(env_info(name)); },
      py::arg("name"), "Facts about one environment (any accepted spelling).");
  m.def("resolve_env_name", &resolve_env_name, py::arg("name"),
        "Registry name of an env, gym id or dataset name.");
  m.def("episode_seed", &episode_seed, py::arg("seed"), py::arg("k"),
        "Reset seed of episode k of a run.");

  m.def(
      "rollout",
      [](AnyEnv& env, py::object policy, Index episodes, std::uint64_t seed, double noise) {
        AnyPolicy p;
        bool python_policy = false;
        if (py::isinstance<py::str>(policy)) {
          const std::string spec = policy.cast<std::string>();
          if (spec == "random")
            p = UniformPolicy(env.action_low(), env.action_high(), seed);
          else if (spec == "scripted")
            p = make_scripted_policy(env.info().name, noise, seed);
          else
            throw InvalidArgument("rollout: policy (got '" + spec +
                                  "', expected 'random', 'scripted' or a callable obs -> action)");
        } else {
          python_policy = true;
          p = [policy](const Vec<double>& obs) {
            py::gil_scoped_acquire hold;
            const py::object a = policy(own(Vec<double>(obs)));
            return action_of(
                a.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>());
          };
        }
        std::vector<EpisodeStats> stats;
        if (python_policy) {
          stats = run_episodes(env, p, episodes, seed);
        } else {
          py::gil_scoped_release free;
          stats = run_episodes(env, p, episodes, seed);
        }
        std::vector<double> returns, scores;
        std::vector<std::int64_t> lengths;
        std::vector<std::uint8_t> terminated;
        const auto ref = find_reference_scores(env.info().name);
        for (const auto& s : stats) {
          returns.push_back(s.ret);
          lengths.push_back(s.length);
          terminated.push_back(s.terminated ? 1 : 0);
          scores.push_back(ref ? normalized_score(s.ret, *ref) : s.ret);
        }
        py::dict out;
        out["mean_return"] = mean_return(stats);
        out["returns"] = own(std::move(returns));
        out["lengths"] = own(std::move(lengths));
        out["terminated"] = own(std::move(terminated)).attr("astype")("bool");
        out["normalized_scores"] = own(std::move(scores));
        return out;
      },
      py::arg("env"), py::arg("policy") = "random", py::arg("episodes") = 1, py::arg("seed") = 0,
      py::arg("noise") = 0.0,
      "Seeded episodes (episode k reset with episode_seed(seed, k), as `synthrl env rollout`) of "
      "'random', 'scripted' (classic control, action noise `noise`) or a callable obs -> action: "
      "dict of mean_return, returns, lengths, terminated, normalized_scores.");
}

}  // namespace synthrl::python
