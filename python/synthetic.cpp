// The numpy-compatible RNGs, the token and transition generators of include/synthrl/synthetic/
// and their loss floors. Generated arrays own their C++ buffer (no copy); `next(out=...)` fills
// a caller's int32 array in place. Generation runs without the GIL.
#include <chrono>
#include <optional>
#include <variant>

#include "common.hpp"
#include "synthrl/core/generator.hpp"
#include "synthrl/core/random_state.hpp"
#include "synthrl/synthetic/forward_dynamics_floor.hpp"
#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/next_token_floor.hpp"
#include "synthrl/synthetic/token_tasks.hpp"
#include "synthrl/synthetic/transitions.hpp"

namespace synthrl::python {
namespace {

using Int32Array = py::array_t<std::int32_t>;

/// Tag: build the task's source from the first argument (a config).
struct FromSource {};
template <class G>
using SourceOf = std::remove_cvref_t<decltype(std::declval<G&>().source())>;

/// One generator in either sampling mode (`fast` picks FastSampling).
template <template <class> class G>
class Sampled {
 public:
  template <class... Args>
  explicit Sampled(bool fast, const Args&... args) {
    if (fast)
      g_.template emplace<2>(args...);
    else
      g_.template emplace<1>(args...);
  }
  template <class Config, class... Args>
  Sampled(bool fast, FromSource, const Config& cfg, const Args&... args) {
    if (fast)
      g_.template emplace<2>(SourceOf<G<FastSampling>>(cfg), args...);
    else
      g_.template emplace<1>(SourceOf<G<ExactSampling>>(cfg), args...);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    if (g_.index() == 2) return f(std::get<2>(g_));
    return f(std::get<1>(g_));
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    if (g_.index() == 2) return f(std::get<2>(g_));
    return f(std::get<1>(g_));
  }
  bool fast() const { return g_.index() == 2; }

 private:
  std::variant<std::monostate, G<ExactSampling>, G<FastSampling>> g_;
};

template <class P>
using IdentityOverIid = IdentityTask<IidTokens<P>>;
template <class P>
using MappingOverIid = MappingTask<IidTokens<P>>;
template <class P>
using IdentityOverIidTransitions = IdentityTransitions<IidTransitions<P>>;
template <class P>
using MappingOverIidTransitions = MappingTransitions<IidTransitions<P>>;

using PyMarkovChain = Sampled<MarkovChain>;
using PyIidTokens = Sampled<IidTokens>;
using PyIdentityTask = Sampled<IdentityOverIid>;
using PyMappingTask = Sampled<MappingOverIid>;
using PyMdp = Sampled<SyntheticMdp>;
using PyIidTransitions = Sampled<IidTransitions>;
using PyIdentityTransitions = Sampled<IdentityOverIidTransitions>;
using PyMappingTransitions = Sampled<MappingOverIidTransitions>;

/// `out` as a writable (rows, length) view: int32, C-contiguous, writeable.
Eigen::Map<TokenMat> token_view(py::array& out, Index length, const char* where) {
  const std::string w = where;
  if (!out.dtype().is(py::dtype::of<std::int32_t>()))
    throw InvalidArgument(w + ": out dtype (got " + std::string(py::str(out.dtype())) +
                          ", expected int32)");
  if (out.ndim() != 2 || out.shape(1) != length)
    throw InvalidArgument(w + ": out shape (got rank " + std::to_string(out.ndim()) +
                          ", expected (n, " + std::to_string(length) + "))");
  if (!(out.flags() & py::array::c_style) || !out.writeable())
    throw InvalidArgument(w +
                          ": out (got a non-contiguous or read-only array, expected a "
                          "C-contiguous writable int32 array)");
  return {static_cast<std::int32_t*>(out.mutable_data()), out.shape(0), length};
}

Index checked_count(Index n, const char* where) {
  if (n < 0)
    throw InvalidArgument(std::string(where) + ": n (got " + std::to_string(n) +
                          ", expected >= 0)");
  return n;
}

/// Iterator over `count` (or endless) batches of `source.next(batch)`.
struct Batches {
  py::object source;
  Index batch = 0;
  std::optional<Index> left;
};

/// next(), seek(), generate_iteration() and batches() of a token source.
template <class W>
void add_token_source(py::class_<W>& cls, const char* name) {
  const std::string where = std::string(name) + "::next";
  cls.def(
      "next",
      [where](W& w, std::optional<Index> n, std::optional<py::array> out) -> py::object {
        const Index L = w.visit([](auto& g) { return g.length(); });
        if (out) {
          auto map = token_view(*out, L, where.c_str());
          py::gil_scoped_release free;
          w.visit([&](auto& g) { g.next(map); });
          return *out;
        }
        TokenMat t(checked_count(n.value_or(1), where.c_str()), L);
        {
          py::gil_scoped_release free;
          w.visit([&](auto& g) { g.next(t); });
        }
        return own(std::move(t));
      },
      py::arg("n") = py::none(), py::arg("out") = py::none(),
      "The next n sequences as an (n, length) int32 array that owns its buffer, continuing where "
      "the last call stopped; with out=, fills that C-contiguous int32 array in place instead "
      "and returns it.");
  cls.def(
      "generate_iteration",
      [](W& w, Index itr) {
        TokenMat t = w.visit([&](auto& g) { return TokenMat(g.config().batch, g.length()); });
        {
          py::gil_scoped_release free;
          w.visit([&](auto& g) { g.generate_iteration(itr, t); });
        }
        return own(std::move(t));
      },
      py::arg("iteration"),
      "Iteration `iteration` of the reference driver: (batch, length) int32, worker chunks in "
      "worker order (independent of the stream position).");
  cls.def(
      "seek", [](W& w, Index s) { w.visit([&](auto& g) { g.seek(s); }); }, py::arg("sequence"),
      "The next call of next() starts at sequence `sequence` (0-based, over all iterations).");
  cls.def_property_readonly(
      "position", [](W& w) { return w.visit([](auto& g) { return g.position(); }); },
      "Sequences served so far (where next() continues).");
  cls.def_property_readonly(
      "states", [](W& w) { return w.visit([](auto& g) { return g.states(); }); },
      "Vocabulary size V.");
  cls.def_property_readonly(
      "length", [](W& w) { return w.visit([](auto& g) { return g.length(); }); },
      "Tokens per sequence L.");
  cls.def_property_readonly("fast", &W::fast,
                            "True for FastSampling, False for the reference bits.");
  cls.def_property_readonly(
      "config", [](W& w) { return w.visit([](auto& g) { return g.config(); }); },
      "A copy of the configuration.");
  cls.def(
      "batches",
      [](py::object self, Index batch, std::optional<Index> count) {
        return Batches{std::move(self), batch, count};
      },
      py::arg("batch"), py::arg("count") = py::none(),
      "An iterator of `count` (default: endless) batches, each next(batch).");
}

/// next(), seek() and batches() of a task with targets: next returns (inputs, targets).
template <class W>
void add_target_source(py::class_<W>& cls) {
  cls.def(
      "next",
      [](W& w, Index n) {
        const Index L = w.visit([](auto& g) { return g.length(); });
        TokenMat x(checked_count(n, "TokenTask::next"), L), y(n, L);
        {
          py::gil_scoped_release free;
          w.visit([&](auto& g) { g.next(x, y); });
        }
        return py::make_tuple(own(std::move(x)), own(std::move(y)));
      },
      py::arg("n") = 1,
      "The next n (inputs, targets) pairs of (n, length) int32 arrays that own their buffers.");
  cls.def(
      "seek", [](W& w, Index s) { w.visit([&](auto& g) { g.seek(s); }); }, py::arg("sequence"),
      "The next call of next() starts at sequence `sequence`.");
  cls.def_property_readonly(
      "states", [](W& w) { return w.visit([](auto& g) { return g.states(); }); },
      "Input vocabulary V.");
  cls.def_property_readonly(
      "target_states", [](W& w) { return w.visit([](auto& g) { return g.target_states(); }); },
      "Target vocabulary.");
  cls.def_property_readonly(
      "length", [](W& w) { return w.visit([](auto& g) { return g.length(); }); },
      "Tokens per sequence L.");
  cls.def(
      "batches",
      [](py::object self, Index batch, std::optional<Index> count) {
        return Batches{std::move(self), batch, count};
      },
      py::arg("batch"), py::arg("count") = py::none(),
      "An iterator of `count` (default: endless) batches, each next(batch).");
}

/// next(n) -> (states, actions, next_states) for a transition source.
template <class W>
void add_transition_source(py::class_<W>& cls) {
  cls.def(
      "next",
      [](W& w, Index n) {
        const auto N = static_cast<std::size_t>(checked_count(n, "TransitionSource::next"));
        std::vector<std::int32_t> s(N), a(N), s2(N);
        {
          py::gil_scoped_release free;
          w.visit([&](auto& g) { g.next(s, a, s2); });
        }
        return py::make_tuple(own(std::move(s)), own(std::move(a)), own(std::move(s2)));
      },
      py::arg("n") = 1,
      "The next n transitions as (states, actions, next_states) int32 arrays that own their "
      "buffers, continuing where the last call stopped (wrapping around).");
  cls.def(
      "seek", [](W& w, Index i) { w.visit([&](auto& g) { g.seek(i); }); }, py::arg("index"),
      "The next call of next() starts at transition `index`.");
  cls.def_property_readonly(
      "state_count", [](W& w) { return w.visit([](auto& g) { return g.state_count(); }); },
      "Number of states S.");
  cls.def_property_readonly(
      "action_count", [](W& w) { return w.visit([](auto& g) { return g.action_count(); }); },
      "Number of actions A.");
  cls.def_property_readonly("fast", &W::fast,
                            "True for FastSampling, False for the reference bits.");
  cls.def(
      "batches",
      [](py::object self, Index batch, std::optional<Index> count) {
        return Batches{std::move(self), batch, count};
      },
      py::arg("batch"), py::arg("count") = py::none(),
      "An iterator of `count` (default: endless) batches, each next(batch).");
}

/// (targets_s, targets_a) of a task with targets.
template <class W>
void add_transition_targets(py::class_<W>& cls) {
  cls.def(
      "targets",
      [](const W& w, const Ids& s, const Ids& a) {
        std::vector<std::int32_t> ts(static_cast<std::size_t>(s.size())), ta(ts.size());
        w.visit([&](const auto& g) { g.targets(span_of(s), span_of(a), ts, ta); });
        return py::make_tuple(own(std::move(ts)), own(std::move(ta)));
      },
      py::arg("states"), py::arg("actions"),
      "Target ids (target_states, target_actions) of each (s, a).");
}

template <class C>
C config_from(const std::optional<C>& cfg, const py::kwargs& kw) {
  return with_fields(cfg.value_or(C{}), kw);
}

void bind_rngs(py::module_& m) {
  py::class_<np::RandomState>(
      m, "RandomState",
      "numpy's legacy RandomState (MT19937), bit for bit (core/random_state.hpp).")
      .def(py::init<std::uint32_t>(), py::arg("seed") = 0, "np.random.RandomState(seed).")
      .def("seed", &np::RandomState::seed, py::arg("seed"), "Reseeds, as np.random.seed(seed).")
      .def(
          "rand",
          [](np::RandomState& r, Index n) {
            std::vector<double> out(
                static_cast<std::size_t>(checked_count(n, "RandomState::rand")));
            r.rand(out.data(), n);
            return own(std::move(out));
          },
          py::arg("n"), "rand(n): n doubles in [0, 1).")
      .def("random_sample", &np::RandomState::random_sample, "One double in [0, 1).")
      .def(
          "randint",
          [](np::RandomState& r, std::int64_t low, std::optional<std::int64_t> high,
             std::optional<Index> size) -> py::object {
            const std::int64_t lo = high ? low : 0, hi = high ? *high : low;
            if (!size) return py::int_(high ? r.randint(lo, hi) : r.randint(hi));
            std::vector<std::int64_t> out(
                static_cast<std::size_t>(checked_count(*size, "RandomState::randint")));
            if (!high)
              r.randint(hi, out.data(), *size);
            else
              for (auto& v : out) v = r.randint(lo, hi);
            return own(std::move(out));
          },
          py::arg("low"), py::arg("high") = py::none(), py::arg("size") = py::none(),
          "randint(low[, high][, size]) as numpy: ints in [0, low) or [low, high).")
      .def(
          "permutation", [](np::RandomState& r, std::int64_t n) { return own(r.permutation(n)); },
          py::arg("n"), "permutation(n): a permutation of arange(n).")
      .def("standard_normal", &np::RandomState::standard_normal,
           "One standard normal (polar method).")
      .def("normal", &np::RandomState::normal, py::arg("loc") = 0.0, py::arg("scale") = 1.0,
           "One normal draw loc + scale * standard_normal().")
      .def("uniform", &np::RandomState::uniform, py::arg("low") = 0.0, py::arg("high") = 1.0,
           "One uniform draw in [low, high).");

  py::class_<np::Generator>(
      m, "Generator",
      "numpy.random.default_rng(seed): PCG64 through SeedSequence, bit for bit "
      "(core/generator.hpp).")
      .def(py::init<std::uint64_t>(), py::arg("seed"), "default_rng(seed) for an integer seed.")
      .def(py::init([](const std::vector<std::uint64_t>& entropy) {
             return np::Generator(std::span(entropy));
           }),
           py::arg("entropy"), "default_rng([e0, e1, ...]).")
      .def(
          "random",
          [](np::Generator& g, std::optional<Index> size) -> py::object {
            if (!size) return py::float_(g.random());
            std::vector<double> out(
                static_cast<std::size_t>(checked_count(*size, "Generator::random")));
            g.random(out.data(), *size);
            return own(std::move(out));
          },
          py::arg("size") = py::none(), "random([size]): doubles in [0, 1).")
      .def(
          "integers",
          [](np::Generator& g, std::int64_t low, std::optional<std::int64_t> high,
             std::optional<Index> size) -> py::object {
            const std::int64_t lo = high ? low : 0, hi = high ? *high : low;
            if (!size) return py::int_(g.integers(lo, hi));
            std::vector<std::int64_t> out(
                static_cast<std::size_t>(checked_count(*size, "Generator::integers")));
            g.integers(lo, hi, out.data(), *size);
            return own(std::move(out));
          },
          py::arg("low"), py::arg("high") = py::none(), py::arg("size") = py::none(),
          "integers(low[, high][, size]) as numpy (int64, endpoint=False).")
      .def(
          "choice",
          [](np::Generator& g, Index n, Index size,
             std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> p) {
            if (p && p->size() != n)
              throw InvalidArgument("Generator::choice: p length (got " +
                                    std::to_string(p->size()) + ", expected " + std::to_string(n) +
                                    ")");
            std::vector<std::int64_t> out(
                static_cast<std::size_t>(checked_count(size, "Generator::choice")));
            g.choice(n, p ? p->data() : nullptr, size, out.data());
            return own(std::move(out));
          },
          py::arg("n"), py::arg("size"), py::arg("p") = py::none(),
          "choice(n, size, p=None) as numpy: inverse-CDF draws (int64).")
      .def("standard_normal", &np::Generator::standard_normal, "One standard normal (ziggurat).")
      .def("normal", &np::Generator::normal, py::arg("loc") = 0.0, py::arg("scale") = 1.0,
           "One normal draw loc + scale * standard_normal().");
}

void bind_token_generators(py::module_& m) {
  py::enum_<IidDistribution>(m, "IidDistribution", "Distribution of IidTokens.")
      .value("uniform", IidDistribution::uniform, "1/V each (the paper's IID)")
      .value("softmax", IidDistribution::softmax, "the Markov chain's initial distribution");
  py::enum_<MdpStart>(m, "MdpStart", "Start state of each synthetic-MDP trajectory.")
      .value("fixed", MdpStart::fixed, "seed(J), randint(S): the paper's")
      .value("random", MdpStart::random, "seed(j), randint(S)");

  py::class_<MarkovChainConfig> mcc(
      m, "MarkovChainConfig",
      "Parameters of the n-step Markov chain (synthetic/markov_chain.hpp).");
  mcc.def_readwrite("states", &MarkovChainConfig::states, "V, number of tokens")
      .def_readwrite("order", &MarkovChainConfig::order, "n, previous tokens the next depends on")
      .def_readwrite("temperature", &MarkovChainConfig::temperature, "tau of the softmax")
      .def_readwrite("seed", &MarkovChainConfig::seed, "S0")
      .def_readwrite("length", &MarkovChainConfig::length, "L, tokens per sequence")
      .def_readwrite("batch", &MarkovChainConfig::batch,
                     "B, sequences per iteration (multiple of streams)")
      .def_readwrite("streams", &MarkovChainConfig::streams,
                     "W, reference workers (the data depend on it)")
      .def_readwrite("cache_bytes", &MarkovChainConfig::cache_bytes, "row memory budget")
      .def_readwrite("threads", &MarkovChainConfig::threads,
                     "worker threads (output does not depend on it)");
  add_config_methods(mcc);

  py::class_<IidTokensConfig> ic(m, "IidTokensConfig",
                                 "Parameters of the IID tokens (synthetic/iid_tokens.hpp).");
  ic.def_readwrite("states", &IidTokensConfig::states, "V")
      .def_readwrite("length", &IidTokensConfig::length, "L")
      .def_readwrite("batch", &IidTokensConfig::batch, "B, sequences per iteration")
      .def_readwrite("streams", &IidTokensConfig::streams, "W")
      .def_readwrite("seed", &IidTokensConfig::seed, "S0")
      .def_readwrite("distribution", &IidTokensConfig::distribution, "IidDistribution")
      .def_readwrite("temperature", &IidTokensConfig::temperature, "softmax distribution only")
      .def_readwrite("threads", &IidTokensConfig::threads, "worker threads");
  add_config_methods(ic);

  py::class_<Batches>(m, "Batches", "Iterator of generator batches (see batches()).")
      .def(
          "__iter__", [](py::object self) { return self; }, "The iterator itself.")
      .def(
          "__next__",
          [](Batches& b) {
            if (b.left) {
              if (*b.left <= 0) throw py::stop_iteration();
              --*b.left;
            }
            return b.source.attr("next")(b.batch);
          },
          "The next batch.");

  py::class_<PyMarkovChain> mc(
      m, "MarkovChain",
      "The n-step Markov chain token source (docs/reference.md 1.1). Exact "
      "sampling reproduces the reference generator bit for bit; fast=True "
      "samples the same distributions with alias tables.");
  mc.def(py::init([](std::optional<MarkovChainConfig> cfg, bool fast, const py::kwargs& kw) {
           return std::make_unique<PyMarkovChain>(fast, config_from(cfg, kw));
         }),
         py::arg("config") = py::none(), py::arg("fast") = false,
         "MarkovChain(config=None, fast=False, **fields): fields override MarkovChainConfig().");
  add_token_source(mc, "MarkovChain");
  mc.def_property_readonly(
        "initial_distribution",
        [](py::object self) {
          auto& w = self.cast<PyMarkovChain&>();
          const auto& p = w.visit(
              [](auto& g) -> const std::vector<double>& { return g.initial_distribution(); });
          return view(p.data(), {static_cast<py::ssize_t>(p.size())}, self);
        },
        "P0, (V,) float64, a read-only view.")
      .def(
          "transition_row",
          [](PyMarkovChain& w, const Ids& ctx) {
            std::vector<double> p(
                static_cast<std::size_t>(w.visit([](auto& g) { return g.states(); })));
            w.visit([&](auto& g) { g.transition_row(span_of(ctx), p.data()); });
            return own(std::move(p));
          },
          py::arg("context"), "P(. | context) for 1..order tokens (oldest first), (V,) float64.")
      .def_property_readonly(
          "row_bytes",
          [](PyMarkovChain& w) { return w.visit([](auto& g) { return g.row_bytes(); }); },
          "Bytes held by the transition rows.");

  py::class_<PyIidTokens> iid(m, "IidTokens", "IID tokens (docs/reference.md 1.2).");
  iid.def(py::init([](std::optional<IidTokensConfig> cfg, bool fast, const py::kwargs& kw) {
            return std::make_unique<PyIidTokens>(fast, config_from(cfg, kw));
          }),
          py::arg("config") = py::none(), py::arg("fast") = false,
          "IidTokens(config=None, fast=False, **fields): fields override IidTokensConfig().");
  add_token_source(iid, "IidTokens");
  iid.def_property_readonly(
      "distribution",
      [](py::object self) {
        auto& w = self.cast<PyIidTokens&>();
        const auto& p =
            w.visit([](auto& g) -> const std::vector<double>& { return g.distribution(); });
        return view(p.data(), {static_cast<py::ssize_t>(p.size())}, self);
      },
      "The token distribution, (V,) float64, a read-only view.");

  py::class_<PyIdentityTask> id(
      m, "IdentityTask", "Identity task (docs/reference.md 1.3): IID inputs, target = the token.");
  id.def(py::init([](std::optional<IidTokensConfig> cfg, bool fast, const py::kwargs& kw) {
           return std::make_unique<PyIdentityTask>(fast, FromSource{}, config_from(cfg, kw));
         }),
         py::arg("config") = py::none(), py::arg("fast") = false,
         "IdentityTask(config=None, fast=False, **fields): inputs from IidTokens(config).");
  add_target_source(id);

  py::class_<PyMappingTask> mp(
      m, "MappingTask",
      "Mapping task (docs/reference.md 1.3): IID inputs, target = m(token) "
      "for the seeded injection make_token_map(V, target_states, map_seed).");
  mp.def(py::init([](std::optional<IidTokensConfig> cfg, std::optional<Index> target_states,
                     std::optional<std::uint32_t> map_seed, bool fast, const py::kwargs& kw) {
           const IidTokensConfig c = config_from(cfg, kw);
           return std::make_unique<PyMappingTask>(
               fast, FromSource{}, c, target_states.value_or(c.states),
               map_seed.value_or(static_cast<std::uint32_t>(c.seed)));
         }),
         py::arg("config") = py::none(), py::arg("target_states") = py::none(),
         py::arg("map_seed") = py::none(), py::arg("fast") = false,
         "MappingTask(config=None, target_states=V, map_seed=config.seed, fast=False, **fields), "
         "as `synthrl generate tokens --scheme mapping`.");
  add_target_source(mp);
  mp.def_property_readonly(
      "map",
      [](py::object self) {
        auto& w = self.cast<PyMappingTask&>();
        const auto& v =
            w.visit([](auto& g) -> const std::vector<std::int32_t>& { return g.map(); });
        return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
      },
      "The map m, (V,) int32, a read-only view.");

  m.def(
      "make_token_map",
      [](Index V, Index V2, std::uint32_t seed) { return own(make_token_map(V, V2, seed)); },
      py::arg("states"), py::arg("target_states"), py::arg("seed"),
      "RandomState(seed).permutation(target_states)[:states] as int32.");
}

void bind_transition_generators(py::module_& m) {
  py::class_<MdpConfig> c(m, "MdpConfig", "Parameters of the synthetic MDP (synthetic/mdp.hpp).");
  c.def_readwrite("states", &MdpConfig::states, "S")
      .def_readwrite("actions", &MdpConfig::actions, "A")
      .def_readwrite("policy_temperature", &MdpConfig::policy_temperature, "tau_pi (inf: uniform)")
      .def_readwrite("transition_temperature", &MdpConfig::transition_temperature,
                     "tau_T (inf: uniform)")
      .def_readwrite("trajectories", &MdpConfig::trajectories, "J")
      .def_readwrite("length", &MdpConfig::length, "T, steps per trajectory")
      .def_readwrite("start", &MdpConfig::start, "MdpStart")
      .def_readwrite("seed", &MdpConfig::seed, "fast mode only")
      .def_readwrite("cache_bytes", &MdpConfig::cache_bytes, "row memory budget")
      .def_readwrite("threads", &MdpConfig::threads, "output does not depend on it");
  add_config_methods(c);

  py::class_<IidTransitionsConfig> ic(m, "IidTransitionsConfig",
                                      "Parameters of the IID transitions.");
  ic.def_readwrite("states", &IidTransitionsConfig::states, "S")
      .def_readwrite("actions", &IidTransitionsConfig::actions, "A")
      .def_readwrite("count", &IidTransitionsConfig::count, "N transitions")
      .def_readwrite("seed", &IidTransitionsConfig::seed, "RandomState seed");
  add_config_methods(ic);

  py::class_<PyMdp> mdp(
      m, "SyntheticMdp",
      "The synthetic MDP of the CQL experiments (docs/reference.md 4); exact sampling "
      "is bit-identical with the reference code.");
  mdp.def(py::init([](std::optional<MdpConfig> cfg, bool fast, const py::kwargs& kw) {
            return std::make_unique<PyMdp>(fast, config_from(cfg, kw));
          }),
          py::arg("config") = py::none(), py::arg("fast") = false,
          "SyntheticMdp(config=None, fast=False, **fields): fields override MdpConfig().");
  add_transition_source(mdp);
  mdp.def(
         "generate",
         [](PyMdp& w, Index first, std::optional<Index> count) {
           const MdpConfig cfg = w.visit([](auto& g) { return g.config(); });
           const Index k = count.value_or(cfg.trajectories - first);
           const auto N = static_cast<std::size_t>(std::max<Index>(0, k) * cfg.length);
           std::vector<std::int32_t> s(N), a(N), s2(N);
           {
             py::gil_scoped_release free;
             w.visit([&](auto& g) { g.generate(first, k, s, a, s2); });
           }
           return py::make_tuple(own(std::move(s)), own(std::move(a)), own(std::move(s2)));
         },
         py::arg("first") = 0, py::arg("count") = py::none(),
         "Trajectories [first, first + count) (default: all from first), trajectory-major: "
         "(states, actions, next_states) int32 arrays of count * length.")
      .def_property_readonly(
          "size", [](PyMdp& w) { return w.visit([](auto& g) { return g.size(); }); },
          "Transitions in the whole data set (J * T).")
      .def_property_readonly(
          "config", [](PyMdp& w) { return w.visit([](auto& g) { return g.config(); }); },
          "A copy of the configuration.")
      .def(
          "policy_row",
          [](PyMdp& w, std::int32_t s) {
            std::vector<double> p(
                static_cast<std::size_t>(w.visit([](auto& g) { return g.action_count(); })));
            w.visit([&](auto& g) { g.policy_row(s, p.data()); });
            return own(std::move(p));
          },
          py::arg("state"), "pi(. | state), (A,) float64.")
      .def(
          "transition_row",
          [](PyMdp& w, std::int32_t s, std::int32_t a) {
            std::vector<double> p(
                static_cast<std::size_t>(w.visit([](auto& g) { return g.state_count(); })));
            w.visit([&](auto& g) { g.transition_row(s, a, p.data()); });
            return own(std::move(p));
          },
          py::arg("state"), py::arg("action"), "P(. | state, action), (S,) float64.");

  auto iid_view = [](auto select) {
    return [select](py::object self) {
      auto& w = self.cast<PyIidTransitions&>();
      const auto& v =
          w.visit([&](auto& g) -> const std::vector<std::int32_t>& { return select(g); });
      return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
    };
  };
  using IdVector = const std::vector<std::int32_t>&;
  py::class_<PyIidTransitions> it(
      m, "IidTransitions",
      "IID transitions: s, a uniform, s' = the next s (synthetic/transitions.hpp).");
  it.def(
      py::init([](std::optional<IidTransitionsConfig> cfg, bool fast, const py::kwargs& kw) {
        return std::make_unique<PyIidTransitions>(fast, config_from(cfg, kw));
      }),
      py::arg("config") = py::none(), py::arg("fast") = false,
      "IidTransitions(config=None, fast=False, **fields): fields override IidTransitionsConfig().");
  add_transition_source(it);
  it.def_property_readonly("states", iid_view([](auto& g) -> IdVector { return g.states(); }),
                           "(N,) int32, read-only view.");
  it.def_property_readonly("actions", iid_view([](auto& g) -> IdVector { return g.actions(); }),
                           "(N,) int32, read-only view.");
  it.def_property_readonly("next_states",
                           iid_view([](auto& g) -> IdVector { return g.next_states(); }),
                           "(N,) int32, read-only view.");

  py::class_<PyIdentityTransitions> idt(m, "IdentityTransitions",
                                        "IID transitions with the identity target (s, a).");
  idt.def(py::init([](std::optional<IidTransitionsConfig> cfg, bool fast, const py::kwargs& kw) {
            return std::make_unique<PyIdentityTransitions>(fast, FromSource{},
                                                           config_from(cfg, kw));
          }),
          py::arg("config") = py::none(), py::arg("fast") = false,
          "IdentityTransitions(config=None, fast=False, **fields): inputs from "
          "IidTransitions(config).");
  add_transition_source(idt);
  add_transition_targets(idt);

  py::class_<PyMappingTransitions> mt(m, "MappingTransitions",
                                      "IID transitions with the target pair divmod(m[s A + a], A), "
                                      "m = make_pair_map(S, A, map_seed).");
  mt.def(py::init([](std::optional<IidTransitionsConfig> cfg, std::optional<std::uint32_t> map_seed,
                     bool fast, const py::kwargs& kw) {
           const IidTransitionsConfig c = config_from(cfg, kw);
           return std::make_unique<PyMappingTransitions>(fast, FromSource{}, c,
                                                         map_seed.value_or(c.seed));
         }),
         py::arg("config") = py::none(), py::arg("map_seed") = py::none(), py::arg("fast") = false,
         "MappingTransitions(config=None, map_seed=config.seed, fast=False, **fields), as "
         "`synthrl generate transitions --scheme mapping`.");
  add_transition_source(mt);
  add_transition_targets(mt);
  mt.def_property_readonly(
      "map",
      [](py::object self) {
        auto& w = self.cast<PyMappingTransitions&>();
        const auto& v =
            w.visit([](auto& g) -> const std::vector<std::int32_t>& { return g.map(); });
        return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
      },
      "The pair map m, (S A,) int32, a read-only view.");
  m.def(
      "make_pair_map",
      [](Index S, Index A, std::uint32_t seed) { return own(make_pair_map(S, A, seed)); },
      py::arg("states"), py::arg("actions"), py::arg("seed"),
      "RandomState(seed).permutation(states * actions) as int32.");

  py::class_<IndexTables>(
      m, "IndexTables",
      "The fixed random vectors of every state and action id (RandomState(seed)).")
      .def(py::init<Index, Index, Index, Index, std::uint32_t>(), py::arg("states"),
           py::arg("actions"), py::arg("state_dim"), py::arg("action_dim"), py::arg("seed") = 0,
           "Tables (states, state_dim) and (actions, action_dim), the state table drawn first.")
      .def_property_readonly(
          "states",
          [](py::object self) {
            const auto& t = self.cast<const IndexTables&>().states();
            return view(t.data(), {t.rows(), t.cols()}, self);
          },
          "(S, dS) float32, a read-only view.")
      .def_property_readonly(
          "actions",
          [](py::object self) {
            const auto& t = self.cast<const IndexTables&>().actions();
            return view(t.data(), {t.rows(), t.cols()}, self);
          },
          "(A, dA) float32, a read-only view.")
      .def(
          "state_vectors",
          [](const IndexTables& t, const Ids& ids) {
            Mat<float> out;
            t.state_vectors(span_of(ids), out);
            return own(std::move(out));
          },
          py::arg("ids"), "Rows of the state table, (N, dS) float32.")
      .def(
          "action_vectors",
          [](const IndexTables& t, const Ids& ids) {
            Mat<float> out;
            t.action_vectors(span_of(ids), out);
            return own(std::move(out));
          },
          py::arg("ids"), "Rows of the action table, (N, dA) float32.")
      .def(
          "pair_vectors",
          [](const IndexTables& t, const Ids& s, const Ids& a) {
            Mat<float> out;
            t.pair_vectors(span_of(s), span_of(a), out);
            return own(std::move(out));
          },
          py::arg("states"), py::arg("actions"),
          "concat(S_vec[s], A_vec[a]) per row, (N, dS + dA).");
}

void bind_floors(py::module_& m) {
  py::class_<FloorLimits> fl(m, "FloorLimits", "Size limits of the floor computations.");
  fl.def_readwrite("max_row_entries", &FloorLimits::max_row_entries, "V^(n+1) doubles held")
      .def_readwrite("max_direct_contexts", &FloorLimits::max_direct_contexts, "GTH up to here")
      .def_readwrite("power_tolerance", &FloorLimits::power_tolerance, "power-iteration stop")
      .def_readwrite("max_power_iterations", &FloorLimits::max_power_iterations,
                     "power-iteration budget");
  add_config_methods(fl);

  py::class_<NextTokenFloor>(m, "NextTokenFloor",
                             "Floor of the next-token loss (synthetic/next_token_floor.hpp).")
      .def_readonly("loss", &NextTokenFloor::loss, "L*, nats")
      .def_readonly("unigram_loss", &NextTokenFloor::unigram_loss,
                    "H(q), the best context-free loss")
      .def_property_readonly(
          "position_entropy",
          [](py::object self) {
            const auto& v = self.cast<const NextTokenFloor&>().position_entropy;
            return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
          },
          "e_{t+1}, t = 0..L-2, (L-1,) float64");
  py::class_<ChainStationary>(m, "ChainStationary", "Stationary quantities of a Markov chain.")
      .def_property_readonly(
          "distribution",
          [](py::object self) {
            const auto& v = self.cast<const ChainStationary&>().distribution;
            return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
          },
          "pi over the V^n contexts")
      .def_readonly("entropy_rate", &ChainStationary::entropy_rate, "nats per token")
      .def_readonly("marginal_entropy", &ChainStationary::marginal_entropy, "H(pi_1)")
      .def_readonly("residual", &ChainStationary::residual, "||pi T - pi||_1");
  py::class_<DynamicsFloor>(m, "DynamicsFloor",
                            "Per-critic floor of forward-dynamics pre-training.")
      .def_readonly("floor", &DynamicsFloor::floor, "the least expected loss of any predictor")
      .def_readonly("constant_loss", &DynamicsFloor::constant_loss,
                    "the best constant predictor's loss")
      .def_readonly("weight", &DynamicsFloor::weight, "W, the total weight");

  m.def(
      "next_token_floor",
      [](PyMarkovChain& chain, std::optional<Index> length, const FloorLimits& limits) {
        return chain.visit(
            [&](auto& g) { return next_token_floor(g, length.value_or(g.length()), limits); });
      },
      py::arg("chain"), py::arg("length") = py::none(), py::arg("limits") = FloorLimits{},
      "The expected floor of the next-token loss over sequences of `length` (default: the "
      "chain's) tokens: NextTokenFloor(loss, unigram_loss, position_entropy).");
  m.def(
      "stationary_entropy",
      [](PyMarkovChain& chain, const FloorLimits& limits) {
        return chain.visit([&](auto& g) { return stationary_entropy(g, limits); });
      },
      py::arg("chain"), py::arg("limits") = FloorLimits{},
      "Stationary distribution, entropy rate and marginal entropy of the chain.");
  m.def(
      "forward_dynamics_floor",
      [](PyMdp& mdp, const Floats& state_vectors, std::optional<Ids> states,
         std::optional<Ids> actions,
         std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> weights) {
        const Mat<float> phi = matrix_of(state_vectors, "forward_dynamics_floor", "state_vectors");
        return mdp.visit([&](auto& g) {
          if (weights)
            return forward_dynamics_floor(
                g, phi,
                std::span<const double>(weights->data(),
                                        static_cast<std::size_t>(weights->size())));
          if (!states || !actions)
            throw InvalidArgument(
                "forward_dynamics_floor: states and actions (got none, expected "
                "both, or weights)");
          return forward_dynamics_floor(g, phi, span_of(*states), span_of(*actions));
        });
      },
      py::arg("mdp"), py::arg("state_vectors"), py::arg("states") = py::none(),
      py::arg("actions") = py::none(), py::arg("weights") = py::none(),
      "Per-critic floor of forward-dynamics pre-training with the (s, a) counts of states/actions "
      "(or pair weights (S A,)) and state vectors (S, dS), e.g. IndexTables.states.");
  m.def(
      "empirical_forward_dynamics_floor",
      [](const Floats& state_vectors, Index actions, const Ids& s, const Ids& a, const Ids& s2) {
        return empirical_forward_dynamics_floor(
            matrix_of(state_vectors, "empirical_forward_dynamics_floor", "state_vectors"), actions,
            span_of(s), span_of(a), span_of(s2));
      },
      py::arg("state_vectors"), py::arg("actions"), py::arg("states"), py::arg("action_ids"),
      py::arg("next_states"), "The floor of a data set itself (s' frequencies per pair).");
  m.def(
      "pair_counts",
      [](const Ids& s, const Ids& a, Index S, Index A) {
        return own(pair_counts(span_of(s), span_of(a), S, A));
      },
      py::arg("states"), py::arg("actions"), py::arg("state_count"), py::arg("action_count"),
      "Counts of each (s, a) pair, index s A + a, (S A,) float64.");
}

}  // namespace

void bind_benchmark(py::module_& m) {
  m.def(
      "time_markov_chain",
      [](const MarkovChainConfig& cfg, bool fast, Index iterations) {
        PyMarkovChain chain(fast, cfg);
        TokenMat out(cfg.batch, cfg.length);
        py::gil_scoped_release free;
        const auto t0 = std::chrono::steady_clock::now();
        chain.visit([&](auto& g) {
          for (Index i = 0; i < iterations; ++i) g.generate_iteration(i, out);
        });
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("config"), py::arg("fast") = false, py::arg("iterations") = 1,
      "Seconds of a C++ loop of generate_iteration(0..iterations-1) into one buffer (the loop "
      "of bench_synthetic's BM_MarkovChain), the C++ side of benchmarks/python_tokens.py.");
}

void bind_random(py::module_& m) { bind_rngs(m); }

void bind_synthetic(py::module_& m) {
  bind_token_generators(m);
  bind_transition_generators(m);
  bind_floors(m);
  bind_benchmark(m);
}

}  // namespace synthrl::python
