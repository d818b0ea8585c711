// `synthrl pretrain gpt` (next-token pre-training of the GPT LM on synthetic tokens) and
// `synthrl train dt` (Decision Transformer fine-tuning, optionally from a GPT checkpoint).
// Thin layer over run/pretrain_gpt.hpp and run/dt.hpp.
#include <cmath>
#include <limits>
#include <string>

#include "command.hpp"
#include "fraction_arg.hpp"
#include "parents.hpp"
#include "synthrl/core/check.hpp"

#ifdef SYNTHRL_HAVE_HDF5
#include "synthrl/run/dt.hpp"
#include "synthrl/run/pretrain_gpt.hpp"
#endif

namespace {
using namespace synthrl;

// --threads T: T >= 2 runs two lanes (a model replica on half of every batch, see
// algo/dt/trainer.hpp); more threads than two are not used.
int lanes_of(int threads) {
  require(threads >= 1, "synthrl", "--threads", threads, ">= 1");
  return threads >= 2 ? 2 : 1;
}

// The transformer sizes refused with the flags that set them (the library refuses the same
// sizes in its own names, GptConfig::validate): --heads must divide --embed, and at most 2^30
// block parameters (and, with --vocab, embedding parameters). `inner` 0: 4 x embed.
void check_transformer_flags(const char* cmd, Index embed, Index heads, Index layers,
                             Index inner = 0, Index vocab = 0, Index context = 0) {
  const auto n = [](Index v) { return std::to_string(v); };
  if (embed >= 1 && heads >= 1 && embed % heads != 0)
    fail<InvalidArgument>(cmd, "--heads", n(heads), "a divisor of --embed " + n(embed));
  const long double c = static_cast<long double>(embed),
                    i = inner > 0 ? static_cast<long double>(inner) : 4.0L * c;
  if (static_cast<long double>(layers) * (4.0L * c * c + 2.0L * c * i) > GptConfig::kMaxParameters)
    fail<InvalidArgument>(cmd, "--layers x (4 --embed^2 + 2 --embed --inner)",
                          n(layers) + " x (4 x " + n(embed) + "^2 + 2 x " + n(embed) + " x " +
                              (inner > 0 ? n(inner) : "4 x " + n(embed)) + ")",
                          "at most 2^30 transformer parameters");
  const long double positions = static_cast<long double>(context > 0 ? context : 1);
  if (vocab > 0 && (static_cast<long double>(vocab) + positions) * c > GptConfig::kMaxParameters)
    fail<InvalidArgument>(cmd, "(--vocab + --context) x --embed",
                          "(" + n(vocab) + " + " + n(context) + ") x " + n(embed),
                          "at most 2^30 embedding parameters");
}

#ifdef SYNTHRL_HAVE_HDF5
struct PretrainArgs {
  PretrainRunConfig run;
  std::string stream, activation = "relu";
  Index states = 100, order = 1, streams = 8;
  double temperature = 1.0, dropout = 0.1;
  std::uint64_t data_seed = 666;
  int threads = 1;
};

struct TrainArgs {
  DtRunConfig run;
  int threads = 1;
  double eps = -1.0;
  std::string fraction_mode = "first";
};
#endif

void setup(CLI::App& app, app::Context& ctx) {
  CLI::App* pre = app::pretrain_command(app)->add_subcommand(
      "gpt", "Next-token pre-training of a GPT-2 LM on synthetic tokens (for DT fine-tuning)");
  CLI::App* tr = app::train_command(app)->add_subcommand(
      "dt", "Decision Transformer on an offline dataset (baseline, or from a GPT checkpoint)");
#ifdef SYNTHRL_HAVE_HDF5
  auto pa = std::make_shared<PretrainArgs>();
  PretrainRunConfig& p = pa->run;
  pre->add_option("--data", p.data,
                  "Token file (.csv or .h5 from `generate tokens`), or text with --text");
  pre->add_option("--stream", pa->stream, "Stream tokens from a generator instead of a file")
      ->check(CLI::IsMember({"mc"}));
  pre->add_flag("--text", p.text,
                "Read --data as text: bytes are tokens (V = 256), or GPT-2 BPE ids");
  pre->add_option("--bpe-vocab", p.bpe_vocab,
                  "With --text: GPT-2 vocab.json (tokens are BPE ids, V = its size)")
      ->check(CLI::ExistingFile);
  pre->add_option("--bpe-merges", p.bpe_merges, "With --text: GPT-2 merges.txt (give both files)")
      ->check(CLI::ExistingFile);
  pre->add_flag("--targets", p.csv_targets,
                "CSV holds input/target line pairs (identity, mapping)");
  pre->add_option("--states", pa->states, "Stream: vocabulary V")->check(CLI::PositiveNumber);
  pre->add_option("--order", pa->order,
                  "Stream: chain order n (as `generate tokens`: at most 65536)")
      ->check(CLI::Range(Index{1}, Index{65536}));
  pre->add_option("--temperature", pa->temperature, "Stream: softmax temperature")
      ->check(CLI::PositiveNumber);
  pre->add_option("--streams", pa->streams, "Stream: reference worker streams W")
      ->check(CLI::PositiveNumber);
  pre->add_option("--data-seed", pa->data_seed, "Stream: generator seed S0");
  pre->add_option("--updates", p.updates, "Optimiser updates")->check(CLI::PositiveNumber);
  pre->add_option("--batch", p.batch, "Sequences per update")->check(CLI::PositiveNumber);
  pre->add_option("--context", p.context,
                  "Sequence length (default: the data's; longer rows are split)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--layers", p.lm.gpt.n_layer, "Transformer blocks")->check(CLI::PositiveNumber);
  pre->add_option("--embed", p.lm.gpt.n_embd, "Width C")->check(CLI::PositiveNumber);
  pre->add_option("--heads", p.lm.gpt.n_head, "Attention heads")->check(CLI::PositiveNumber);
  pre->add_option("--inner", p.lm.gpt.n_inner, "MLP width (default 4 C)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--vocab", p.lm.vocab, "Vocabulary (default: from the data)")
      ->check(CLI::PositiveNumber);
  pre->add_option("--activation", pa->activation, "MLP activation")
      ->check(CLI::IsMember({"relu", "gelu"}));
  pre->add_option("--dropout", pa->dropout, "Embedding, attention and residual dropout")
      ->check(CLI::Range(0.0, 0.999));
  pre->add_option("--lr", p.opt.lr, "Peak learning rate")->check(CLI::PositiveNumber);
  pre->add_option("--weight-decay", p.opt.weight_decay, "AdamW weight decay (all parameters)")
      ->check(CLI::NonNegativeNumber);
  pre->add_option(
         "--schedule", p.schedule,
         "paper: the reference's 2-GPU warm-up/decay scaled to --updates (warm-up updates/4, "
         "zero at 2x updates); linear: --warmup then linear decay to 0 at --decay-to")
      ->check(CLI::IsMember({"paper", "linear"}));
  pre->add_option("--warmup", p.warmup, "linear schedule: warm-up updates")
      ->check(CLI::NonNegativeNumber);
  pre->add_option("--decay-to", p.decay_to, "linear schedule: update where lr reaches 0")
      ->check(CLI::PositiveNumber);
  pre->add_option("--holdout", p.holdout, "Last rows of the file kept for a validation loss")
      ->check(CLI::NonNegativeNumber);
  pre->add_option("--log-every", p.log_every, "Updates per progress.csv row")
      ->check(CLI::PositiveNumber);
  pre->add_option("--checkpoint-every", p.checkpoint_every, "Updates per checkpoint")
      ->check(CLI::PositiveNumber);
  pre->add_option("--seed", p.opt.seed, "Seed (init, dropout, data order)");
  pre->add_option("--threads", pa->threads, "1, or 2+ for two lanes splitting every batch")
      ->check(CLI::PositiveNumber);
  pre->add_option("--out", p.out, "Run directory")->required();
  pre->add_flag("--resume", p.resume, "Continue the run in --out from its checkpoint");
  pre->callback([pa, &ctx] {
    PretrainRunConfig cfg = pa->run;
    check_transformer_flags("pretrain gpt", cfg.lm.gpt.n_embd, cfg.lm.gpt.n_head,
                            cfg.lm.gpt.n_layer, cfg.lm.gpt.n_inner, cfg.lm.vocab, cfg.context);
    if (cfg.data.empty() == pa->stream.empty())
      fail<InvalidArgument>("pretrain gpt", "data source", "--data and --stream both or neither",
                            "exactly one of --data FILE or --stream mc");
    if (!pa->stream.empty()) {
      MarkovChainConfig mc;
      mc.states = pa->states;
      mc.order = pa->order;
      mc.temperature = pa->temperature;
      mc.seed = pa->data_seed;
      mc.streams = pa->streams;
      mc.batch = pa->streams * std::max<Index>(1, 256 / pa->streams);
      mc.length = cfg.context > 0 ? cfg.context : 1024;
      cfg.stream = mc;
    }
    cfg.lm.gpt.activation = pa->activation == "gelu" ? Activation::kGelu : Activation::kRelu;
    cfg.lm.gpt.attn_pdrop = cfg.lm.gpt.resid_pdrop = cfg.lm.embd_pdrop = pa->dropout;
    cfg.quiet = ctx.quiet;
    cfg.opt.threads = lanes_of(pa->threads);
    const PretrainRunResult r = run_pretrain(cfg);
    ctx.emit({{"out", cfg.out},
              {"checkpoint", r.checkpoint.string()},
              {"updates", r.updates},
              {"final_loss", r.final_loss},
              {"seconds", r.seconds}});
  });

  auto ta = std::make_shared<TrainArgs>();
  DtRunConfig& t = ta->run;
  tr->add_option("--dataset", t.dataset, "D4RL-layout HDF5 dataset")
      ->required()
      ->check(CLI::ExistingFile);
  tr->add_option("--env", t.env, "Evaluation environment (hopper, pendulum, ...)")->required();
  tr->add_option("--init", t.init, "GPT pre-training checkpoint (RUN_DIR/checkpoint.h5)")
      ->check(CLI::ExistingFile);
  tr->add_option("--updates", t.updates, "Optimiser updates")->check(CLI::PositiveNumber);
  tr->add_option("--eval-every", t.eval_every, "Updates between evaluations")
      ->check(CLI::PositiveNumber);
  tr->add_option("--eval-episodes", t.eval_episodes, "Episodes per evaluation")
      ->check(CLI::Range(Index{1}, Index{1000000000}));
  tr->add_option("--target", t.target, "Return to condition on (default: per environment)");
  tr->add_option("--rtg-scale", t.rtg_scale, "Return-to-go scale (default: per environment)")
      ->check(CLI::PositiveNumber);
  tr->add_option("--batch", t.train.batch, "Windows per update")->check(CLI::PositiveNumber);
  tr->add_option("--context", t.train.context, "Window length K")->check(CLI::PositiveNumber);
  tr->add_option("--lr", t.train.lr, "Learning rate")->check(CLI::PositiveNumber);
  tr->add_option("--weight-decay", t.train.weight_decay, "AdamW weight decay")
      ->check(CLI::NonNegativeNumber);
  tr->add_option("--eps", ta->eps, "AdamW eps (default 1e-6 with --init, 1e-8 without)")
      ->check(CLI::PositiveNumber);
  tr->add_option("--warmup", t.train.warmup, "Linear warm-up updates")->check(CLI::PositiveNumber);
  tr->add_option("--clip", t.train.clip_norm, "Global gradient-norm clip")
      ->check(CLI::PositiveNumber);
  tr->add_option("--embed", t.embed, "Baseline width C")->check(CLI::PositiveNumber);
  tr->add_option("--layers", t.layers, "Baseline transformer blocks")->check(CLI::PositiveNumber);
  tr->add_option("--heads", t.heads, "Baseline attention heads")->check(CLI::PositiveNumber);
  tr->add_option("--dropout", t.dropout, "Residual/MLP dropout")->check(CLI::Range(0.0, 0.999));
  tr->add_option("--seed", t.train.seed,
                 "Seed (also picks the episodes of --fraction-mode random)");
  app::add_fraction_options(tr, t.data_fraction, ta->fraction_mode);
  tr->add_option("--threads", ta->threads, "1, or 2+ for two lanes splitting every batch")
      ->check(CLI::PositiveNumber);
  tr->add_option("--out", t.out, "Run directory")->required();
  tr->add_flag("--resume", t.resume, "Continue the run in --out from its checkpoint");
  tr->callback([ta, &ctx] {
    DtRunConfig cfg = ta->run;
    check_transformer_flags("train dt", cfg.embed, cfg.heads, cfg.layers);
    if (ta->eps > 0) {
      cfg.train.eps = ta->eps;
      cfg.eps_set = true;
    }
    cfg.fraction_mode = app::fraction_mode_of(ta->fraction_mode);
    cfg.quiet = ctx.quiet;
    cfg.train.threads = lanes_of(ta->threads);
    const DtRunResult r = run_train_dt(cfg);
    ctx.emit({{"out", cfg.out},
              {"final", r.final_score},
              {"best", r.best_score},
              {"updates", r.updates},
              {"seconds", r.seconds}});
  });
#else
  (void)ctx;
  auto unavailable = [] {
    fail<InvalidArgument>("synthrl",
                          "this build has no HDF5 support (needed for runs and datasets)");
  };
  pre->allow_extras();
  tr->allow_extras();
  pre->callback(unavailable);
  tr->callback(unavailable);
#endif
}

}  // namespace
SYNTHRL_REGISTER_COMMAND(dt, setup)
