#pragma once
// A barrier for the threads of one team that waits on a shared counter: libgomp's barrier took
// 1.35 us on two threads of the 2-core machine of docs/speed.md, this one 0.2 us (a step of
// the 5000-particle silo is about 55 us on two threads). A waiter spins for about 75 us (a
// step's waits are a few), then sleeps until the last one arrives (std::atomic::wait, a futex
// here), so that a long wait leaves the core to others (more threads than processors sleep at
// once: reset()). Every write made before wait() by any thread is visible after it to all
// (release and acquire on the counter and on the generation).
#include <algorithm>
#include <atomic>
#include <thread>

namespace silo {

class SpinBarrier {
public:
  // For a team of threads threads; reset() only while no thread waits.
  explicit SpinBarrier(unsigned threads = 1) { reset(threads); }
  // More threads than the machine's processors: a waiter sleeps at once, as a spinning one
  // would hold a processor that a thread still to arrive may need (three threads on this
  // project's two cores ran at 0.19 of one's speed while they spun, at 0.56-0.79 so).
  void reset(unsigned threads) {
    threads_ = threads;
    spins_ = threads > processors() ? 0 : spin_limit;
  }

  void wait() {
    const unsigned gen = gen_.load(std::memory_order_acquire); // cannot move before we arrive
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == threads_) {
      arrived_.store(0, std::memory_order_relaxed);
      gen_.store(gen + 1, std::memory_order_release);
      gen_.notify_all(); // (no system call where nobody sleeps)
      return;
    }
    for (unsigned spins = 0; spins < spins_; ++spins) {
      if (gen_.load(std::memory_order_acquire) != gen) return;
      pause();
    }
    while (gen_.load(std::memory_order_acquire) == gen) gen_.wait(gen, std::memory_order_acquire);
  }

private:
  static constexpr unsigned spin_limit = 4096; // pauses (18 ns each here), then it sleeps
  static unsigned processors() {
    static const unsigned n = std::max(1u, std::thread::hardware_concurrency());
    return n;
  }
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  alignas(64) std::atomic<unsigned> arrived_{0};
  alignas(64) std::atomic<unsigned> gen_{0};
  unsigned threads_ = 1, spins_ = spin_limit;
};

} // namespace silo
