// stop_flag.h — a request to stop a long computation early, set asynchronously (app/interrupt.h
// sets it from the SIGINT/SIGTERM handler) and polled by the loops that can run for long:
// World::advanceTo after every step, the world build every kStopPollParticles particles,
// pairwise attraction per tile and implicit Euler's CG per iteration. Each poll is one relaxed
// atomic load. Whoever polls it and stops throws InterruptedError (core/error.h), or, inside
// a parallel loop or a solver, skips the rest of its work and leaves the throw to the World.
#pragma once

#include <atomic>
#include <string>

#include "core/error.h"

namespace partsim {

class StopFlag {
 public:
  // Async-signal-safe (a lock-free atomic): `signal` is the signal that asked (any value > 0).
  void request(int signal) { signal_.store(signal, std::memory_order_relaxed); }
  bool requested() const { return signal_.load(std::memory_order_relaxed) != 0; }
  int signal() const { return signal_.load(std::memory_order_relaxed); }
  void clear() { signal_.store(0, std::memory_order_relaxed); }
  // Throws InterruptedError("interrupted <where>") when a stop was requested.
  void throwIfRequested(const std::string& where) const {
    if (requested()) throw InterruptedError("interrupted " + where, signal());
  }

 private:
  static_assert(std::atomic<int>::is_always_lock_free, "a signal handler stores into it");
  std::atomic<int> signal_{0};
};

// True when `flag` is set and a stop was requested (no flag: never).
inline bool isStopRequested(const StopFlag* flag) { return flag != nullptr && flag->requested(); }

// How many particles the world build places between two polls (a block of 20 M particles
// takes about a second to place).
inline constexpr long long kStopPollParticles = 1 << 16;

}  // namespace partsim
