#pragma once
/// @file run/pretrain_gpt.hpp
/// A complete GPT pre-training run in a run directory (docs/cli.md `synthrl pretrain gpt`):
///   config.json     every setting
///   progress.csv    one row per `log_every` updates: update, seconds, loss (mean over the
///                   window), lr [, val_loss on held-out rows]
///   checkpoint.h5   model "model" (float32), optimiser "optimizer", Rng "dropout_rng",
///                   counters "update" and the LM sizes "lm.*" (read by `train dt --init`)
///   summary.json    final_loss (loss of the last row), updates, seconds
/// Resuming reloads the checkpoint, seeks the data to the same batch and continues; the result
/// is bit-identical to an uninterrupted run. The loop (resume, timing, checkpoints, rows,
/// progress bar) is run/loop.hpp's; an update, a row and the checkpoint's contents are
/// detail::GptPretrainRun's. Needs `synthrl::hdf5`.
/// Text data are bytes (V = 256), or with `bpe_vocab` + `bpe_merges` (Hugging Face GPT-2
/// vocab.json / merges.txt) GPT-2 BPE ids of the whole file (text/bpe.hpp; V = the vocabulary's
/// largest id + 1), cut into non-overlapping sequences (the tail is dropped).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "synthrl/algo/dt/detail/token_file.hpp"
#include "synthrl/algo/pretrain/next_token.hpp"
#include "synthrl/core/streams.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/io/checkpoint.hpp"
#include "synthrl/io/json_writer.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/nn/gpt_lm.hpp"
#include "synthrl/run/checkpoint_names.hpp"
#include "synthrl/run/lm_config.hpp"
#include "synthrl/run/loop.hpp"
#include "synthrl/synthetic/markov_chain.hpp"
#include "synthrl/text/bpe.hpp"

namespace synthrl {

/// Settings of a pre-training run (defaults: the paper's, except the data source).
struct PretrainRunConfig {
  std::string out;  ///< run directory
  bool resume = false;
  bool quiet = false;
  // data: a token file, a text file (bytes), or a streamed Markov chain
  std::string data;  ///< .csv / .h5 token file (or text file with `text`)
  bool text = false;
  std::string bpe_vocab;     ///< with `text`: GPT-2 vocab.json (both BPE files or neither)
  std::string bpe_merges;    ///< with `text`: GPT-2 merges.txt
  bool csv_targets = false;  ///< CSV with input/target line pairs
  std::optional<MarkovChainConfig> stream;  ///< stream from this chain instead of a file
  Index holdout = 0;                        ///< last rows of a file kept for val_loss
  // model and optimisation
  GptLmConfig lm = no_vocab();  ///< vocab 0: from the data; positions = the context

  static GptLmConfig no_vocab() {
    GptLmConfig c;
    c.vocab = 0;
    return c;
  }
  Index batch = 64;   ///< sequences per update
  Index context = 0;  ///< 0: the data's sequence length
  std::int64_t updates = 20000;
  std::string schedule = "paper";  ///< "paper" (accelerate quirk, scaled) or "linear"
  std::int64_t warmup = 10000;     ///< for "linear"
  std::int64_t decay_to = 80000;   ///< for "linear": lr reaches 0 here
  NextTokenConfig opt{};
  std::int64_t log_every = 100;
  std::int64_t checkpoint_every = 1000;
};

/// What a finished run reports.
struct PretrainRunResult {
  std::int64_t updates = 0;
  double seconds = 0.0, final_loss = 0.0;
  std::filesystem::path checkpoint;
};

namespace detail {

/// GPT-2 BPE ids of the text file `path` in non-overlapping sequences of `length` (tail dropped).
inline TokenFile read_text_bpe(const std::string& path, Index length, Gpt2Bpe& bpe) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail<IoError>("load_tokens", "cannot open '" + path + "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  require(length >= 2, "load_tokens", "sequence length for text", length, ">= 2");
  const std::vector<std::int32_t> ids = bpe.encode(text);
  const Index N = static_cast<Index>(ids.size()) / length;
  if (N < 1)
    fail<DataError>("load_tokens", "BPE tokens of '" + path + "'", ids.size(),
                    ">= one sequence of " + std::to_string(length));
  TokenFile f;
  f.tokens.resize(N, length);  // (N, L)
  for (Index i = 0; i < N * length; ++i) f.tokens.data()[i] = ids[static_cast<std::size_t>(i)];
  f.vocab = bpe.vocab_size();
  return f;
}

/// `pretrain gpt` as a RunAlgorithm (run/loop.hpp): NextTokenTrainer updates of a GptLm drawn
/// from Rng(seed, kGptInit); a row holds the mean loss since the last row, the learning rate of
/// the row's update, and (with held-out rows `val`) the loss on them.
template <class Source>
class GptPretrainRun {
 public:
  using T = float;
  GptPretrainRun(const PretrainRunConfig& cfg, const GptLmConfig& lmc, Source& train,
                 TokenRows* val, std::string config)
      : cfg_(cfg),
        lmc_(lmc),
        train_(train),
        val_(val),
        config_(std::move(config)),
        init_rng_(cfg.opt.seed, streams::kGptInit),
        lm_(lmc, init_rng_),
        opt_(make_pretrain_optimizer(lm_, cfg.opt)),
        schedule_(cfg.schedule == "paper"
                      ? paper_schedule(cfg.updates)
                      : LrSchedule::linear_warmup_decay(cfg.warmup, cfg.decay_to)),
        trainer_(lm_, opt_, cfg.opt, schedule_) {
    train_.seek(0);
  }

  void step() {
    lr_ = schedule_.lr(cfg_.opt.lr, done_);
    window_ += static_cast<double>(trainer_.step(train_));
    ++in_window_;
    ++done_;
  }
  void log(ProgressRow& row) {
    row.values = {{"loss", window_ / static_cast<double>(in_window_)}, {"lr", lr_}};
    if (val_) {
      val_->seek(0);
      row.values.emplace_back(
          "val_loss", trainer_.evaluate(*val_, std::max<Index>(1, val_->rows() / cfg_.batch)));
    }
    window_ = 0.0;
    in_window_ = 0;
  }
  void save(CheckpointWriter& w) {
    w.add_module(ckpt::kModel, lm_);
    w.add_optimizer(ckpt::kOptimizer, opt_);
    w.add_rng(ckpt::kDropoutRng, trainer_.dropout_rng());
  }
  void save_attrs(CheckpointWriter& w) {
    write_lm_config(w, lmc_);
    w.set_attr(ckpt::kConfig, config_);
  }
  std::int64_t load(const CheckpointReader& r) {
    const GptLmConfig stored = read_lm_config(r);
    if (stored.vocab != lmc_.vocab || stored.positions != lmc_.positions)
      fail<InvalidArgument>("pretrain", "checkpoint vocab/positions",
                            shape_str(stored.vocab, stored.positions),
                            shape_str(lmc_.vocab, lmc_.positions));
    r.load_module(ckpt::kModel, lm_);
    r.load_optimizer(ckpt::kOptimizer, opt_);
    r.load_rng(ckpt::kDropoutRng, trainer_.dropout_rng());
    done_ = ckpt::read_update(r);
    train_.seek(done_);
    return done_;
  }

 private:
  const PretrainRunConfig& cfg_;
  GptLmConfig lmc_;
  Source& train_;
  TokenRows* val_;
  std::string config_;
  Rng init_rng_;
  GptLm<T> lm_;
  AdamW<T> opt_;
  LrSchedule schedule_;
  NextTokenTrainer<T> trainer_;
  std::int64_t done_ = 0;
  double lr_ = 0.0, window_ = 0.0;
  std::int64_t in_window_ = 0;
};

template <class Source>
PretrainRunResult pretrain_loop(const PretrainRunConfig& cfg, GptLmConfig lmc, Source& train,
                                TokenRows* val, const JsonObject& config_json) {
  RunDir run(cfg.out, cfg.resume);
  run.check_not_inputs(
      "pretrain",
      {{"--data", cfg.data}, {"--bpe-vocab", cfg.bpe_vocab}, {"--bpe-merges", cfg.bpe_merges}});
  GptPretrainRun<Source> algo(cfg, lmc, train, val, config_json.dump());
  const RunLoopResult done = run_loop(run, algo, config_json,
                                      {.updates = cfg.updates,
                                       .log_every = cfg.log_every,
                                       .checkpoint_every = cfg.checkpoint_every,
                                       .resume = cfg.resume,
                                       .record_milliseconds = true,
                                       .label = "pretrain gpt",
                                       .quiet = cfg.quiet,
                                       .status = "loss",
                                       .status_column = "loss"});
  PretrainRunResult res;
  res.updates = cfg.updates;
  res.seconds = done.seconds;
  res.final_loss = run.rows().empty() ? std::nan("") : RunDir::value(run.rows().back(), "loss");
  res.checkpoint = run.checkpoint_path();
  JsonObject summary;
  summary.set("final_loss", res.final_loss)
      .set("updates", res.updates)
      .set("seconds", res.seconds)
      .set("checkpoint", run.checkpoint_path().string());
  write_file_atomic(run.summary_path().string(), summary.dump(2) + "\n");
  return res;
}

}  // namespace detail

/// Runs (or resumes) a pre-training run; see the file header.
inline PretrainRunResult run_pretrain(const PretrainRunConfig& cfg) {
  constexpr const char* kWhere = "run_pretrain";
  require(cfg.batch >= 1, kWhere, "batch", cfg.batch, ">= 1");
  require(cfg.updates >= 1, kWhere, "updates", cfg.updates, ">= 1");
  require(cfg.log_every >= 1, kWhere, "log_every", cfg.log_every, ">= 1");
  require(cfg.checkpoint_every >= 1, kWhere, "checkpoint_every", cfg.checkpoint_every, ">= 1");
  require(cfg.schedule == "paper" || cfg.schedule == "linear", kWhere, "schedule", cfg.schedule,
          "paper or linear");
  cfg.opt.validate(kWhere);
  if (!cfg.stream) require_regular_file(kWhere, "--data", cfg.data);
  require_regular_file(kWhere, "--bpe-vocab", cfg.bpe_vocab);
  require_regular_file(kWhere, "--bpe-merges", cfg.bpe_merges);
  const bool bpe = !cfg.bpe_vocab.empty() || !cfg.bpe_merges.empty();
  if (bpe) {
    require(!cfg.bpe_vocab.empty() && !cfg.bpe_merges.empty(), kWhere, "BPE files",
            cfg.bpe_vocab.empty() ? "merges only" : "vocab only",
            "both vocab.json and merges.txt, or neither");
    require(cfg.text && !cfg.stream, kWhere, "data for BPE",
            cfg.stream ? "a stream" : "a token file", "a text file (text = true)");
  }
  GptLmConfig lmc = cfg.lm;
  // Batches are batch x context tokens: refuse sizes whose product would overflow.
  auto check_batch = [&](Index length) {
    require(static_cast<long double>(cfg.batch) * static_cast<long double>(length) <= 2147483648.0L,
            kWhere, "batch x context", std::to_string(cfg.batch) + " x " + std::to_string(length),
            "<= 2^31 tokens");
  };
  JsonObject j;
  j.set("algorithm", "gpt").set("version", kVersion).set("seed", cfg.opt.seed);
  j.set("batch", static_cast<std::int64_t>(cfg.batch)).set("updates", cfg.updates);
  j.set("lr", cfg.opt.lr).set("weight_decay", cfg.opt.weight_decay).set("eps", cfg.opt.eps);
  j.set("schedule", cfg.schedule);
  if (cfg.schedule == "linear") j.set("warmup", cfg.warmup).set("decay_to", cfg.decay_to);
  auto finish_json = [&](const GptLmConfig& c) {
    j.set("vocab", static_cast<std::int64_t>(c.vocab))
        .set("context", static_cast<std::int64_t>(c.positions))
        .set("embed", static_cast<std::int64_t>(c.gpt.n_embd))
        .set("layers", static_cast<std::int64_t>(c.gpt.n_layer))
        .set("heads", static_cast<std::int64_t>(c.gpt.n_head))
        .set("inner", static_cast<std::int64_t>(c.gpt.inner()))
        .set("activation", c.gpt.activation == Activation::kGelu ? "gelu" : "relu")
        .set("embd_pdrop", c.embd_pdrop)
        .set("attn_pdrop", c.gpt.attn_pdrop)
        .set("resid_pdrop", c.gpt.resid_pdrop);
  };
  if (cfg.stream) {
    MarkovChainConfig mc = *cfg.stream;
    if (cfg.context > 0) mc.length = cfg.context;
    MarkovChain<> chain(mc);
    if (lmc.vocab <= 0) lmc.vocab = mc.states;
    require(lmc.vocab >= mc.states, kWhere, "vocab", lmc.vocab, ">= the chain's states");
    lmc.positions = mc.length;
    check_batch(mc.length);
    j.set("data", "stream:mc")
        .set("states", static_cast<std::int64_t>(mc.states))
        .set("order", static_cast<std::int64_t>(mc.order))
        .set("temperature", mc.temperature)
        .set("data_seed", mc.seed);
    finish_json(lmc);
    StreamBatches<MarkovChain<>> src(chain, cfg.batch, mc.length);
    return detail::pretrain_loop(cfg, lmc, src, nullptr, j);
  }
  const Index text_length = cfg.text ? (cfg.context > 0 ? cfg.context : 1024) : 0;
  std::optional<Gpt2Bpe> tokenizer;
  if (bpe) tokenizer.emplace(Gpt2Bpe::from_files(cfg.bpe_vocab, cfg.bpe_merges));
  detail::TokenFile f = bpe ? detail::read_text_bpe(cfg.data, text_length, *tokenizer)
                            : detail::load_tokens(cfg.data, cfg.csv_targets, text_length);
  const Index L = cfg.context > 0 ? cfg.context : f.tokens.cols();
  if (L != f.tokens.cols()) {
    f.tokens = detail::split_rows(f.tokens, L);
    if (f.targets.size()) f.targets = detail::split_rows(f.targets, L);
  }
  if (lmc.vocab <= 0) lmc.vocab = f.vocab;
  require<OutOfRange>(lmc.vocab >= f.vocab, kWhere, "largest token id + 1 in the data", f.vocab,
                      "<= vocab " + std::to_string(lmc.vocab));
  lmc.positions = L;
  check_batch(L);
  require(cfg.holdout >= 0 && cfg.holdout < f.tokens.rows(), kWhere, "holdout", cfg.holdout,
          "in [0, rows)");
  const Index ntrain = f.tokens.rows() - cfg.holdout;
  TokenMat tr = f.tokens.topRows(ntrain),
           ty = f.targets.size() ? TokenMat(f.targets.topRows(ntrain)) : TokenMat();
  std::optional<TokenRows> val;
  if (cfg.holdout > 0) {
    require(cfg.holdout >= cfg.batch, kWhere, "holdout", cfg.holdout, ">= batch");
    val.emplace(TokenMat(f.tokens.bottomRows(cfg.holdout)),
                f.targets.size() ? TokenMat(f.targets.bottomRows(cfg.holdout)) : TokenMat(),
                cfg.batch, 0);
  }
  TokenRows src(std::move(tr), std::move(ty), cfg.batch, cfg.opt.seed);
  j.set("data", cfg.data)
      .set("text", cfg.text)
      .set("rows", static_cast<std::int64_t>(ntrain))
      .set("holdout", static_cast<std::int64_t>(cfg.holdout))
      .set("targets", src.has_targets());
  if (cfg.text) j.set("tokenizer", bpe ? "gpt2-bpe" : "bytes");
  if (bpe)
    j.set("bpe_vocab", cfg.bpe_vocab)
        .set("bpe_merges", cfg.bpe_merges)
        .set("bpe_tokens", static_cast<std::int64_t>(tokenizer->tokens()))
        .set("bpe_merge_rules", static_cast<std::int64_t>(tokenizer->merges()));
  finish_json(lmc);
  return detail::pretrain_loop(cfg, lmc, src, val ? &*val : nullptr, j);
}

}  // namespace synthrl
