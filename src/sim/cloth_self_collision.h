// cloth_self_collision.h — cloth self-collision, a World stage after the step: no two cloth
// particles that are not joined by a spring come closer than the cloth's thickness, so a
// cloth folds and piles without passing through itself (and cloths with self_collision do
// not pass through each other). Why this method: docs/notes-sim.md#cloth-self-collision.
//   1. pairs   the pairs that come within 1.5 × their minimum distance along the step's
//              straight path x0 -> x1 (continuous detection: a step longer than the
//              thickness cannot skip a contact). Candidates come, at every step, from the
//              spheres about each particle's halfway point (relative to the cloths' mean
//              motion) whose radius holds its motion (sim/spatial_hash.h): a pair that comes
//              near in the step has overlapping spheres. Pairs joined by a spring are the
//              spring's business; a pair closer at rest than the thickness keeps its rest
//              distance as its minimum (Müller, Ten Minute Physics 15).
//   2. push    the step's motion is replayed in K substeps, K such that no pair moves more
//              than half its minimum distance relative to each other per substep; after
//              each, pairs closer than their minimum are pushed apart to it along the line
//              between them, weighted by inverse mass (Müller's position correction),
//              Gauss–Seidel in a fixed order.
//   3. damp    each pair that touched loses its approaching normal velocity (an inelastic
//              impulse) and tangential velocity by Coulomb friction against that impulse
//              (Bridson, Fedkiw & Anderson 2002, section 7.1): equal and opposite impulses,
//              Jacobi iterations, so momentum is kept and kinetic energy never grows.
//   4. rest    after the colliders, a particle pressed against others rests on them in the
//              next step, as on a collider (Witkin & Baraff's resting contact: the contact
//              force cancels its force into them, implicit-euler holds its velocity along
//              the contact normal), so a layer lies still on another instead of falling into
//              it and being pushed back out at every step.
// A particle resting on a collider or on the cloth (at the last step) is held there: a push
// or an impulse that would press it into its support goes all to its partner, so a pile
// rests on the ground. The colliders run after steps 1-3, before step 4.
// Limits: particles are points, so a layer could slip between the particles of another
// where the thickness is below ~0.71 × the grid spacing (scene-format.md); above 64 substeps
// (a relative speed over 32 thicknesses per step) a pair may still cross; a settled pile
// creeps by a few cm/s (docs/notes-sim.md). Single-threaded
// in a fixed order: the same bits on any thread count. Cost O(n + candidate pairs) per step,
// the candidates within 1.5 thicknesses plus the pair's motion of each other; position
// sweeps and velocity iterations stop early once one changes nothing.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sim/spatial_hash.h"

namespace partsim {

class ParticleSystem;

class ClothSelfCollision {
 public:
  struct Cloth {
    std::size_t first = 0, count = 0;  // its particles [first, first + count)
    double thickness = 0.02;           // m: the least distance of two unjoined particles
    // The particle pairs its springs join (global indices, any order): never tested.
    std::vector<std::pair<std::size_t, std::size_t>> joined;
  };
  // The cloths with self_collision; rest positions are read from ps now (as built).
  ClothSelfCollision(const ParticleSystem& ps, const std::vector<Cloth>& cloths);

  // Before the integrator: keeps the positions x0 at the start of the step.
  void beginStep(const ParticleSystem& ps);
  // After the integrator (x1, v1), before the colliders (which then put back any particle
  // pushed into one): pushes apart and damps the pairs that came too close during the step
  // (1-3 above).
  void apply(ParticleSystem& ps);
  // After the colliders: a particle pushed against others in this step rests on them in the
  // next (Witkin & Baraff's resting contact, as on a collider: ParticleState::resting, its
  // contact normal the mean direction from its partners, friction kFriction), unless it rests
  // on a collider. collidersCleared: the colliders have cleared the last step's contacts
  // (else this stage clears its own). Step 4 above.
  void markRestingContacts(ParticleSystem& ps, bool collidersCleared);

  // The particles step 4 marked as resting on the cloth: part of the state a step reads
  // (World::snapshot keeps them, so a retried frame starts from the same marks).
  const std::vector<std::uint32_t>& restingMarks() const { return marked_; }
  void setRestingMarks(const std::vector<std::uint32_t>& marks);

  std::string name() const { return "cloth self-collision"; }
  double seconds = 0.0;      // wall-clock time of the stage, summed over the steps
  double cpuSeconds = 0.0;   // its thread-CPU time (threadCpuSeconds), summed
  long long contacts = 0;    // pairs pushed apart, summed over the steps
  int lastSubsteps = 0;      // K of the last step (0: no pair came near)
  long long candidates = 0;  // pairs the broadphase found (step 1), summed over the steps
  long long pushTests = 0;   // pairs tested for a push (step 2), summed over the steps
  // Step 2's sweeps after the first of a substep skip the pairs found apart whose particles
  // no push has moved since (push would find them apart again): the same pushes, fewer
  // tests. false: every sweep tests every pair (the reference the tests compare with).
  bool skipApartPairs = true;

  // Cloth-on-cloth Coulomb friction coefficient of step 3.
  static constexpr double kFriction = 0.3;
  // Gauss–Seidel sweeps over the pairs per substep (positions), Jacobi iterations per step
  // (velocities), at most (a sweep or an iteration that changes nothing ends them), and the
  // most substeps per step.
  static constexpr int kIterations = 4;
  static constexpr int kVelocityIterations = 8;
  static constexpr int kMaxSubsteps = 64;

 private:
  struct Pair {
    std::uint32_t a, b;  // local indices
    double minDistance;
    bool touched;           // pushed apart at some substep of this step
    std::uint32_t apartAt;  // separate(): the substep's push count when last found apart
  };
  void findPairs(const ParticleSystem& ps);  // step 1
  // Adds pair (a, b), a < b, to pairs_ if it is tested at all and comes within reach.
  void addIfNear(const ParticleSystem& ps, std::uint32_t a, std::uint32_t b);
  void sortPairs();
  int substeps() const;  // K, from the largest relative motion of a pair
  // Whether a collider holds particle g against a correction along dir: resting on it and
  // pressed into it.
  static bool held(const ParticleSystem& ps, std::size_t g, const double* dir);
  // One position correction on y_; false if the pair was not too close (nothing moved).
  bool push(const ParticleSystem& ps, Pair& p);

  void separate(ParticleSystem& ps, int substeps);               // step 2
  void dampApproach(ParticleSystem& ps);                         // step 3
  void markContacts(ParticleSystem& ps, bool collidersCleared);  // step 4
  // One pair's inelastic impulse with friction from the current velocities: the changes of
  // a's and b's velocity; false if the pair is not approaching.
  bool pairImpulse(const ParticleSystem& ps, const Pair& p, double* dva, double* dvb) const;
  void buildJoinedMasks();  // joinedMask_ and offsetBit_, from adj_
  void dropJoinedAndFar();  // from hashPairs_: the pairs a spring joins, and far ones
  bool joined(std::uint32_t a, std::uint32_t b) const {  // a < b; no branch with the masks
    if (joinedMask_.empty()) return joinedInAdj(a, b);
    const std::size_t offset = std::min<std::size_t>(b - a, offsetBit_.size() - 1);
    return (joinedMask_[a] & offsetBit_[offset]) != 0;
  }
  bool joinedInAdj(std::uint32_t a, std::uint32_t b) const;  // by a search of adj_
  double minDistance(std::uint32_t a, std::uint32_t b) const;

  // The model, by local index l (the cloths' particles, in order).
  std::vector<std::size_t> global_;            // l -> particle index
  std::vector<std::uint32_t> cloth_;           // l -> which cloth
  std::vector<double> thickness_;              // per cloth
  std::vector<double> rest_;                   // 3 per l: positions at rest
  std::vector<std::uint32_t> adjStart_, adj_;  // l's spring partners: adj_[adjStart_[l] ...]
  // Scratch of one step.
  std::vector<double> x0_, d_;          // 3 per l: position at the step's start, motion over it
  std::vector<double> moved_;           // per l: |motion - the mean motion|
  std::vector<double> y_, push_;        // 3 per l: replayed position, accumulated push
  std::vector<double> dv_;              // 3 per l: a Jacobi iteration's velocity change
  std::vector<std::uint32_t> touches_;  // per l: touched pairs (only while damping)
  std::vector<std::uint32_t> movedAt_;  // per l: separate()'s push count at its last push
  std::vector<std::uint8_t> involved_;
  std::vector<std::uint32_t> involvedList_;
  // The particles markRestingContacts set resting (local), in this and the last step, and
  // per particle whether it is one of marked_ (between the calls: of this step's marks).
  std::vector<std::uint32_t> marked_, lastMarked_;
  std::vector<std::uint8_t> onCloth_;
  std::vector<double> restNormal_;  // 3 per l: the sum of its contacts' directions
  // The broadphase's spheres: per l the point halfway along its step relative to the mean
  // motion (3 each) and the radius that holds every pair it can meet in the step.
  std::vector<double> mid_, radius_;
  double tMax_ = 0.0;  // the largest thickness
  std::vector<SpatialHash::Pair> hashPairs_;
  std::vector<std::uint32_t> pairStart_;  // sortPairs' counting sort
  std::vector<Pair> sorted_;
  // Which pairs a spring joins, as a mask per particle over the distinct index offsets of
  // the joined pairs (a grid cloth has six: 1, 2 and 2 rows, a row and its neighbours):
  // (a, a + offsets[k]) is joined iff bit k of joinedMask_[a]; offsetBit_[o] = 1 << k for
  // o = offsets[k], else 0 (the last entry, 0, stands for every larger offset).
  // Empty (then adj_ is searched) where there are more than 64 offsets.
  std::vector<std::uint64_t> joinedMask_;
  std::vector<std::uint64_t> offsetBit_;
  std::vector<Pair> pairs_;    // this step's: those of the list that come within reach
  double mostRelative_ = 0.0;  // the largest |relative motion| / minimum distance of a pair
  SpatialHash hash_;
};

}  // namespace partsim
