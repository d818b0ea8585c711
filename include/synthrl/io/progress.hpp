#pragma once
/// @file io/progress.hpp
/// Human progress on stderr: a one-line bar with rate and ETA when stderr is a terminal, a plain
/// line every few seconds otherwise, nothing when disabled (`--quiet`).
///
///   ProgressBar bar("pretrain", total_updates, /*enabled=*/!quiet);
///   for (...) { ...; bar.update(i + 1, "loss 0.123"); }
///   bar.finish();

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace synthrl {

class ProgressBar {
 public:
  using Clock = std::chrono::steady_clock;

  ProgressBar(std::string label, std::int64_t total, bool enabled = true,
              double plain_interval_seconds = 5.0)
      : label_(std::move(label)),
        total_(total),
        enabled_(enabled),
        tty_(::isatty(STDERR_FILENO) == 1),
        interval_(plain_interval_seconds),
        start_(Clock::now()),
        last_(start_) {}

  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ~ProgressBar() { finish(); }

  /// Reports `done` of `total` units; `extra` is appended (losses, last score).
  void update(std::int64_t done, std::string_view extra = {}) {
    done_ = done;
    if (!enabled_ || finished_) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (tty_ ? since < 0.1 && done < total_ : since < interval_ && done < total_) return;
    last_ = now;
    print(now, extra);
  }

  /// Prints the final state once (idempotent).
  void finish(std::string_view extra = {}) {
    if (!enabled_ || finished_) return;
    print(Clock::now(), extra);
    if (tty_) std::fputc('\n', stderr);
    finished_ = true;
  }

  double elapsed_seconds() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }

 private:
  static std::string format_seconds(double s) {
    if (!(s >= 0) || s > 1e8) return "?";
    char buf[32];
    const long t = static_cast<long>(s + 0.5);
    if (t >= 3600)
      std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else
      std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
    return buf;
  }

  void print(Clock::time_point now, std::string_view extra) {
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = el > 0 ? static_cast<double>(done_) / el : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : -1.0;
    const double frac = total_ > 0 ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
    std::string line;
    if (tty_) {
      constexpr int kWidth = 24;
      const int fill = static_cast<int>(frac * kWidth);
      line = "\r" + label_ + " [" + std::string(fill, '#') + std::string(kWidth - fill, '.') + "] ";
    } else {
      line = label_ + ": ";
    }
    char buf[160];
    std::snprintf(buf, sizeof buf, "%lld/%lld (%.0f%%) %.1f/s elapsed %s eta %s",
                  static_cast<long long>(done_), static_cast<long long>(total_), 100.0 * frac, rate,
                  format_seconds(el).c_str(), format_seconds(eta).c_str());
    line += buf;
    if (!extra.empty()) line.append("  ").append(extra);
    if (tty_)
      line += "\x1b[K";  // clear the rest of the line
    else
      line += '\n';
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
  }

  std::string label_;
  std::int64_t total_ = 0, done_ = 0;
  bool enabled_, tty_, finished_ = false;
  double interval_;
  Clock::time_point start_, last_;
};

}  // namespace synthrl
