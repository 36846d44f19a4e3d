// block_forces.h — fast layer: the forces of a separable ParticleSystem (every force a
// PerParticleForce, sim/force.h) on one block of particles [begin, end), into the block's own
// accumulators, for ParticleBlock (sim/fast/particle_block.h).
// The reference is ParticleSystem::computeForces restricted to the block: clear, each
// force's applyRange in order, the contact forces. Where the system has one or two forces
// and each is gravity (f += m g) or viscous drag (f -= k v), the forces (and the gather
// f · (1/m)) run as one fused loop with the same operations in the same order per element:
// the same bits, in one pass over memory.
#pragma once

#include <cstddef>
#include <vector>

#include "sim/particle_system.h"

namespace partsim::fast {

// Whether BlockForces::endCollisions knows every potential of ps: each force with one is gravity
// (-m g·x).
bool rangeEnergy(const ParticleSystem& ps);
// Whether the forces of ps run as BlockForces' fused loop: one or two, each gravity or drag
// (functions of m and v alone).
bool fusedForcesOnly(const ParticleSystem& ps);

class BlockForces {
 public:
  // Reads ps.forces() once; build it after the forces are added.
  explicit BlockForces(ParticleSystem& ps);
  std::size_t forceCount() const { return forces_.size(); }

  // Clear, apply every force at time t, then the contact forces, on particles [begin, end)
  // into fBlock (fBlock[3 (i - begin) + k] for particle i; ps.f and ps.t are not touched).
  // Each force's time is added to seconds[k] (not to the force: blocks may run on several
  // threads at once, the caller adds them up); seconds may be null: not timed. A force's
  // `calls` counts the blocks starting at 0, so it counts whole-system evaluations.
  void forces(std::size_t begin, std::size_t end, double t, double* fBlock, double* seconds);
  // The accelerations f/m of [begin, end) into a in one loop, when the forces are fusable
  // and none of these particles rests on a collider (the contact forces need f first). The
  // loop's time is shared equally among the forces in seconds (null: not timed). Returns
  // false, having done nothing, otherwise.
  bool fusedAccel(std::size_t begin, std::size_t end, double* a, double* seconds);
  // Under the same conditions, symplectic Euler's step of [begin, end) in that loop: per
  // component a = f (1/m), v += h a, x += h v (solvers/fast/symplectic_euler_in_place.cpp's
  // operations, each particle's update needing only its own force). Returns false, having
  // done nothing, otherwise.
  bool fusedStep(std::size_t begin, std::size_t end, double h, double* seconds);

  // The energy balance's terms (World::EnergyBalance) on particles [begin, end), for a World
  // that steps in blocks. power(): Σ f_nc · v of the non-conservative forces and of the
  // resting-contact forces at the current state and time t (ParticleSystem::
  // nonConservativePower restricted to the range; the flags a contact evaluation sets are
  // put back). Around a collision pass: beginCollisions() returns the power before the
  // collisions (and with keep, keeps the state), endCollisions() the power after them and,
  // where the state was kept, how much World::energy they changed (needs rangeEnergy(ps)).
  // Each sum runs over the range alone, so the blocks' total equals the whole-system value
  // up to rounding.
  struct CollisionTerms {
    double after = 0.0, change = 0.0;
  };
  double power(std::size_t begin, std::size_t end, double t);
  double beginCollisions(std::size_t begin, std::size_t end, double t, bool keep);
  CollisionTerms endCollisions(std::size_t begin, std::size_t end, double t, bool kept);
  // The sum of the gravity forces' accelerations into g (3 values).
  void gravity(double* g) const;
  // Particle i's force, the fused loop's operations for one particle (fusedForcesOnly only).
  void fusedForce(std::size_t i, double* fi) const;
  // The power of the fused drag terms at Σ |v|² = speed2: P = Σ_drag -k Σ |v|² (gravity is
  // conservative); what power() adds for the forces.
  double dragPower(double speed2) const;
  // While capturing (fusedForcesOnly and one surface per particle only), the contact forces
  // of forces() also add their power P = Σ f_contact · v to captured(), as contactPower sums
  // it (the power() of the state they are evaluated at, less the forces' part).
  void startCapture() { capturing_ = true, captured_ = 0.0; }
  void stopCapture() { capturing_ = false; }
  double captured() const { return captured_; }
  static constexpr std::size_t kTile = 128;  // particles per pass of the balance's terms

  // A force's fused form: f += m g (Weight) or f -= k v (Drag); None: not fusable.
  struct Term {
    enum class Kind { None, Weight, Drag };
    Kind kind = Kind::None;
    double g[3] = {0.0, 0.0, 0.0};  // Weight
    double k = 0.0;                 // Drag
  };

 private:
  double forcePower(std::size_t begin, std::size_t end, double t);
  double contactPower(std::size_t begin, std::size_t end, double t);
  bool restingInMotion(std::size_t begin, std::size_t end) const;  // a resting particle has v != 0
  // The contact forces of [begin, end) into fBlock (ParticleSystem::applyContactForces, or
  // its branch-free form where particles touch one surface each).
  void contacts(std::size_t begin, std::size_t end, double* fBlock);
  enum class FusedOut { Forces, Accel, Step };  // what fused() writes (fusedLoop's Out)
  bool fused(std::size_t begin, std::size_t end, FusedOut what, double h, double* out,
             double* seconds);
  bool restingIn(std::size_t begin, std::size_t end) const;  // a particle of the range rests
  ParticleSystem& ps_;
  std::vector<PerParticleForce*> forces_;
  std::vector<Term> terms_;
  bool fusable_ = false;                // one or two forces (not none), each with a fused form
  std::vector<const double*> gravity_;  // g of each gravity force, for endCollisions()
  std::vector<double> x0_, v0_;         // beginCollisions's state of the range
  bool capturing_ = false;              // startCapture
  double captured_ = 0.0;
};

}  // namespace partsim::fast
