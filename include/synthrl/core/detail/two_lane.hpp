#pragma once
/// @file core/detail/two_lane.hpp
/// Runs two tasks in parallel on a persistent worker thread (or in sequence with one lane).
/// `run(f0, f1)` executes f0 on the calling thread and f1 on the worker, then waits; no
/// allocation per call (the task is passed as a pointer plus a trampoline). An exception in
/// either task is rethrown in the caller after both finished.
/// Hand-over: a task generation counter in an atomic; each side spins for up to kSpinMicros before
/// sleeping on it (futex), so the many short tasks of one update are not delayed by wake-ups.
/// The lanes are the parallelism: `EigenSingleThread` (held by the CQL learner, the pre-trainer and
/// the DT trainer around each update) makes Eigen's own products single-threaded for that time and
/// restores the previous setting afterwards. This matters only when Eigen is built with OpenMP
/// (synthrl::openmp): lanes then never oversubscribe the cores, and every product sums in the
/// same order whatever the lane count.

#include <Eigen/Core>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <thread>
#include <utility>

namespace synthrl::detail {

/// A spin-wait hint to the core (x86 `pause`; nothing elsewhere).
inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

/// RAII: Eigen products single-threaded while alive (no-op without OpenMP).
class EigenSingleThread {
 public:
  EigenSingleThread() {
#ifdef _OPENMP
    prev_ = Eigen::nbThreads();
    Eigen::setNbThreads(1);
#endif
  }
  ~EigenSingleThread() {
#ifdef _OPENMP
    Eigen::setNbThreads(prev_);
#endif
  }
  EigenSingleThread(const EigenSingleThread&) = delete;
  EigenSingleThread& operator=(const EigenSingleThread&) = delete;

 private:
  [[maybe_unused]] int prev_ = 1;
};

class TwoLane {
 public:
  /// A waiting side spins this long before sleeping: longer than the serial work between two
  /// hand-overs, so the worker is awake when the next task comes (measurements:
  /// benchmarks/README.md, "Two-lane speedup in one run").
  static constexpr int kSpinMicros = 2000;
  explicit TwoLane(int lanes = 2) : lanes_(lanes < 2 ? 1 : 2) {
    if (lanes_ == 2) worker_ = std::thread([this] { loop(); });
  }
  TwoLane(const TwoLane&) = delete;
  TwoLane& operator=(const TwoLane&) = delete;
  ~TwoLane() {
    if (worker_.joinable()) {
      stop_.store(true, std::memory_order_relaxed);
      posted_.fetch_add(1, std::memory_order_release);
      posted_.notify_one();
      worker_.join();
    }
  }

  int lanes() const { return lanes_; }

  template <class F0, class F1>
  void run(F0&& f0, F1&& f1) {
    if (lanes_ == 1) {
      f0();
      f1();
      return;
    }
    task_ = static_cast<void*>(&f1);
    call_ = [](void* p) { (*static_cast<std::remove_reference_t<F1>*>(p))(); };
    error_ = nullptr;
    const std::uint32_t gen = posted_.load(std::memory_order_relaxed) + 1;
    posted_.store(gen, std::memory_order_release);
    posted_.notify_one();
    std::exception_ptr mine;
    try {
      f0();
    } catch (...) {
      mine = std::current_exception();
    }
    spin_then_wait(done_, [gen](std::uint32_t v) { return v == gen; });
    if (mine) std::rethrow_exception(mine);
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  // Waits until `done(value of a)` holds: spins for up to kSpinMicros, then sleeps on the atomic.
  template <class Done>
  static void spin_then_wait(const std::atomic<std::uint32_t>& a, Done done) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicros);
    for (int i = 0;; ++i) {
      const std::uint32_t v = a.load(std::memory_order_acquire);
      if (done(v)) return;
      if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) {
        a.wait(v, std::memory_order_acquire);
        continue;
      }
      cpu_pause();
    }
  }

  void loop() {
    for (std::uint32_t seen = 0;;) {
      spin_then_wait(posted_, [seen](std::uint32_t v) { return v != seen; });
      seen = posted_.load(std::memory_order_acquire);
      if (stop_.load(std::memory_order_relaxed)) return;
      try {
        call_(task_);
      } catch (...) {
        error_ = std::current_exception();
      }
      done_.store(seen, std::memory_order_release);
      done_.notify_one();
    }
  }

  int lanes_;
  std::thread worker_;
  std::atomic<std::uint32_t> posted_{0}, done_{0};
  std::atomic<bool> stop_{false};
  void* task_ = nullptr;  // written before posted_ (release), read after (acquire)
  void (*call_)(void*) = nullptr;
  std::exception_ptr error_;
};

}  // namespace synthrl::detail
