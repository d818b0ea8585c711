// `synthrl analyze`: the paper's weight and feature analysis (appendix "Analysis of how
// Pre-training Effects DT Weights and Features") for CQL and DT runs.
//
//   --after   a fine-tuned run (train cql / train dt)
//   --before  another run of the same architecture, the pre-training checkpoint the run started
//             from (pretrain cql / pretrain gpt: only the tensors it shares with the fine-tuned
//             model, after the trainers' transfer mapping), or `init`: the run's own random
//             initial weights, rebuilt from its seed (RI vs FT)
//   weights:  cosine per layer (CQL: fc0, fc1, heads of each network; DT: per GPT block, ln_f,
//             embeddings), and over all shared tensors
//   features: with --dataset, the mean over sampled rows of cos(h_before(x), h_after(x)) for the
//             output of every hidden layer: CQL critics on (s, a) and the actor on s; DT at
//             every state token after each block and after ln_f (the features before the head)
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/eval/similarity.hpp"
#ifdef SYNTHRL_HAVE_HDF5
#include "gnuplot.hpp"
#include "synthrl/algo/cql/trainer.hpp"
#include "synthrl/data/format.hpp"
#include "synthrl/io/atomic_file.hpp"
#include "synthrl/nn/mlp.hpp"
#include "synthrl/run/load_run.hpp"
#endif

namespace {
using namespace synthrl;

struct AnalyzeArgs {
  std::string before, after, dataset, env, format = "markdown", plot, group = "auto";
  Index samples = 256;
};

/// One table row: a layer with its weight cosine and (optionally) its feature cosine.
struct Row {
  std::string name;
  std::size_t tensors = 0;
  Index params = 0;
  double weight = std::nan(""), feature = std::nan("");
};

#ifdef SYNTHRL_HAVE_HDF5
// Every parameter of the named modules of a CQL learner, as "<module>.<param>".
std::vector<ParamRef<float>> cql_params(CqlLearner<float>& L,
                                        const std::vector<std::string>& scope) {
  std::vector<ParamRef<float>> out;
  L.visit_modules([&](std::string_view name, auto& m) {
    if (std::find(scope.begin(), scope.end(), std::string(name)) == scope.end()) return;
    const std::string pre = std::string(name) + ".";
    m.visit_params([&](std::string_view pname, auto& value, auto& grad) {
      out.push_back(
          {pre + std::string(pname), value.data(), grad.data(), value.rows(), value.cols()});
    });
  });
  return out;
}

// Post-ReLU outputs h_k (N, H_k) of the hidden layers "<net>.fc<k>" of the CQL networks in
// `scope`, on obs (the actor, "policy") or x = concat(obs, act) (the critics): the reference MLP
// (nn/mlp.hpp) run with each network's parameters.
std::map<std::string, std::vector<Mat<float>>> cql_hidden(CqlLearner<float>& L,
                                                          const std::vector<std::string>& scope,
                                                          const Mat<float>& obs,
                                                          const Mat<float>& x) {
  std::map<std::string, std::vector<Mat<float>>> out;
  L.visit_modules([&](std::string_view name, auto& m) {
    if constexpr (requires { m.net(); }) {
      if (std::find(scope.begin(), scope.end(), std::string(name)) == scope.end()) return;
      const auto& net = m.net();
      std::vector<Linear<float>> layers;
      for (std::size_t k = 0; k <= net.num_hidden(); ++k) layers.push_back(net.layer(k));
      Mlp<float> mlp(std::move(layers));
      mlp.forward_features(name == "policy" ? obs : x);
      std::vector<Mat<float>>& h = out[std::string(name)];
      for (std::size_t k = 0; k < mlp.num_hidden(); ++k) h.push_back(mlp.hidden(k));
    }
  });
  return out;
}

// Feature cosines of the CQL networks in `scope` on `samples` evenly spaced dataset rows.
std::map<std::string, double> cql_features(CqlLearner<float>& before, CqlLearner<float>& after,
                                           const CqlConfig& cfg,
                                           const std::vector<std::string>& scope,
                                           const std::string& dataset, const std::string& env_name,
                                           Index samples, Index& rows_used) {
  const Dataset ds = load_dataset(dataset);
  const AnyEnv env = make_env(env_name);
  const CqlData<float> data = make_cql_data<float>(ds, env.action_low(), env.action_high(), cfg);
  const Index M = data.size(), n = std::min(samples, M);
  rows_used = n;
  Mat<float> obs(n, cfg.obs_dim), x(n, cfg.obs_dim + cfg.act_dim);
  for (Index i = 0; i < n; ++i) {
    const Index k = i * M / n;
    obs.row(i) = data.obs.row(k);
    x.row(i) << data.obs.row(k), data.act.row(k);
  }
  std::map<std::string, double> out;
  const auto hb = cql_hidden(before, scope, obs, x), ha = cql_hidden(after, scope, obs, x);
  for (const auto& [name, h] : ha)
    for (std::size_t k = 0; k < h.size(); ++k)
      out[name + ".fc" + std::to_string(k)] = mean_row_cosine<float>(hb.at(name)[k], h[k]);
  return out;
}

// The state-token features of a DT after every block and after ln_f, for the real (unpadded)
// steps of `b`: out[l] (n, C), l < L blocks, out[L] = ln_f.
template <class Model>
std::vector<Mat<float>> dt_features(Model& m, const DtBatch<float>& b) {
  m.eval();
  const Index B = b.B, K = b.K, C = m.config().gpt.n_embd;
  const Index layers = m.config().gpt.n_layer;
  TokenMat mask3(B, 3 * K);
  for (Index i = 0; i < B * K; ++i)
    for (Index j = 0; j < 3; ++j) mask3.data()[3 * i + j] = b.mask(i) != 0.0f ? 1 : 0;
  std::vector<Index> rows;
  for (Index i = 0; i < B * K; ++i)
    if (b.mask(i) != 0.0f) rows.push_back(3 * i + 1);
  auto pick = [&](const Mat<float>& h) {
    Mat<float> o(static_cast<Index>(rows.size()), C);
    for (std::size_t r = 0; r < rows.size(); ++r) o.row(static_cast<Index>(r)) = h.row(rows[r]);
    return o;
  };
  std::vector<Mat<float>> out;
  const Mat<float> x = m.tokens().forward(b);
  const Mat<float>* h = &x;
  for (Index l = 0; l < layers; ++l) {
    h = &m.transformer().block(static_cast<std::size_t>(l)).forward(*h, B, 3 * K, mask3);
    out.push_back(pick(*h));
  }
  out.push_back(pick(m.transformer().ln_f().forward(*h)));
  return out;
}

// Feature cosines of two DT models on `samples` windows starting at evenly spaced steps.
template <class MA, class MB>
std::map<std::string, double> dt_feature_cosines(MA& before, MB& after,
                                                 const DtTrajectories<float>& data, Index context,
                                                 Index samples) {
  const Index layers = after.config().gpt.n_layer;
  require(before.config().gpt.n_layer == layers, "analyze", "--before layers",
          before.config().gpt.n_layer, layers);
  std::vector<FeatureSimilarity> acc(static_cast<std::size_t>(layers + 1));
  const Index N = data.size(), n = std::min(samples, N), chunk = 32;
  DtBatch<float> batch;
  for (Index w0 = 0; w0 < n; w0 += chunk) {
    const Index B = std::min(chunk, n - w0);
    batch.resize(B, context, data.state_dim(), data.act_dim());
    for (Index b = 0; b < B; ++b) fill_window(data, (w0 + b) * N / n, b, batch);
    const auto fa = dt_features(before, batch);
    const auto fb = dt_features(after, batch);
    for (std::size_t l = 0; l < fa.size(); ++l) acc[l].add<float>(fa[l], fb[l]);
  }
  std::map<std::string, double> out;
  for (Index l = 0; l < layers; ++l)
    out["transformer.h." + std::to_string(l)] = acc[static_cast<std::size_t>(l)].mean();
  out["transformer.ln_f"] = acc.back().mean();
  return out;
}

// DT weights are grouped per GPT block ("transformer.h.<i>"), everything else per layer.
std::string dt_block(std::string_view name) {
  constexpr std::string_view pre = "transformer.h.";
  if (name.substr(0, pre.size()) == pre) {
    const std::size_t dot = name.find('.', pre.size());
    return std::string(name.substr(0, dot));
  }
  return similarity_group_name(name, SimilarityGroup::kLayer);
}

struct Analysis {
  std::string kind;
  std::vector<Row> rows;
  double all = 0.0;
  Index shared_params = 0;
  std::vector<std::string> only_before, only_after;
  Index feature_rows = 0;
};

void fill_weights(Analysis& out, const std::vector<ParamRef<float>>& pb,
                  const std::vector<ParamRef<float>>& pa, const std::string& group, bool dt) {
  WeightComparison w;
  if (group == "tensor")
    w = weight_similarity(pb, pa, SimilarityGroup::kTensor);
  else if (group == "layer" || (group == "auto" && !dt))
    w = weight_similarity(pb, pa, SimilarityGroup::kLayer);
  else
    w = weight_similarity(pb, pa, [](std::string_view n) { return dt_block(n); });
  for (const auto& r : w.rows)
    out.rows.push_back({r.name, r.tensors, r.size, r.cosine, std::nan("")});
  const WeightComparison all = weight_similarity(pb, pa, SimilarityGroup::kAll);
  out.all = all.rows.at(0).cosine;
  out.shared_params = all.rows.at(0).size;
  out.only_before = w.only_before;
  out.only_after = w.only_after;
}

void add_features(Analysis& out, const std::map<std::string, double>& f) {
  for (const auto& [name, c] : f) {
    auto it = std::find_if(out.rows.begin(), out.rows.end(),
                           [&](const Row& r) { return r.name == name; });
    if (it != out.rows.end())
      it->feature = c;
    else
      out.rows.push_back({name, 0, 0, std::nan(""), c});
  }
}

Analysis analyze(const AnalyzeArgs& a) {
  const RunCheckpoint after = load_run(a.after, "--after");
  const bool init = a.before == "init";
  RunCheckpoint before;
  if (!init) before = load_run(a.before, "--before");
  Analysis out;
  const bool features = !a.dataset.empty();
  if (after.kind == RunKind::kCql) {
    out.kind = "cql";
    const CqlConfig cfg = cql_config_of(after);
    auto A = fresh_cql(cfg);
    load_cql_modules(after, *A);
    auto B = fresh_cql(cfg);
    std::vector<std::string> scope{"qf1", "qf2", "policy"};
    if (!init) {
      if (before.kind != RunKind::kCql && before.kind != RunKind::kCqlPretrain)
        fail<InvalidArgument>("analyze", "--before kind", run_kind_name(before.kind),
                              "cql, cql_pretrain or init (the --after run is CQL)");
      load_cql_modules(before, *B);
      if (before.kind == RunKind::kCqlPretrain) scope = {"qf1", "qf2"};
    } else {
      use_pretraining_init_critics(after, *B);
    }
    fill_weights(out, cql_params(*B, scope), cql_params(*A, scope), a.group, false);
    if (features) {
      const std::string env =
          a.env.empty() ? config_value_or<std::string>(after, "env", "") : a.env;
      add_features(out,
                   cql_features(*B, *A, cfg, scope, a.dataset, env, a.samples, out.feature_rows));
    }
    return out;
  }
  if (after.kind != RunKind::kDt)
    fail<InvalidArgument>("analyze", "--after kind", run_kind_name(after.kind),
                          "a fine-tuning run (train cql or train dt)");
  out.kind = "dt";
  AnyDt A = load_dt(after);
  AnyDt B = [&]() -> AnyDt {
    if (init) return fresh_dt(after, "", DtStart::kRandomInit);
    if (before.kind == RunKind::kGptPretrain)
      return fresh_dt(after, before.path, DtStart::kPretrained);
    if (before.kind == RunKind::kDt) return load_dt(before);
    fail<InvalidArgument>("analyze", "--before kind", run_kind_name(before.kind),
                          "dt, gpt_pretrain or init (the --after run is DT)");
  }();
  std::vector<ParamRef<float>> pa, pb;
  std::visit([&](auto& m) { pa = collect_params<float>(*m); }, A);
  std::visit([&](auto& m) { pb = collect_params<float>(*m); }, B);
  if (!init && before.kind == RunKind::kGptPretrain) {
    // Only what pre-training produced: the transformer and wpe (now the timestep table).
    std::erase_if(pb, [](const ParamRef<float>& p) {
      return p.name.rfind("transformer.", 0) != 0 && p.name.rfind("embed_timestep.", 0) != 0;
    });
  }
  fill_weights(out, pb, pa, a.group, true);
  if (features) {
    const DtTrajectories<float> data = dt_trajectories(after, a.dataset);
    const Index K = config_value<Index>(after, "context");
    std::visit(
        [&](auto& mb, auto& ma) {
          add_features(out, dt_feature_cosines(*mb, *ma, data, K, a.samples));
        },
        B, A);
    out.feature_rows = std::min(a.samples, data.size());
  }
  return out;
}

// Six decimals for tables and plots; `exact`: 17 significant digits (CSV, reads back exactly).
std::string num(double v, bool exact = false) {
  if (std::isnan(v)) return "";
  std::ostringstream os;
  if (exact)
    os.precision(17);
  else
    os << std::fixed << std::setprecision(6);
  os << v;
  return os.str();
}

std::string render(const Analysis& r, const std::string& format) {
  std::ostringstream os;
  if (format == "csv") {
    os << "layer,tensors,params,weight_cosine,feature_cosine\n";
    for (const Row& x : r.rows)
      os << x.name << "," << x.tensors << "," << x.params << "," << num(x.weight, true) << ","
         << num(x.feature, true) << "\n";
    os << "all,"
       << "," << r.shared_params << "," << num(r.all, true) << ",\n";
  } else if (format == "latex") {
    os << "\\begin{tabular}{lrr}\n\\toprule\nLayer & Weight cos. & Feature cos. \\\\\n\\midrule\n";
    auto tex = [](std::string s) {
      std::string o;
      for (char c : s) o += c == '_' ? std::string("\\_") : std::string(1, c);
      return o;
    };
    for (const Row& x : r.rows)
      os << tex(x.name) << " & " << (std::isnan(x.weight) ? "--" : num(x.weight)) << " & "
         << (std::isnan(x.feature) ? "--" : num(x.feature)) << " \\\\\n";
    os << "\\midrule\nall & " << num(r.all) << " & -- \\\\\n\\bottomrule\n\\end{tabular}\n";
  } else if (format == "json") {
    nlohmann::json j;
    j["kind"] = r.kind;
    j["all"] = r.all;
    j["shared_params"] = r.shared_params;
    j["only_before"] = r.only_before;
    j["only_after"] = r.only_after;
    j["feature_rows"] = r.feature_rows;
    j["rows"] = nlohmann::json::array();
    for (const Row& x : r.rows) {
      nlohmann::json e{{"layer", x.name}, {"tensors", x.tensors}, {"params", x.params}};
      e["weight_cosine"] =
          std::isnan(x.weight) ? nlohmann::json(nullptr) : nlohmann::json(x.weight);
      e["feature_cosine"] =
          std::isnan(x.feature) ? nlohmann::json(nullptr) : nlohmann::json(x.feature);
      j["rows"].push_back(e);
    }
    os << j.dump() << "\n";
  } else {
    os << "| layer | tensors | params | weight cosine | feature cosine "
          "|\n|---|---:|---:|---:|---:|\n";
    for (const Row& x : r.rows)
      os << "| " << x.name << " | " << x.tensors << " | " << x.params << " | "
         << (std::isnan(x.weight) ? "–" : num(x.weight)) << " | "
         << (std::isnan(x.feature) ? "–" : num(x.feature)) << " |\n";
    os << "| all | | " << r.shared_params << " | " << num(r.all) << " | |\n";
    auto list = [&](const char* what, const std::vector<std::string>& names) {
      if (names.empty()) return;
      os << "\nOnly in " << what << " (not compared):";
      for (const auto& n : names) os << " " << n;
      os << "\n";
    };
    list("--before", r.only_before);
    list("--after", r.only_after);
    if (r.feature_rows > 0)
      os << "\nFeatures over " << r.feature_rows << " sampled rows/windows.\n";
  }
  return os.str();
}

// The data file and script of `plot` in `dir`, then gnuplot.
void plot_into(const Analysis& r, const std::filesystem::path& out, const std::string& term,
               const std::filesystem::path& dir) {
  std::ostringstream dat;
  dat << "# layer weight_cosine feature_cosine\n";
  for (const Row& x : r.rows)
    dat << "\"" << x.name << "\" " << (std::isnan(x.weight) ? "-" : num(x.weight)) << " "
        << (std::isnan(x.feature) ? "-" : num(x.feature)) << "\n";
  write_file_atomic((dir / "analysis.dat").string(), dat.str());
  double lowest = 0.0;
  for (const Row& x : r.rows)
    for (double v : {x.weight, x.feature})
      if (!std::isnan(v)) lowest = std::min(lowest, v);
  std::ostringstream gp;
  gp << term << "set termoption noenhanced\n"
     << "set output " << app::gnuplot_quote(app::gnuplot_temp_output(out).string()) << "\n"
     << "set datafile missing '-'\n"
     << "set style data histograms\nset style histogram clustered gap 1\n"
     << "set style fill solid 0.8 border -1\nset boxwidth 0.9\n"
     << "set yrange [" << (lowest < 0 ? "-1" : "0") << ":1.05]\n"
     << "set grid ytics\nset key outside top center horizontal\nset xtics rotate by -40 scale 0\n"
     << "set ylabel 'cosine similarity (before vs after)'\n"
     << "plot " << app::gnuplot_quote((dir / "analysis.dat").string())
     << " using 2:xtic(1) title 'weights', '' using 3 title 'features'\n";
  app::run_gnuplot(gp.str(), dir / "analysis.gp", out, "analyze");
}

// Grouped bars (weight, feature) per layer with gnuplot; data and script in <stem>_data/.
void plot(const Analysis& r, const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  const std::string term = app::gnuplot_terminal(out, 1000, 500, "analyze");
  const fs::path dir = (out.parent_path().empty() ? fs::path(".") : out.parent_path()) /
                       (out.stem().string() + "_data");
  // A failed plot leaves nothing behind: no image, and no data folder it created.
  const bool new_dir = !fs::exists(dir);
  try {
    fs::create_directories(dir);
    plot_into(r, out, term, dir);
  } catch (...) {
    std::error_code ec;
    if (new_dir) fs::remove_all(dir, ec);
    throw;
  }
}
#endif

void setup(CLI::App& parent, app::Context& ctx) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* cmd = parent.add_subcommand(
      "analyze",
      "Cosine similarity of weights and features before vs after fine-tuning, per layer");
  cmd->add_option("--before", a->before,
                  "RUN_DIR/checkpoint.h5 of a run or of its pre-training, or `init` (the --after "
                  "run's random initial weights)")
      ->required();
  cmd->add_option("--after", a->after, "RUN_DIR/checkpoint.h5 of a train cql / train dt run")
      ->required();
  cmd->add_option("--dataset", a->dataset, "Offline dataset for feature similarities (D4RL/Minari)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--env", a->env, "Environment of the dataset (default: the --after run's)");
  cmd->add_option("--samples", a->samples, "Dataset rows (CQL) or windows (DT) for features")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--group", a->group,
                  "Weight rows: auto (CQL layers, DT blocks), layer, tensor, block")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "layer", "tensor", "block"}));
  cmd->add_option("--format", a->format, "markdown, csv, latex or json")
      ->capture_default_str()
      ->check(CLI::IsMember({"markdown", "csv", "latex", "json"}));
  cmd->add_option("--plot", a->plot, "Bar plot of the table (.png or .svg, gnuplot)");
  cmd->callback([a, &ctx] {
    (void)ctx;
#ifdef SYNTHRL_HAVE_HDF5
    if (!a->plot.empty()) app::gnuplot_terminal(a->plot, 10, 10, "analyze --plot");  // check early
    const Analysis r = analyze(*a);
    std::cout << render(r, a->format) << std::flush;
    if (!a->plot.empty()) plot(r, a->plot);
#else
    throw IoError("analyze: this build has no HDF5 (checkpoints need it)");
#endif
  });
}
}  // namespace
SYNTHRL_REGISTER_COMMAND(analyze, setup)
