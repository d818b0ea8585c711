// `synthrl generate tokens|transitions`: synthetic pre-training data (docs/cli.md "generate").
// The generators live in include/synthrl/synthetic/; this file only parses flags, checks them,
// pulls batches from a generator and streams them to a CSV or HDF5 file written atomically.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/io/progress.hpp"
#include "synthrl/synthetic/csv_io.hpp"
#include "synthrl/synthetic/iid_tokens.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/synthetic/mdp.hpp"
#include "synthrl/synthetic/token_tasks.hpp"
#include "synthrl/synthetic/transitions.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/synthetic/hdf5_io.hpp"
#endif

namespace {
using synthrl::Index;
using synthrl::InvalidArgument;
using synthrl::TokenMat;

[[noreturn]] void bad(const std::string& flag, const std::string& got,
                      const std::string& expected) {
  throw InvalidArgument("generate: " + flag + " (got " + got + ", expected " + expected + ")");
}

enum class Format { csv, hdf5 };

Format format_of(const std::string& path) {
  auto ends = [&](const std::string& s) {
    return path.size() >= s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0;
  };
  if (ends(".csv")) return Format::csv;
  if (ends(".h5") || ends(".hdf5")) {
#ifdef SYNTHRL_HAVE_HDF5
    return Format::hdf5;
#else
    bad("--out", "'" + path + "'", "a .csv file (this build has no HDF5)");
#endif
  }
  bad("--out", "'" + path + "'", "a file name ending in .csv, .h5 or .hdf5");
}

/// Fails early (exit 2) when the output cannot be created; leaves nothing behind.
void check_writable(const std::string& path) {
  try {
    synthrl::AtomicFile probe(path);
  } catch (const synthrl::IoError& e) {
    bad("--out", "'" + path + "'", "a writable path: " + std::string(e.what()));
  }
}

double parse_temperature(const std::string& flag, const std::string& s, bool allow_inf) {
  char* end = nullptr;
  const double t = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || std::isnan(t) || !(t > 0) || (!allow_inf && std::isinf(t)))
    bad(flag, "'" + s + "'", allow_inf ? "a number > 0 or inf" : "a finite number > 0");
  return t;
}

void check_memory(double bytes, const std::string& what) {
  const double pages = static_cast<double>(::sysconf(_SC_PHYS_PAGES));
  const double page = static_cast<double>(::sysconf(_SC_PAGE_SIZE));
  if (pages > 0 && page > 0 && bytes > 0.5 * pages * page)
    bad(what, std::to_string(static_cast<long long>(bytes / 1e6)) + " MB in memory",
        "at most half the RAM for an HDF5 file (write .csv instead, which streams)");
}

int default_threads() {
  const unsigned h = std::thread::hardware_concurrency();
  return h == 0 ? 1 : static_cast<int>(h);
}

struct TokenOpts {
  std::string scheme, out;
  Index states = 0, order = 1, length = 0, sequences = 0, streams = 8, batch = 256;
  Index target_states = 0;
  std::string temperature = "1";
  std::uint64_t seed = 666;
  bool fast = false;
  int threads = default_threads();
  Index cache_mb = 1024;
};

struct TransitionOpts {
  std::string scheme, out, start = "fixed";
  Index states = 0, actions = 0, trajectories = 0, length = 0, state_dim = 0, action_dim = 0;
  std::string temperature = "1", policy_temperature, transition_temperature;
  std::uint64_t seed = 0;
  bool fast = false;
  int threads = default_threads();
  Index cache_mb = 1024;
};

constexpr Index kI32 = std::numeric_limits<std::int32_t>::max();

// ---------------------------------------------------------------------------------------------
// tokens
// ---------------------------------------------------------------------------------------------
template <class Source>
void emit_tokens(Source& src, const TokenOpts& o, bool targets, Format fmt,
                 const std::vector<synthrl::DataAttribute>& attrs,
                 const synthrl::app::Context& ctx) {
  (void)attrs;
  const auto t0 = std::chrono::steady_clock::now();
  synthrl::ProgressBar bar("generate tokens", o.sequences, !ctx.quiet);
  const Index chunk = std::min(o.batch, o.sequences);
  TokenMat x(chunk, o.length), y(targets ? chunk : 0, o.length);
  std::optional<synthrl::CsvSink> csv;
  TokenMat all_x, all_y;
  if (fmt == Format::csv)
    csv.emplace(o.out);
  else {
    all_x.resize(o.sequences, o.length);
    if (targets) all_y.resize(o.sequences, o.length);
  }
  for (Index done = 0; done < o.sequences;) {
    const Index n = std::min(chunk, o.sequences - done);
    auto xb = x.topRows(n);
    if constexpr (synthrl::TargetTokenSource<Source>) {
      auto yb = y.topRows(n);
      src.next(xb, yb);
    } else {
      src.next(xb);
    }
    if (csv) {
      for (Index r = 0; r < n; ++r) {
        csv->line(&x(r, 0), o.length);
        if (targets) csv->line(&y(r, 0), o.length);
      }
    } else {
      all_x.middleRows(done, n) = x.topRows(n);
      if (targets) all_y.middleRows(done, n) = y.topRows(n);
    }
    done += n;
    bar.update(done);
  }
  if (csv) csv->commit();
#ifdef SYNTHRL_HAVE_HDF5
  else
    synthrl::write_token_hdf5(o.out, all_x, all_y, attrs);
#endif
  bar.finish();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctx.emit({{"rows", o.sequences},
            {"seconds", s},
            {"rows_per_second", s > 0 ? static_cast<double>(o.sequences) / s : 0.0}});
}

void run_tokens(const TokenOpts& o, const synthrl::app::Context& ctx) {
  if (o.scheme != "mc" && o.scheme != "iid" && o.scheme != "identity" && o.scheme != "mapping")
    bad("--scheme", "'" + o.scheme + "'", "mc, iid, identity or mapping");
  if (o.states < 1 || o.states > kI32) bad("--states", std::to_string(o.states), "in [1, 2^31-1]");
  // An n-step chain keeps n tokens of context per stream: beyond 2^16 nothing is sensible, and
  // sizes computed from n would overflow.
  if (o.order < 1 || o.order > 65536) bad("--order", std::to_string(o.order), "in [1, 65536]");
  const double tau = parse_temperature("--temperature", o.temperature, false);
  if (o.length < 1 || o.length > kI32) bad("--length", std::to_string(o.length), "in [1, 2^31-1]");
  if (o.sequences < 1 || o.sequences > kI32)
    bad("--sequences", std::to_string(o.sequences), "in [1, 2^31-1]");
  if (o.streams < 1 || o.streams > kI32)
    bad("--streams", std::to_string(o.streams), "in [1, 2^31-1]");
  if (o.batch < 1 || o.batch % o.streams != 0)
    bad("--batch", std::to_string(o.batch),
        "a positive multiple of --streams (" + std::to_string(o.streams) + ")");
  if (o.threads < 1) bad("--threads", std::to_string(o.threads), ">= 1");
  if (o.cache_mb < 1) bad("--cache-mb", std::to_string(o.cache_mb), ">= 1");
  const Index v2 = o.target_states == 0 ? o.states : o.target_states;
  if (o.scheme == "mapping" && (v2 < o.states || v2 > kI32))
    bad("--target-states", std::to_string(v2), ">= --states (" + std::to_string(o.states) + ")");
  if (static_cast<double>(o.batch) * static_cast<double>(o.length) > 4e9)
    bad("--batch", std::to_string(o.batch), "batch * length <= 4e9 tokens in memory");
  const Format fmt = format_of(o.out);
  const bool targets = o.scheme == "identity" || o.scheme == "mapping";
  if (fmt == Format::hdf5)
    check_memory(
        static_cast<double>(o.sequences) * static_cast<double>(o.length) * 4.0 * (targets ? 2 : 1),
        "--sequences");
  check_writable(o.out);

  std::vector<synthrl::DataAttribute> attrs = {{"kind", std::string("tokens")},
                                               {"scheme", o.scheme},
                                               {"sampling", std::string(o.fast ? "fast" : "exact")},
                                               {"states", std::int64_t{o.states}},
                                               {"length", std::int64_t{o.length}},
                                               {"sequences", std::int64_t{o.sequences}},
                                               {"streams", std::int64_t{o.streams}},
                                               {"batch", std::int64_t{o.batch}},
                                               {"seed", static_cast<std::int64_t>(o.seed)}};
  if (o.scheme == "mc") {
    attrs.push_back({"order", std::int64_t{o.order}});
    attrs.push_back({"temperature", tau});
  }
  if (targets)
    attrs.push_back({"target_states", std::int64_t{o.scheme == "mapping" ? v2 : o.states}});
  if (o.scheme == "mapping") attrs.push_back({"map_seed", static_cast<std::int64_t>(o.seed)});

  auto with_policy = [&](auto policy) {
    using P = decltype(policy);
    if (o.scheme == "mc") {
      synthrl::MarkovChainConfig c;
      c.states = o.states;
      c.order = o.order;
      c.temperature = tau;
      c.seed = o.seed;
      c.length = o.length;
      c.batch = o.batch;
      c.streams = o.streams;
      c.threads = o.threads;
      c.cache_bytes = static_cast<std::size_t>(o.cache_mb) << 20;
      synthrl::MarkovChain<P> src(c);
      emit_tokens(src, o, false, fmt, attrs, ctx);
      return;
    }
    synthrl::IidTokensConfig c;
    c.states = o.states;
    c.length = o.length;
    c.batch = o.batch;
    c.streams = o.streams;
    c.seed = o.seed;
    c.threads = o.threads;
    synthrl::IidTokens<P> iid(c);
    if (o.scheme == "iid") {
      emit_tokens(iid, o, false, fmt, attrs, ctx);
    } else if (o.scheme == "identity") {
      synthrl::IdentityTask<synthrl::IidTokens<P>> src(std::move(iid));
      emit_tokens(src, o, true, fmt, attrs, ctx);
    } else {
      synthrl::MappingTask<synthrl::IidTokens<P>> src(std::move(iid), v2,
                                                      static_cast<std::uint32_t>(o.seed));
      emit_tokens(src, o, true, fmt, attrs, ctx);
    }
  };
  if (o.fast)
    with_policy(synthrl::FastSampling{});
  else
    with_policy(synthrl::ExactSampling{});
}

// ---------------------------------------------------------------------------------------------
// transitions
// ---------------------------------------------------------------------------------------------
void run_transitions(const TransitionOpts& o, const synthrl::app::Context& ctx) {
  if (o.scheme != "mdp" && o.scheme != "iid" && o.scheme != "identity" && o.scheme != "mapping")
    bad("--scheme", "'" + o.scheme + "'", "mdp, iid, identity or mapping");
  if (o.states < 1 || o.states > kI32) bad("--states", std::to_string(o.states), "in [1, 2^31-1]");
  if (o.actions < 1 || o.actions > kI32)
    bad("--actions", std::to_string(o.actions), "in [1, 2^31-1]");
  if (o.trajectories < 1) bad("--trajectories", std::to_string(o.trajectories), ">= 1");
  if (o.length < 1) bad("--length", std::to_string(o.length), ">= 1");
  if (static_cast<double>(o.trajectories) * static_cast<double>(o.length) >
      static_cast<double>(kI32))
    bad("--trajectories x --length",
        std::to_string(o.trajectories) + " x " + std::to_string(o.length), "at most 2^31-1 steps");
  if (o.start != "fixed" && o.start != "random")
    bad("--start", "'" + o.start + "'", "fixed or random");
  if ((o.state_dim == 0) != (o.action_dim == 0) || o.state_dim < 0 || o.action_dim < 0)
    bad("--state-dim/--action-dim",
        std::to_string(o.state_dim) + "/" + std::to_string(o.action_dim),
        "both given and >= 1, or neither");
  if (o.threads < 1) bad("--threads", std::to_string(o.threads), ">= 1");
  if (o.cache_mb < 1) bad("--cache-mb", std::to_string(o.cache_mb), ">= 1");
  if (o.seed > 0xFFFFFFFFull) bad("--seed", std::to_string(o.seed), "< 2^32 (a numpy seed)");
  const double pt =
      parse_temperature("--policy-temperature",
                        o.policy_temperature.empty() ? o.temperature : o.policy_temperature, true);
  const double tt = parse_temperature(
      "--transition-temperature",
      o.transition_temperature.empty() ? o.temperature : o.transition_temperature, true);
  const Format fmt = format_of(o.out);
  const bool vectors = o.state_dim > 0;
  if (vectors && fmt == Format::csv)
    bad("--state-dim", std::to_string(o.state_dim), "an .h5 output (CSV stores ids only)");
  const Index N = o.trajectories * o.length;
  const bool targets = o.scheme == "identity" || o.scheme == "mapping";
  if (fmt == Format::hdf5)
    check_memory(static_cast<double>(N) *
                     (20.0 + (vectors ? 4.0 * (3 * o.state_dim + 2 * o.action_dim) : 0.0)),
                 "--trajectories");

  synthrl::MdpConfig mc;
  mc.states = o.states;
  mc.actions = o.actions;
  mc.policy_temperature = pt;
  mc.transition_temperature = tt;
  mc.trajectories = o.trajectories;
  mc.length = o.length;
  mc.start = o.start == "fixed" ? synthrl::MdpStart::fixed : synthrl::MdpStart::random;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.cache_bytes = static_cast<std::size_t>(o.cache_mb) << 20;
  if (o.scheme == "mdp") synthrl::detail::validate(mc, "generate transitions");
  check_writable(o.out);

  const auto t0 = std::chrono::steady_clock::now();
  synthrl::ProgressBar bar("generate transitions", N, !ctx.quiet);
  std::vector<std::int32_t> s(static_cast<std::size_t>(N)), a(s.size()), s2(s.size()), ts, ta;
  auto fill = [&](auto policy) {
    using P = decltype(policy);
    if (o.scheme == "mdp") {
      synthrl::SyntheticMdp<P> mdp(mc);
      const Index step = std::max<Index>(1, std::min<Index>(o.trajectories, 16 * o.threads));
      for (Index j = 0; j < o.trajectories; j += step) {
        const Index n = std::min(step, o.trajectories - j);
        const auto off = static_cast<std::size_t>(j * o.length);
        const auto len = static_cast<std::size_t>(n * o.length);
        mdp.generate(j, n, std::span(s).subspan(off, len), std::span(a).subspan(off, len),
                     std::span(s2).subspan(off, len));
        bar.update((j + n) * o.length);
      }
      return;
    }
    synthrl::IidTransitionsConfig c;
    c.states = o.states;
    c.actions = o.actions;
    c.count = N;
    c.seed = static_cast<std::uint32_t>(o.seed);
    synthrl::IidTransitions<P> iid(c);
    if (o.scheme == "iid") {
      iid.next(s, a, s2);
    } else {
      ts.resize(s.size());
      ta.resize(s.size());
      if (o.scheme == "identity") {
        synthrl::IdentityTransitions<synthrl::IidTransitions<P>> src(std::move(iid));
        src.next(s, a, s2);
        src.targets(s, a, ts, ta);
      } else {
        synthrl::MappingTransitions<synthrl::IidTransitions<P>> src(
            std::move(iid), static_cast<std::uint32_t>(o.seed));
        src.next(s, a, s2);
        src.targets(s, a, ts, ta);
      }
    }
    bar.update(N);
  };
  if (o.fast)
    fill(synthrl::FastSampling{});
  else
    fill(synthrl::ExactSampling{});

  if (fmt == Format::csv) {
    synthrl::CsvSink csv(o.out);
    csv.text(targets ? "trajectory,step,state,action,next_state,target_state,target_action\n"
                     : "trajectory,step,state,action,next_state\n");
    std::int32_t row[7];
    for (Index i = 0; i < N; ++i) {
      const auto k = static_cast<std::size_t>(i);
      row[0] = static_cast<std::int32_t>(i / o.length);
      row[1] = static_cast<std::int32_t>(i % o.length);
      row[2] = s[k];
      row[3] = a[k];
      row[4] = s2[k];
      if (targets) {
        row[5] = ts[k];
        row[6] = ta[k];
      }
      csv.line(row, targets ? 7 : 5);
    }
    csv.commit();
  } else {
#ifdef SYNTHRL_HAVE_HDF5
    std::vector<synthrl::DataAttribute> attrs = {
        {"kind", std::string("transitions")},
        {"scheme", o.scheme},
        {"sampling", std::string(o.fast ? "fast" : "exact")},
        {"states", std::int64_t{o.states}},
        {"actions", std::int64_t{o.actions}},
        {"trajectories", std::int64_t{o.trajectories}},
        {"length", std::int64_t{o.length}},
        {"seed", static_cast<std::int64_t>(o.seed)}};
    if (o.scheme == "mdp") {
      attrs.push_back({"policy_temperature", pt});
      attrs.push_back({"transition_temperature", tt});
      attrs.push_back({"start", o.start});
    }
    synthrl::TransitionArrays arr{s, a, s2, ts, ta};
    std::optional<synthrl::IndexTables> tables;
    synthrl::Mat<float> obs, act, nobs, tgt;
    if (vectors) {
      attrs.push_back({"state_dim", std::int64_t{o.state_dim}});
      attrs.push_back({"action_dim", std::int64_t{o.action_dim}});
      attrs.push_back({"table_seed", std::int64_t{0}});
      tables.emplace(o.states, o.actions, o.state_dim, o.action_dim, 0);
      tables->state_vectors(s, obs);
      tables->action_vectors(a, act);
      tables->state_vectors(s2, nobs);
      arr.observations = &obs;
      arr.actions_vec = &act;
      arr.next_observations = &nobs;
      if (targets) {
        tables->pair_vectors(ts, ta, tgt);
        arr.targets = &tgt;
      }
    }
    synthrl::write_transition_hdf5(o.out, arr, attrs);
#endif
  }
  bar.finish();
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctx.emit({{"rows", N},
            {"seconds", sec},
            {"rows_per_second", sec > 0 ? static_cast<double>(N) / sec : 0.0}});
}

void setup(CLI::App& parent, synthrl::app::Context& ctx) {
  auto* gen =
      parent.add_subcommand("generate", "Synthetic pre-training data (tokens or transitions)");
  gen->require_subcommand(1, 1);

  static TokenOpts to;
  auto* tok = gen->add_subcommand("tokens", "Token sequences for GPT/DT pre-training");
  tok->add_option("--scheme", to.scheme, "mc | iid | identity | mapping")->required();
  tok->add_option("--states", to.states, "Vocabulary size V")->required();
  tok->add_option("--order", to.order, "Markov-chain order n")->default_val(1);
  tok->add_option("--temperature", to.temperature, "Softmax temperature (> 0)")->default_val("1");
  tok->add_option("--length", to.length, "Tokens per sequence L")->required();
  tok->add_option("--sequences", to.sequences, "Number of sequences N")->required();
  tok->add_option("--streams", to.streams, "Reference worker streams W (the data depend on it)")
      ->default_val(8);
  tok->add_option("--batch", to.batch, "Sequences per iteration (a multiple of --streams)")
      ->default_val(256);
  tok->add_option("--seed", to.seed, "Seed S0")->default_val(666);
  tok->add_option("--target-states", to.target_states,
                  "Target vocabulary of the mapping task (default V)");
  tok->add_option("--out", to.out, "Output file (.csv or .h5)")->required();
  tok->add_flag("--fast", to.fast, "Fast sampling (same distributions, not the reference bits)");
  tok->add_option("--threads", to.threads, "Worker threads (output does not depend on it)");
  tok->add_option("--cache-mb", to.cache_mb, "Memory budget of the transition rows (MB)")
      ->default_val(1024);
  tok->callback([&ctx] { run_tokens(to, ctx); });

  static TransitionOpts tr;
  auto* trn =
      gen->add_subcommand("transitions", "(state, action, next state) data for CQL pre-training");
  trn->add_option("--scheme", tr.scheme, "mdp | iid | identity | mapping")->required();
  trn->add_option("--states", tr.states, "Number of states S")->required();
  trn->add_option("--actions", tr.actions, "Number of actions A")->required();
  auto* t1 = trn->add_option("--temperature", tr.temperature, "Both temperatures (> 0 or inf)")
                 ->default_val("1");
  auto* t2 = trn->add_option("--policy-temperature", tr.policy_temperature, "Policy temperature");
  auto* t3 = trn->add_option("--transition-temperature", tr.transition_temperature,
                             "Transition temperature");
  t1->excludes(t2);
  t1->excludes(t3);
  trn->add_option("--trajectories", tr.trajectories, "Number of trajectories J")->required();
  trn->add_option("--length", tr.length, "Steps per trajectory T")->required();
  trn->add_option("--start", tr.start, "fixed | random start state")->default_val("fixed");
  trn->add_option("--seed", tr.seed, "Seed of the iid/mapping data and of --fast")->default_val(0);
  trn->add_option("--state-dim", tr.state_dim, "Dimension of the state vectors (HDF5 output)");
  trn->add_option("--action-dim", tr.action_dim, "Dimension of the action vectors (HDF5 output)");
  trn->add_option("--out", tr.out, "Output file (.csv or .h5)")->required();
  trn->add_flag("--fast", tr.fast, "Fast sampling (same distributions, not the reference bits)");
  trn->add_option("--threads", tr.threads, "Worker threads (output does not depend on it)");
  trn->add_option("--cache-mb", tr.cache_mb, "Memory budget of the cached rows (MB)")
      ->default_val(1024);
  trn->callback([&ctx] { run_transitions(tr, ctx); });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(generate, setup)
