// Generate a Markov-chain pre-training corpus in user code, check it against the chain's own
// transition rows, and plug in a user-defined token source next to the built-in one.
//
//   example_markov_corpus [--smoke] [--out corpus.csv]
//
// The corpus is the paper's default chain (V = 100, n = 1, tau = 1, seed 666, 8 streams),
// bit-identical to the reference generator; `FastSampling` gives the same distribution faster.
#include <cmath>
#include <cstring>
#include <iostream>
#include <string>

#include <synthrl/synthetic/concepts.hpp>
#include <synthrl/synthetic/csv_io.hpp>
#include <synthrl/synthetic/markov_chain.hpp>

// A user-defined token source: a deterministic "counting" task (x_{t+1} = x_t + 1 mod V), the
// kind of toy corpus one might compare against. Satisfying `synthrl::TokenSource` is all it
// takes to feed it to the pre-training loop or a file writer.
class CountingTokens {
 public:
  CountingTokens(synthrl::Index states, synthrl::Index length) : V_(states), L_(length) {}
  synthrl::Index states() const { return V_; }
  synthrl::Index length() const { return L_; }
  void next(Eigen::Ref<synthrl::TokenMat> out) {  // (N, L) ids
    for (synthrl::Index r = 0; r < out.rows(); ++r, ++pos_)
      for (synthrl::Index t = 0; t < L_; ++t)
        out(r, t) = static_cast<std::int32_t>((pos_ + t) % V_);
  }
  void seek(synthrl::Index sequence) { pos_ = sequence; }

 private:
  synthrl::Index V_, L_, pos_ = 0;
};
static_assert(synthrl::TokenSource<CountingTokens>);

int main(int argc, char** argv) {
  bool smoke = false;
  std::string out = "markov_corpus.csv";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--smoke"))
      smoke = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc)
      out = argv[++i];
  }
  synthrl::MarkovChainConfig cfg;  // V = 100, n = 1, tau = 1, S0 = 666, W = 8, B = 256
  cfg.length = smoke ? 128 : 1024;
  synthrl::MarkovChain<synthrl::ExactSampling> chain(cfg);
  static_assert(synthrl::TokenSource<decltype(chain)>);

  const synthrl::Index sequences = smoke ? 256 : 2560;
  synthrl::TokenMat tokens(cfg.batch, cfg.length);  // (B, L), one iteration at a time
  synthrl::CsvSink sink(out);                       // temp file, renamed on commit()
  Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(cfg.states, cfg.states);
  for (synthrl::Index done = 0; done < sequences; done += cfg.batch) {
    chain.next(tokens);
    for (synthrl::Index r = 0; r < tokens.rows(); ++r) {
      sink.line(&tokens(r, 0), tokens.cols());
      for (synthrl::Index t = 1; t < tokens.cols(); ++t)
        counts(tokens(r, t - 1), tokens(r, t)) += 1;
    }
  }
  sink.commit();

  // Empirical next-token frequencies against the chain's rows: total variation, and the
  // entropy rate sum_x pi(x) H(P[x]) (about 4.57 nats for V = 100, tau = 1; log V = 4.61).
  std::vector<double> row(static_cast<std::size_t>(cfg.states));
  double tv = 0, entropy = 0, total = counts.sum();
  for (synthrl::Index x = 0; x < cfg.states; ++x) {
    const std::int32_t ctx[] = {static_cast<std::int32_t>(x)};
    chain.transition_row(ctx, row.data());
    const double n = counts.row(x).sum();
    double h = 0, d = 0;
    for (synthrl::Index y = 0; y < cfg.states; ++y) {
      const double p = row[static_cast<std::size_t>(y)];
      h -= p * std::log(p);
      if (n > 0) d += std::abs(counts(x, y) / n - p);
    }
    entropy += n / total * h;
    tv += n / total * 0.5 * d;
  }
  std::cout << "wrote " << sequences << " x " << cfg.length << " tokens to " << out << "\n"
            << "entropy rate " << entropy << " nats (log V = " << std::log(100.0) << ")\n"
            << "mean total-variation distance of empirical rows: " << tv << "\n";

  CountingTokens counting(cfg.states, 8);
  synthrl::TokenMat small(2, 8);
  counting.next(small);
  std::cout << "user-defined source, first rows:\n" << small << "\n";
  // The chain is close to uniform at tau = 1, so the rows are estimated from ~n/V samples each:
  // the distance must be small but not zero.
  const bool ok = entropy > 4.5 && entropy < std::log(100.0) && tv > 0 &&
                  tv < (smoke ? 0.35 : 0.12) && small(1, 0) == 1 && small(1, 7) == 8;
  return ok ? 0 : 1;
}
