// particle_block.h — fast layer: particles [begin, end) of a separable ParticleSystem (every
// force per-particle, ParticleSystem::separable) seen through the solver interface: its own
// state [x | v] of 3·(end - begin) each, derivEval on those particles alone, with its own
// force accumulators (so ps.f is left as it was; see kTile). An explicit integrator stepping
// each block gives exactly the step of the whole system (the same arithmetic per particle),
// while each block's data stays in cache through the step and the collisions after it: the
// World steps such systems this way (sim/fast/world_blocks.cpp), several blocks at once on
// the thread pool, each thread with its own ParticleBlock: a block writes only its particles
// and its own members (its time, accumulators and force timers), never ps.t, ps.f or a
// force's seconds.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "sim/fast/block_forces.h"
#include "sim/particle_system.h"
#include "solvers/ode_system.h"

namespace partsim::fast {

class ParticleBlock final : public OdeSystem {
 public:
  // Build it after the system's forces are added (BlockForces reads them once).
  explicit ParticleBlock(ParticleSystem& ps) : ps_(ps), forces_(ps) {}
  // Particles [begin, end), at time t (the step's start).
  void setRange(std::size_t begin, std::size_t end, double t) {
    begin_ = begin, end_ = end, t_ = t;
  }
  std::size_t dim() const override { return 6 * (end_ - begin_); }
  void getState(double* out) const override;
  void setState(const double* in, double t) override;  // and the block's time
  void derivEval(double* out) override;                // [v, f/m] of the block
  double time() const override { return t_; }
  double* positions() override { return ps_.x.data() + 3 * begin_; }
  double* velocities() override { return ps_.v.data() + 3 * begin_; }
  void accelEval(double* out) override;  // f/m of the block
  void setTime(double t) override { t_ = t; }
  // One symplectic-Euler step of the block, h: what SymplecticEulerInPlace::step does to it
  // (a = accelEval(); v += h a; x += h v; t += h), tile by tile, the update in the loop that
  // evaluates the forces where BlockForces::fusedStep applies (else right after the tile's
  // forces). Each particle's update needs only its own acceleration, so the per-element
  // operations and their order are the in-place step's: the same bits. One evaluation.
  void stepSymplecticEuler(double h);
  // Whether the forces are timed on this block (forceSeconds); the World times a sample of
  // the blocks only, as a clock read can cost as much as a force pass over a small block.
  void setTimed(bool timed) { timed_ = timed; }
  // The energy balance's terms of the block (BlockForces::power, beginCollisions,
  // endCollisions).
  double power(double t) { return forces_.power(begin_, end_, t); }
  double beginCollisions(double t, bool keep) {
    return forces_.beginCollisions(begin_, end_, t, keep);
  }
  BlockForces::CollisionTerms endCollisions(double t, bool kept) {
    return forces_.endCollisions(begin_, end_, t, kept);
  }
  void gravity(double* g) const { forces_.gravity(g); }
  const BlockForces& forces() const { return forces_; }
  // The next evaluation's contact power (BlockForces::startCapture): called before an
  // integrator's step whose first evaluation is at the step's start state (symplectic Euler),
  // startContactPower() is then the contact part of power() at the start of the step.
  void captureNextContactPower() { captureNext_ = true; }
  double startContactPower() const { return forces_.captured(); }
  // Seconds spent in each force (forces()[k]) since the last take; resets them.
  std::vector<double>& forceSeconds() { return seconds_; }
  // accelEval goes through the block in tiles of this many particles, each with its force
  // accumulators on the stack (3 kTile doubles), which stay in the L1 cache between the
  // clear, the force passes, the contact forces and the gather.
  static constexpr std::size_t kTile = 128;

 private:
  // body(b, e, seconds) for each tile [b, e) of the block in order (seconds: the force
  // timers, null when not timed), inside the contact-power capture when one was asked for.
  template <typename Body>
  void forEachTile(Body&& body) {
    seconds_.resize(forces_.forceCount());
    double* seconds = timed_ ? seconds_.data() : nullptr;
    if (captureNext_) forces_.startCapture();
    for (std::size_t b = begin_; b < end_; b += kTile) body(b, std::min(end_, b + kTile), seconds);
    if (captureNext_) forces_.stopCapture(), captureNext_ = false;
  }
  ParticleSystem& ps_;
  BlockForces forces_;
  std::size_t begin_ = 0, end_ = 0;
  double t_ = 0.0;
  bool timed_ = true;
  bool captureNext_ = false;     // captureNextContactPower
  std::vector<double> seconds_;  // per force, see forceSeconds
};

}  // namespace partsim::fast
