#pragma once
/// @file synthetic/row_store.hpp
/// Rows of an implicit transition table, keyed by the context (c_1..c_k), k = 1..n, built on
/// demand by a caller-supplied builder and kept within a memory budget.
///
///   dense : every context has its own row (sum_k V^k rows of V entries), built up front in
///           parallel and then read-only (shared by all threads). Chosen when it fits the budget:
///           V = 100, n = 1: 100 rows; V = 10,000, n = 1 with 8-byte entries: 800 MB.
///   cached: a direct-mapped cache per thread, slot = hash(context) mod slots, `budget / threads`
///           bytes each; a miss rebuilds the row in its slot. Output never depends on the cache,
///           only speed does. V = 100,000 with the default 1 GiB budget keeps ~1,300 rows.

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl {

/// Rows of `Entry` (V per row) for contexts of 1..n tokens in [0, R) (R = V unless given).
/// @tparam Entry  trivially copyable row entry (double, AliasEntry, ...)
/// @tparam Build  callable `void(const std::int32_t* ctx, Index k, Entry* row)`; must be safe
///                to call concurrently (it only reads shared state).
template <class Entry, class Build>
class RowStore {
 public:
  RowStore(Index V, Index n, std::size_t budget_bytes, int threads, Build build)
      : RowStore(V, V, n, budget_bytes, threads, std::move(build)) {}
  /// Rows of length `V` for contexts of 1..n tokens in [0, range).
  RowStore(Index V, Index range, Index n, std::size_t budget_bytes, int threads, Build build)
      : V_(V), R_(range), n_(n), threads_(threads < 1 ? 1 : threads), build_(std::move(build)) {
    const double row_bytes = static_cast<double>(V) * sizeof(Entry);
    double contexts = 0, pw = 1;
    for (Index k = 1; k <= n && contexts < 1e18; ++k) {
      pw *= static_cast<double>(range);
      contexts += pw;
    }
    dense_ = contexts * row_bytes <= static_cast<double>(budget_bytes);
    if (dense_) {
      offsets_.assign(static_cast<std::size_t>(n + 1), 0);
      Index total = 0, p = 1;
      for (Index k = 1; k <= n; ++k) {
        offsets_[static_cast<std::size_t>(k)] = total;
        p *= range;
        total += p;
      }
      rows_ = total;
      data_.resize(static_cast<std::size_t>(total * V));
      build_all();
    } else {
      const double per_thread = static_cast<double>(budget_bytes) / threads_;
      const double slot_bytes = row_bytes + static_cast<double>(n + 1) * 4.0;
      slots_ = static_cast<Index>(per_thread / slot_bytes);
      if (slots_ < 1) slots_ = 1;
      if (static_cast<double>(slots_) > contexts) slots_ = static_cast<Index>(contexts);
      // calloc: untouched pages cost nothing until a slot is used.
      caches_.resize(static_cast<std::size_t>(threads_));
      for (auto& c : caches_) {
        c.keys.reset(static_cast<std::int32_t*>(
            std::calloc(static_cast<std::size_t>(slots_ * (n + 1)), sizeof(std::int32_t))));
        c.data.reset(
            static_cast<Entry*>(std::calloc(static_cast<std::size_t>(slots_ * V), sizeof(Entry))));
        if (!c.keys || !c.data)
          fail<InvalidArgument>("RowStore::RowStore", "row cache allocation (bytes)",
                                slots_ * (V * static_cast<Index>(sizeof(Entry)) + 4 * (n + 1)),
                                "available memory (lower cache_bytes)");
      }
    }
  }

  /// Row of the context `ctx[0..k)` (oldest first, 1 <= k <= n), as seen by thread `thread`.
  const Entry* get(const std::int32_t* ctx, Index k, int thread = 0) {
    if (dense_) return data_.data() + dense_index(ctx, k) * V_;
    Cache& c = caches_[static_cast<std::size_t>(thread)];
    std::uint64_t h = 0xCBF29CE484222325ULL ^ static_cast<std::uint64_t>(k);
    for (Index i = 0; i < k; ++i) h = (h ^ static_cast<std::uint32_t>(ctx[i])) * 0x100000001B3ULL;
    h ^= h >> 29;
    const Index slot = static_cast<Index>(h % static_cast<std::uint64_t>(slots_));
    std::int32_t* key = c.keys.get() + slot * (n_ + 1);
    Entry* row = c.data.get() + slot * V_;
    bool hit = key[0] == k;
    for (Index i = 0; hit && i < k; ++i) hit = key[i + 1] == ctx[i];
    if (!hit) {
      build_(ctx, k, row);
      key[0] = static_cast<std::int32_t>(k);
      for (Index i = 0; i < k; ++i) key[i + 1] = ctx[i];
      ++c.misses;
    }
    return row;
  }

  /// True if every row is stored (built up front).
  bool dense() const { return dense_; }
  /// Bytes held by the rows (and keys).
  std::size_t bytes() const {
    std::size_t b = data_.size() * sizeof(Entry);
    if (!dense_)
      b += caches_.size() * static_cast<std::size_t>(slots_) *
           (static_cast<std::size_t>(V_) * sizeof(Entry) + static_cast<std::size_t>(n_ + 1) * 4);
    return b;
  }
  /// Cache misses so far (cached mode; 0 when dense).
  std::uint64_t misses() const {
    std::uint64_t m = 0;
    for (const auto& c : caches_) m += c.misses;
    return m;
  }

 private:
  struct Free {
    void operator()(void* p) const { std::free(p); }
  };
  struct Cache {
    std::unique_ptr<std::int32_t[], Free> keys;  // (slots, n + 1): k, then the context
    std::unique_ptr<Entry[], Free> data;         // (slots, V)
    std::uint64_t misses = 0;
  };

  Index dense_index(const std::int32_t* ctx, Index k) const {
    Index id = 0;
    for (Index i = 0; i < k; ++i) id = id * R_ + ctx[i];
    return offsets_[static_cast<std::size_t>(k)] + id;
  }

  void build_all() {
    auto work = [this](Index begin, Index end) {
      std::vector<std::int32_t> ctx(static_cast<std::size_t>(n_));
      for (Index r = begin; r < end; ++r) {
        Index k = n_;
        while (k > 1 && r < offsets_[static_cast<std::size_t>(k)]) --k;
        Index id = r - offsets_[static_cast<std::size_t>(k)];
        for (Index i = k - 1; i >= 0; --i) {
          ctx[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(id % R_);
          id /= R_;
        }
        build_(ctx.data(), k, data_.data() + r * V_);
      }
    };
    const Index T = rows_ >= 64 ? threads_ : 1;
    if (T <= 1) {
      work(0, rows_);
      return;
    }
    std::vector<std::thread> pool;
    for (Index t = 0; t < T; ++t) pool.emplace_back(work, rows_ * t / T, rows_ * (t + 1) / T);
    for (auto& th : pool) th.join();
  }

  Index V_, R_, n_;
  Index threads_;
  Build build_;
  bool dense_ = false;
  Index rows_ = 0, slots_ = 0;
  std::vector<Index> offsets_;  // (n + 1,) first row of the contexts of length k
  std::vector<Entry> data_;     // dense: (rows, V)
  std::vector<Cache> caches_;   // cached: one per thread
};

}  // namespace synthrl
