// Whole runs on files: token files, GPT pre-training and DT fine-tuning run directories,
// exact resume, and checkpoints of another shape.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "synthrl/data/d4rl.hpp"
#include "synthrl/env/registry.hpp"
#include "synthrl/run/dt.hpp"
#include "synthrl/run/pretrain_gpt.hpp"

using namespace synthrl;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("synthrl_dt_run_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// 6 Pendulum episodes of the noisy scripted expert, D4RL layout.
std::string write_pendulum(const fs::path& dir) {
  AnyEnv env = make_env("pendulum");
  DatasetArrays a;
  const Index H = env.max_steps(), E = 6;
  a.observations.resize(E * H, 3);
  a.actions.resize(E * H, 1);
  a.rewards.resize(E * H);
  Index i = 0;
  for (Index e = 0; e < E; ++e) {
    AnyPolicy pi = make_scripted_policy("pendulum", 0.3 * static_cast<double>(e),
                                        static_cast<std::uint64_t>(e));
    Vec<double> obs = env.reset(static_cast<std::uint64_t>(100 + e));
    for (;;) {
      const Vec<double> act = pi(obs);
      StepResult r = env.step(as_span(act));
      a.observations.row(i) = obs.transpose().cast<float>();
      a.actions(i, 0) = static_cast<float>(std::clamp(act(0), -2.0, 2.0));
      a.rewards(i) = static_cast<float>(r.reward);
      a.terminals.push_back(r.terminated);
      a.timeouts.push_back(r.truncated && !r.terminated);
      ++i;
      if (r.done()) break;
      obs = r.obs;
    }
  }
  const std::string path = (dir / "pendulum.h5").string();
  write_d4rl(path, Dataset(std::move(a)));
  return path;
}

PretrainRunConfig tiny_pretrain(const fs::path& out) {
  PretrainRunConfig c;
  c.out = out.string();
  c.quiet = true;
  MarkovChainConfig mc;
  mc.states = 20;
  mc.length = 256;
  mc.batch = 8;
  c.stream = mc;
  c.batch = 2;
  c.updates = 6;
  c.log_every = 2;
  c.checkpoint_every = 2;
  c.schedule = "linear";
  c.warmup = 2;
  c.decay_to = 10;
  c.lm.gpt.n_embd = 16;
  c.lm.gpt.n_layer = 1;
  c.opt.lr = 1e-3;
  return c;
}

template <class M>
std::vector<Mat<float>> params_of(M& m) {
  std::vector<Mat<float>> out;
  m.visit_params([&](std::string_view, auto& v, auto&) {
    out.emplace_back(Eigen::Map<const Mat<float>>(v.data(), v.rows(), v.cols()));
  });
  return out;
}

std::string progress_without_seconds(const fs::path& dir) {
  std::ifstream in(dir / "progress.csv");
  std::string line, out;
  while (std::getline(in, line)) {
    const auto a = line.find(','), b = line.find(',', a + 1);
    out += line.substr(0, a) + line.substr(b) + "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("run_pretrain + run_train_dt: run directories, transfer and bit-identical resume",
          "[dt][run]") {
  const fs::path dir = fresh_dir("full");
  const std::string data = write_pendulum(dir);

  // Pre-training: straight through vs 4 updates then resume to 6.
  PretrainRunConfig a = tiny_pretrain(dir / "pre_a");
  run_pretrain(a);
  PretrainRunConfig b = tiny_pretrain(dir / "pre_b");
  b.updates = 4;
  run_pretrain(b);
  b.updates = 6;
  b.resume = true;
  const PretrainRunResult rb = run_pretrain(b);
  CHECK(rb.updates == 6);
  for (const char* f : {"config.json", "progress.csv", "checkpoint.h5", "summary.json"})
    CHECK(fs::exists(dir / "pre_a" / f));
  CHECK(progress_without_seconds(dir / "pre_a") == progress_without_seconds(dir / "pre_b"));
  {
    CheckpointReader ra((dir / "pre_a" / "checkpoint.h5").string()),
        rb2((dir / "pre_b" / "checkpoint.h5").string());
    const GptLmConfig lc = read_lm_config(ra);
    CHECK(lc.vocab == 20);
    CHECK(lc.positions == 256);
    CHECK(lc.gpt.n_embd == 16);
    Rng r(0);
    GptLm<float> la(lc, r), lb(lc, r);
    ra.load_module("model", la);
    rb2.load_module("model", lb);
    CHECK(params_of(la) == params_of(lb));
    CHECK(ra.counter("update") == 6);
  }

  // Fine-tuning from the checkpoint: straight through vs interrupted.
  DtRunConfig t;
  t.dataset = data;
  t.env = "pendulum";
  t.init = (dir / "pre_a" / "checkpoint.h5").string();
  t.updates = 6;
  t.eval_every = 3;
  t.eval_episodes = 1;
  t.quiet = true;
  t.train.batch = 4;
  t.train.context = 5;
  t.train.warmup = 2;
  t.out = (dir / "dt_a").string();
  const DtRunResult ra = run_train_dt(t);
  {  // final = mean of the last four evaluations (here both), best = the best one
    RunDir run(dir / "dt_a", true);
    std::vector<double> scores;
    for (const auto& row : run.rows())
      for (const auto& [key, v] : row.values)
        if (key == "normalized_score") scores.push_back(v);
    REQUIRE(scores.size() == 2);
    CHECK(std::isfinite(ra.final_score));
    CHECK(ra.final_score == Approx(0.5 * (scores[0] + scores[1])).epsilon(1e-12));
    CHECK(ra.best_score == std::max(scores[0], scores[1]));
  }
  t.out = (dir / "dt_b").string();
  t.updates = 3;
  run_train_dt(t);
  t.updates = 6;
  t.resume = true;
  const DtRunResult rb3 = run_train_dt(t);
  CHECK(rb3.final_score == ra.final_score);
  CHECK(progress_without_seconds(dir / "dt_a") == progress_without_seconds(dir / "dt_b"));
  std::ifstream cfg(dir / "dt_a" / "config.json");
  const std::string text((std::istreambuf_iterator<char>(cfg)), std::istreambuf_iterator<char>());
  CHECK_THAT(text, Catch::Contains("\"variant\": \"dt+pretrained\""));
  CHECK_THAT(text, Catch::Contains("\"target\": -140"));

  // A run directory refuses to be overwritten, and resuming with another model shape fails
  // naming the tensor.
  DtRunConfig base = t;
  base.init.clear();
  base.resume = false;
  base.updates = 3;
  base.embed = 16;
  base.layers = 1;
  base.out = (dir / "dt_base").string();
  run_train_dt(base);
  CHECK_THROWS_AS(run_train_dt(base), InvalidArgument);
  base.resume = true;
  base.updates = 6;
  base.embed = 32;
  CHECK_THROWS_AS(run_train_dt(base), DataError);
  fs::remove_all(dir);
}

TEST_CASE("load_tokens: CSV, HDF5 and text files; bad ids and vocabularies are refused",
          "[dt][run]") {
  const fs::path dir = fresh_dir("tokens");
  {
    std::ofstream out(dir / "t.csv");
    out << "1,2,3,4\n4,3,2,1\n0,0,1,1\n";
  }
  detail::TokenFile f = detail::load_tokens((dir / "t.csv").string());
  CHECK(f.tokens.rows() == 3);
  CHECK(f.tokens.cols() == 4);
  CHECK(f.vocab == 5);
  CHECK(f.tokens(1, 0) == 4);
  detail::TokenFile g = detail::load_tokens((dir / "t.csv").string(), false);
  CHECK(detail::split_rows(g.tokens, 2).rows() == 6);
  CHECK_THROWS_AS(detail::split_rows(g.tokens, 5), InvalidArgument);
  {
    std::ofstream out(dir / "bad.csv");
    out << "1,2,3\n4,x,2\n";
  }
  CHECK_THROWS_AS(detail::load_tokens((dir / "bad.csv").string()), DataError);
  {
    std::ofstream out(dir / "ragged.csv");
    out << "1,2,3\n4,2\n";
  }
  CHECK_THROWS_AS(detail::load_tokens((dir / "ragged.csv").string()), DataError);
  CHECK_THROWS_AS(detail::load_tokens((dir / "t.bin").string()), InvalidArgument);
  {
    auto file = h5::File::create((dir / "t.h5").string());
    TokenMat m(2, 3);
    m << 0, 1, 2, 3, 4, 5;
    file.root().write("tokens", m);
    file.root().write_attr("states", std::int64_t{10});
    file.commit();
  }
  detail::TokenFile h = detail::load_tokens((dir / "t.h5").string());
  CHECK(h.tokens(1, 2) == 5);
  CHECK(h.vocab == 10);
  {
    std::ofstream out(dir / "text.txt");
    out << "hello world, hello tokens";
  }
  detail::TokenFile x = detail::load_tokens((dir / "text.txt").string(), false, 8);
  CHECK(x.vocab == 256);
  CHECK(x.tokens.rows() == 3);
  CHECK(x.tokens(0, 0) == 'h');

  // Pre-training on the CSV with a vocabulary smaller than its ids.
  PretrainRunConfig c;
  c.data = (dir / "t.csv").string();
  c.out = (dir / "run").string();
  c.quiet = true;
  c.batch = 2;
  c.updates = 1;
  c.lm.vocab = 3;
  c.lm.gpt.n_embd = 8;
  c.lm.gpt.n_layer = 1;
  CHECK_THROWS_AS(run_pretrain(c), OutOfRange);
  c.lm.vocab = 0;
  const PretrainRunResult r = run_pretrain(c);
  CHECK(r.updates == 1);
  CHECK(std::isfinite(r.final_loss));
  fs::remove_all(dir);
}

TEST_CASE("run_pretrain: text files as GPT-2 BPE ids with vocab.json + merges.txt",
          "[dt][run][text]") {
  const fs::path dir = fresh_dir("bpe");
  const std::string text_dir = std::string(SYNTHRL_TEST_DATA_DIR) + "/text/";
  const auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  PretrainRunConfig c;
  c.data = text_dir + "sample.txt";
  c.text = true;
  c.bpe_vocab = text_dir + "vocab.json";
  c.bpe_merges = text_dir + "merges.txt";
  c.out = (dir / "bpe").string();
  c.quiet = true;
  c.batch = 2;
  c.context = 16;
  c.updates = 2;
  c.holdout = 2;
  c.log_every = 1;
  c.lm.gpt.n_embd = 8;
  c.lm.gpt.n_layer = 1;
  c.lm.gpt.n_head = 1;
  const PretrainRunResult r = run_pretrain(c);
  CHECK(std::isfinite(r.final_loss));

  Gpt2Bpe bpe = Gpt2Bpe::from_files(c.bpe_vocab, c.bpe_merges);
  const std::vector<std::int32_t> ids = bpe.encode(read(c.data));
  const detail::TokenFile f = detail::read_text_bpe(c.data, 16, bpe);
  REQUIRE(f.tokens.rows() == static_cast<Index>(ids.size()) / 16);
  CHECK(f.vocab == bpe.vocab_size());
  CHECK(f.tokens(1, 3) == ids[19]);
  CHECK(f.tokens(f.tokens.rows() - 1, 15) == ids[static_cast<std::size_t>(f.tokens.size()) - 1]);
  {
    CheckpointReader ck((dir / "bpe" / "checkpoint.h5").string());
    const GptLmConfig lc = read_lm_config(ck);
    CHECK(lc.vocab == bpe.vocab_size());
    CHECK(lc.positions == 16);
  }
  const std::string cfg = read(dir / "bpe" / "config.json");
  CHECK_THAT(cfg, Catch::Contains("\"tokenizer\": \"gpt2-bpe\""));
  CHECK_THAT(cfg, Catch::Contains("\"bpe_merge_rules\": 282"));
  CHECK_THAT(cfg, Catch::Contains("\"vocab\": " + std::to_string(bpe.vocab_size())));
  CHECK_THAT(cfg, Catch::Contains("\"rows\": " + std::to_string(f.tokens.rows() - 2)));

  // The same file as bytes: V = 256 and more rows.
  PretrainRunConfig b = c;
  b.bpe_vocab.clear();
  b.bpe_merges.clear();
  b.out = (dir / "bytes").string();
  run_pretrain(b);
  const std::string bcfg = read(dir / "bytes" / "config.json");
  CHECK_THAT(bcfg, Catch::Contains("\"tokenizer\": \"bytes\""));
  CHECK_THAT(bcfg, Catch::Contains("\"vocab\": 256"));
  CHECK_THAT(bcfg,
             Catch::Contains("\"rows\": " +
                             std::to_string(static_cast<Index>(read(c.data).size()) / 16 - 2)));

  // Both files or neither, and only for text; malformed files name themselves.
  PretrainRunConfig e = c;
  e.out = (dir / "bad").string();
  e.bpe_merges.clear();
  CHECK_THROWS_AS(run_pretrain(e), InvalidArgument);
  e = c;
  e.out = (dir / "bad").string();
  e.text = false;
  CHECK_THROWS_AS(run_pretrain(e), InvalidArgument);
  e = c;
  e.out = (dir / "bad").string();
  e.bpe_vocab = c.bpe_merges;
  CHECK_THROWS_WITH(run_pretrain(e), Catch::Contains("merges.txt' line 1, column 1"));
  CHECK_FALSE(fs::exists(dir / "bad" / "config.json"));
  fs::remove_all(dir);
}
