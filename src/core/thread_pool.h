// thread_pool.h — a small persistent pool for the simulation's data-parallel loops.
// ThreadPool(T) keeps T-1 worker threads; run(parts, fn) calls fn(0) .. fn(parts-1) and
// returns when all have finished. The calling thread takes part too: parts are claimed one
// at a time from a counter, so a worker the OS has not scheduled yet never holds the caller
// up (the caller runs the parts nobody claimed). Which thread runs a part never changes what
// the part computes — the parts themselves are fixed by the caller (parallel.h) — so results
// do not depend on timing. Idle workers spin for a few tens of microseconds after a task
// (the loops of a step come back to back), then sleep on a condition variable: an idle pool
// burns no CPU. An exception thrown by a part is rethrown by run() after every part
// finished: the lowest part's, the one the parts run in order would have thrown first.
// Header-only (core is an interface library).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace partsim {

// A non-owning reference to a callable void(int), so run() allocates nothing.
class PartFn {
 public:
  template <typename F>
  explicit PartFn(F& f)
      : obj_(static_cast<void*>(&f)), call_([](void* o, int k) { (*static_cast<F*>(o))(k); }) {}
  void operator()(int k) const { call_(obj_, k); }

 private:
  void* obj_;
  void (*call_)(void*, int);
};

class ThreadPool {
 public:
  static constexpr int kMaxThreads = 256;
  static constexpr int kMaxParts = 0xffff;

  explicit ThreadPool(int threads)
      : size_(threads < 1 ? 1 : (threads > kMaxThreads ? kMaxThreads : threads)) {
    for (int k = 1; k < size_; ++k) workers_.emplace_back([this] { workerLoop(); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      stop_.store(true);
      post(0);
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return size_; }

  // Runs fn(0) .. fn(parts-1), parts <= kMaxParts, on the pool's threads (each part once,
  // on whichever thread claims it first); returns when all are done.
  // Called from inside a part, or while another thread is using the pool, it runs the parts
  // one after another on the calling thread instead (the same results: parts never depend
  // on each other).
  void run(int parts, PartFn fn) {
    if (parts <= 0) return;
    if (parts == 1 || size_ == 1 || parts > kMaxParts || insidePartFlag() || busy_.exchange(true)) {
      for (int k = 0; k < parts; ++k) fn(k);
      return;
    }
    errors_.assign(static_cast<std::size_t>(parts), nullptr);
    task_ = &fn;
    done_.store(0, std::memory_order_relaxed);
    std::uint32_t generation;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      generation = post(parts);
    }
    wake_.notify_all();
    runClaimed(generation);
    waitUntilDone(parts);
    task_ = nullptr;
    busy_.store(false);
    for (int k = 0; k < parts; ++k)
      if (errors_[static_cast<std::size_t>(k)])
        std::rethrow_exception(errors_[static_cast<std::size_t>(k)]);
  }

 private:
  // How long an idle thread spins before it sleeps: longer than the gap between two loops of
  // a step, much shorter than the gap between two frames.
  static constexpr std::chrono::microseconds kSpin{50};

  // The claim word: generation (32 bits) | parts (16) | next unclaimed part (16).
  static std::uint32_t generationOf(std::uint64_t w) { return static_cast<std::uint32_t>(w >> 32); }
  static int partsOf(std::uint64_t w) { return static_cast<int>((w >> 16) & 0xffff); }
  static int nextOf(std::uint64_t w) { return static_cast<int>(w & 0xffff); }

  // A new task of `parts` parts (0: none, to wake the workers for stop_); under mutex_.
  std::uint32_t post(int parts) {
    const std::uint32_t g = generationOf(claim_.load(std::memory_order_relaxed)) + 1;
    claim_.store((std::uint64_t{g} << 32) | (static_cast<std::uint64_t>(parts) << 16),
                 std::memory_order_release);
    return g;
  }

  static bool& insidePartFlag() {
    thread_local bool inside = false;
    return inside;
  }

  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#else
    std::this_thread::yield();
#endif
  }

  // Spins until pred() or kSpin has passed; returns pred().
  template <typename Pred>
  static bool spinFor(Pred pred) {
    const auto until = std::chrono::steady_clock::now() + kSpin;
    for (int i = 0;; ++i) {
      if (pred()) return true;
      pause();
      if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) return pred();
    }
  }

  // Claims and runs parts of task `generation` until none is left.
  void runClaimed(std::uint32_t generation) {
    std::uint64_t w = claim_.load(std::memory_order_acquire);
    for (;;) {
      if (generationOf(w) != generation || nextOf(w) >= partsOf(w)) return;
      if (!claim_.compare_exchange_weak(w, w + 1, std::memory_order_acq_rel,
                                        std::memory_order_acquire))
        continue;  // w now holds the current word
      const int k = nextOf(w), parts = partsOf(w);
      insidePartFlag() = true;
      try {
        (*task_)(k);  // task_ stays valid: run() waits for this part before it returns
      } catch (...) {
        errors_[static_cast<std::size_t>(k)] = std::current_exception();
      }
      insidePartFlag() = false;
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == parts) {
        std::lock_guard<std::mutex> lk(mutex_);  // no lost wake-up against waitUntilDone
        finished_.notify_one();
      }
      w = claim_.load(std::memory_order_acquire);
    }
  }

  void waitUntilDone(int parts) {
    const auto done = [&] { return done_.load(std::memory_order_acquire) == parts; };
    if (spinFor(done)) return;
    std::unique_lock<std::mutex> lk(mutex_);
    finished_.wait(lk, done);
  }

  void workerLoop() {
    std::uint32_t seen = 0;  // generation 0 is no task; not read here: a thread that starts
                             // late must still see the tasks (or the stop) posted before
    for (;;) {
      const auto posted = [&] {
        return generationOf(claim_.load(std::memory_order_acquire)) != seen;
      };
      if (!spinFor(posted)) {
        std::unique_lock<std::mutex> lk(mutex_);
        wake_.wait(lk, posted);
      }
      if (stop_.load()) return;
      seen = generationOf(claim_.load(std::memory_order_acquire));
      runClaimed(seen);
    }
  }

  const int size_;
  std::vector<std::thread> workers_;
  std::vector<std::exception_ptr> errors_;  // per part; each written by the part's runner
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::atomic<std::uint64_t> claim_{0};
  std::atomic<int> done_{0};
  std::atomic<bool> busy_{false};
  std::atomic<bool> stop_{false};
  PartFn* task_ = nullptr;  // written before the claim word is posted (release)
};

}  // namespace partsim
