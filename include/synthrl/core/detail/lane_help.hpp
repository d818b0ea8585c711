#pragma once
/// @file core/detail/lane_help.hpp
/// Work sharing inside a two-lane phase. `LaneHelp::run(lanes, f0, f1)` runs f0(side) on lane
/// 0 and f1(side) on lane 1 like TwoLane::run, but a lane whose task is done does not just wait
/// for the other: it serves the other task's offers. A task offers work with
/// `side.split(mine, other)`: when the other lane is serving, `other` runs there while `mine`
/// runs here, and split returns after both; otherwise both run here, `other` first.
/// So a phase of two equal tasks does not wait for the slower lane's whole task (a VM's vCPU
/// slowed by a neighbour), and a phase with one task (f1 empty) uses both lanes at its split
/// points. The two pieces of a split must write disjoint data: then the result has the same
/// bits whichever lane runs which piece, and whatever the lane count. Offered pieces must not
/// split again. An exception in a piece or task is rethrown by run after both lanes finished.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <thread>
#include <type_traits>

#include "synthrl/core/detail/two_lane.hpp"

namespace synthrl::detail {

class LaneHelp {
 public:
  /// A task's handle for offering work to the other lane (default: no other lane).
  class Side {
   public:
    Side() = default;
    /// Runs `mine` here and `other` on the other lane if it is serving, else both here.
    template <class Mine, class Other>
    void split(Mine&& mine, Other&& other) {
      if (help_ == nullptr || !help_->serving_[1 - me_].load(std::memory_order_acquire)) {
        other();
        mine();
        return;
      }
      Slot& slot = help_->slot_[1 - me_];
      slot.job = static_cast<void*>(&other);
      slot.call = [](void* p) { (*static_cast<std::remove_reference_t<Other>*>(p))(); };
      slot.error = nullptr;
      const std::uint32_t ticket = slot.posted.load(std::memory_order_relaxed) + 1;
      slot.posted.store(ticket, std::memory_order_release);
      std::exception_ptr mine_error;
      try {
        mine();
      } catch (...) {
        mine_error = std::current_exception();
      }
      while (slot.done.load(std::memory_order_acquire) != ticket) cpu_pause();
      if (mine_error) std::rethrow_exception(mine_error);
      if (slot.error) std::rethrow_exception(slot.error);
    }

    /// The two-lane interface of TwoLane (Adam::step(lanes), ...): split(f0, f1).
    template <class F0, class F1>
    void run(F0&& f0, F1&& f1) {
      split(f0, f1);
    }

   private:
    friend class LaneHelp;
    Side(LaneHelp* help, int me) : help_(help), me_(me) {}
    LaneHelp* help_ = nullptr;
    int me_ = 0;
  };

  LaneHelp() = default;
  LaneHelp(const LaneHelp&) = delete;
  LaneHelp& operator=(const LaneHelp&) = delete;

  /// f0(Side&) on lane 0, f1(Side&) on lane 1, each lane serving the other's offers once done.
  template <class F0, class F1>
  void run(TwoLane& lanes, F0&& f0, F1&& f1) {
    if (lanes.lanes() == 1) {
      Side none;
      f0(none);
      f1(none);
      return;
    }
    finished_.store(0, std::memory_order_relaxed);
    std::exception_ptr error[2];
    lanes.run([&] { error[0] = task(0, f0); }, [&] { error[1] = task(1, f1); });
    for (auto& e : error)
      if (e) std::rethrow_exception(e);
  }

 private:
  // A piece offered to one lane: written before `posted` (release), read after (acquire).
  struct alignas(64) Slot {
    void* job = nullptr;
    void (*call)(void*) = nullptr;
    std::exception_ptr error;
    std::atomic<std::uint32_t> posted{0}, done{0};
  };

  template <class F>
  std::exception_ptr task(int me, F& f) {
    std::exception_ptr error;
    Side side(this, me);
    try {
      f(side);
    } catch (...) {
      error = std::current_exception();
    }
    serve(me);
    return error;
  }

  // Runs the other lane's offers until both tasks are done. The other lane cannot finish while
  // an offer of its is pending (split waits for it), so no offer is left behind. Spins as long
  // as TwoLane does, then also yields the core between checks (a long task on the other lane).
  void serve(int me) {
    Slot& slot = slot_[me];
    serving_[me].store(true, std::memory_order_release);
    finished_.fetch_add(1, std::memory_order_acq_rel);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::microseconds(TwoLane::kSpinMicros);
    for (int i = 0;; ++i) {
      const std::uint32_t ticket = slot.posted.load(std::memory_order_acquire);
      if (ticket != slot.done.load(std::memory_order_relaxed)) {
        try {
          slot.call(slot.job);
        } catch (...) {
          slot.error = std::current_exception();
        }
        slot.done.store(ticket, std::memory_order_release);
        continue;
      }
      if (finished_.load(std::memory_order_acquire) == 2) break;
      if ((i & 63) == 63 && std::chrono::steady_clock::now() > until)
        std::this_thread::yield();
      else
        cpu_pause();
    }
    serving_[me].store(false, std::memory_order_relaxed);
  }

  Slot slot_[2];  // slot_[i]: offers to lane i
  alignas(64) std::atomic<bool> serving_[2] = {false, false};
  alignas(64) std::atomic<int> finished_{0};
};

}  // namespace synthrl::detail
