#pragma once
/// @file algo/cql/detail/two_lane.hpp
/// Runs two tasks in parallel on a persistent worker thread (or in sequence with one lane).
/// `run(f0, f1)` executes f0 on the calling thread and f1 on the worker, then waits; no
/// allocation per call (the task is passed as a pointer plus a trampoline). An exception in
/// either task is rethrown in the caller after both finished.
/// The lanes are the parallelism: `EigenSingleThread` (held by the CQL learner and pre-trainer
/// around each update) makes Eigen's own products single-threaded for that time and restores
/// the previous setting afterwards. This matters only when Eigen is built with OpenMP
/// (synthrl::openmp): lanes then never oversubscribe the cores, and every product sums in the
/// same order whatever the lane count.

#include <Eigen/Core>

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

namespace synthrl::detail {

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
  explicit TwoLane(int lanes = 2) : lanes_(lanes < 2 ? 1 : 2) {
    if (lanes_ == 2) worker_ = std::thread([this] { loop(); });
  }
  TwoLane(const TwoLane&) = delete;
  TwoLane& operator=(const TwoLane&) = delete;
  ~TwoLane() {
    if (worker_.joinable()) {
      {
        std::lock_guard<std::mutex> lk(mu_);
        stop_ = true;
      }
      cv_.notify_all();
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
    {
      std::lock_guard<std::mutex> lk(mu_);
      task_ = static_cast<void*>(&f1);
      call_ = [](void* p) { (*static_cast<std::remove_reference_t<F1>*>(p))(); };
      pending_ = true;
      error_ = nullptr;
    }
    cv_.notify_all();
    std::exception_ptr mine;
    try {
      f0();
    } catch (...) {
      mine = std::current_exception();
    }
    std::unique_lock<std::mutex> lk(mu_);
    done_cv_.wait(lk, [this] { return !pending_; });
    if (mine) std::rethrow_exception(mine);
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lk(mu_);
    for (;;) {
      cv_.wait(lk, [this] { return stop_ || pending_; });
      if (stop_) return;
      void* task = task_;
      void (*call)(void*) = call_;
      lk.unlock();
      std::exception_ptr err;
      try {
        call(task);
      } catch (...) {
        err = std::current_exception();
      }
      lk.lock();
      error_ = err;
      pending_ = false;
      done_cv_.notify_all();
    }
  }

  int lanes_;
  std::thread worker_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  void* task_ = nullptr;
  void (*call_)(void*) = nullptr;
  bool pending_ = false, stop_ = false;
  std::exception_ptr error_;
};

}  // namespace synthrl::detail
