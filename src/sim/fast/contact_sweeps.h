// contact_sweeps.h — fast layer: the particle contacts' velocity and position sweeps
// (sim/particle_contacts.h, passes 2 to 4: the impacts, the warm start, the sequential impulses
// and the projection) four contacts at a time in AVX2 lanes, over a run
// of contacts of one colour: no two of them share a particle, so doing them at once is doing
// them one after the other. Lane by lane the operations of the reference,
// ParticleContacts::solveContact (a sequential impulse with accumulated clamping, Catto 2005)
// and ParticleContacts::project (the position projection, Müller et al. 2007), in the same
// order; their branches (the early outs, the friction cone's clamp, the coincident centres'
// normal) are computed in every lane and blended, so each lane gets the scalar bits (IEEE
// division and square root round exactly; no fused multiply-add: the "avx2" target does not
// enable FMA, and the project builds with -ffp-contract=off). A lane's writes are blended with
// what it read: a lane that the reference leaves alone keeps its bits (even a −0 velocity).
// Collider contacts (i >= staticBase: infinite mass, a plane n·x = plane) and pairs mix in one
// group of four through masks. The last (count mod 4) contacts of a run are the caller's
// (the reference code), as is the leftover colour, whose contacts may share particles.
#pragma once

#include <cstddef>
#include <cstdint>

namespace partsim::fast {

// The records the sweeps read and write (ParticleContacts keeps its bodies and contacts in
// them: sim/particle_contacts.h says what each field is). 32 bytes each for the bodies: one
// 256-bit load.
struct ContactMotion {
  double v[3];
  double invMass;
};
struct ContactShape {
  double x[3];
  double radius;
};
struct ContactRow {    // 72 bytes
  std::uint32_t i, j;  // bodies; i >= staticBase names a collider
  double n[3];
  double gap;
  double lambdaN, lambdaT[3];
};

// What the projection reads of a contact (40 bytes instead of ContactRow's 72 and
// ContactInfo's plane: the projection's sweeps read them ten times a step, and at a million
// contacts that many bytes come from memory): its bodies, normal and collider plane.
struct ProjectRow {
  std::uint32_t i, j;
  double n[3];
  double plane;  // a collider's tangent plane n·x = plane (a pair: unused)
};

// What the sweeps read besides the contacts.
struct SweepBodies {
  ContactMotion* motion;
  ContactShape* shape;
  std::uint32_t staticBase;      // Contact::i from here on: collider i − staticBase
  const double* staticFriction;  // per collider
  double pairFriction;
  const double* plane;  // a collider contact q's tangent plane: plane[q · planeStride]
  std::size_t planeStride;
  double overlap;     // the projection leaves overlaps below overlap · (r_i + r_j) alone
  double coincident;  // centres closer than coincident · (r_i + r_j): along the contact normal
};

// True where the CPU has AVX2 (x86-64, GCC or Clang) and the tests have not asked for the
// reference (useReferenceContactSweeps).
bool contactSweepsAvailable();
// Testing: the reference sweeps even where the CPU has AVX2 (process-wide).
void useReferenceContactSweeps(bool on);

// solveContact for contacts c[b .. b + 4k), k = ⌊(e − b)/4⌋, of one colour, for a step of h;
// returns b + 4k. Call only where contactSweepsAvailable().
std::size_t solveContactsAvx2(ContactRow* c, std::size_t b, std::size_t e, const SweepBodies& w,
                              double h);
// The contact pass's warm start (ParticleContacts::contactPass) for contacts c[b .. b + 4k) of
// one colour: gap += n·(shift_j − shift_i) (a collider: shift_i = 0), then last step's impulse
// p = λ_n n + λ_t applied, v_j += w_j p, v_i −= w_i p; returns b + 4k. A body k's impact shift
// is shift[k · shiftStride .. + 3). Call only where contactSweepsAvailable().
std::size_t warmStartAvx2(ContactRow* c, std::size_t b, std::size_t e, const SweepBodies& w,
                          const double* shift, std::size_t shiftStride);
// What the collision pass reads and writes besides SweepBodies: contact q's time of impact
// and restitution (toi[q · infoStride], e[q · infoStride]), body k's impact shift and the
// fraction of the step its velocity holds from (shift[k · bodyStride .. + 3),
// tau[k · bodyStride]).
struct ImpactRecords {
  const double* toi;
  const double* e;
  std::size_t infoStride;
  double* shift;
  double* tau;
  std::size_t bodyStride;
};
// ParticleContacts::collide for contacts c[b .. b + 4k) of one colour, for a step of h and
// bounces of at least restSpeed; returns b + 4k and adds to hits how many applied an impulse.
std::size_t collideAvx2(const ContactRow* c, std::size_t b, std::size_t e, const SweepBodies& w,
                        const ImpactRecords& m, double h, double restSpeed, long long& hits);
// rows[q] for the contacts c[b .. e) (the planes from w.plane).
void fillProjectRows(const ContactRow* c, std::size_t b, std::size_t e, const SweepBodies& w,
                     ProjectRow* rows);
// project for contacts rows[b .. b + 4k) of one colour; returns b + 4k and adds to moved how
// many moved a particle.
std::size_t projectContactsAvx2(const ProjectRow* rows, std::size_t b, std::size_t e,
                                const SweepBodies& w, long long& moved);

}  // namespace partsim::fast
