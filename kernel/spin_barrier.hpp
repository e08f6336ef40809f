// The time loop's barrier between its threads. libgomp's costs ~1-1.5 us a pass even for
// one thread (docs/performance.md), this one about a cache line's trip between the cores: each thread counts its passes on a line of its own
// and waits until every other thread's count has caught up. Counts only grow, so nothing
// is reset between passes; every thread must pass the same number of times. A wait longer
// than a step's work (the other thread descheduled on a busy machine) yields the core.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

namespace vd {

template <int kThreads>
class SpinBarrier {
 public:
  explicit SpinBarrier(int threads) : threads_(threads) {}

  void wait(int tid) {
    const std::uint64_t pass = passes_[tid].count.load(std::memory_order_relaxed) + 1;
    passes_[tid].count.store(pass, std::memory_order_release);
    for (int t = 0; t < threads_; ++t)
      for (int spins = 0; passes_[t].count.load(std::memory_order_acquire) < pass; ++spins) {
        if (spins < kSpinsBeforeYield) pause();
        else std::this_thread::yield();
      }
  }

 private:
  static constexpr int kSpinsBeforeYield = 1 << 12;  // 76 us of pause instructions here
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  struct alignas(64) Passes {
    std::atomic<std::uint64_t> count{0};
  };
  Passes passes_[kThreads];
  int threads_;
};

}  // namespace vd
