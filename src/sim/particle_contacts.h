// particle_contacts.h — particles as solid spheres of their radius ([collisions] particles =
// true): a stage after the integrator's step that finds the contacts between particles, and
// between particles and colliders (met at the particle's radius), and resolves them with
// impulses, after Guendelman, Bridson & Fedkiw 2003, "Nonconvex rigid bodies with stacking"
// (GBF), whose separate collision and contact passes let stacks rest and Newton's cradle work:
//   1. detection: a grid over the step-start positions x0 (sim/contact_grid.h); a pair is a
//      contact when its spheres, moving along x0 + s·h·v (s in [0, 1], v the integrator's new
//      velocity), touch during the step — a swept test, so a fast particle cannot pass through
//      another; a collider when the sphere's path comes within its radius of the surface
//      (Collider::distance, by conservative advancement: any collider type works).
//   2. collision pass (GBF §4): restitution, pairwise Gauss–Seidel on the current approach
//      velocity, u_n' = −e u_n, with Coulomb friction on the impulse; repeated until no
//      contact touched in the step approaches (impacts slower than restSpeed·(1/e) are left
//      to the contact pass, as the colliders leave them to resting contact).
//   3. contact pass (GBF §5): e = 0, sequential impulses with accumulated clamping (Catto,
//      "Iterative dynamics with temporal coherence", 2005), warm-started from the last
//      step's impulses (ParticleState::contactImpulses): a contact may close at most its gap
//      in the step, u_n >= −max(gap, 0)/h, with λ_n >= 0 and friction |λ_t| <= μ λ_n. Then
//      GBF's shock propagation (§5.2): level by level up from the colliders, a contact still
//      closing gets the normal impulse that stops it on its upper particle alone (the lower
//      as if of infinite mass), so a stack the iterations left unconverged rests at once.
//   4. positions: a particle with a contact moves x = x0 + h v (its corrected velocity acts
//      over the step; an impact's impulse only from its time of impact on, and an impulse
//      passed on through touching particles from the time it arrived), then a projection
//      removes the overlap left (Gauss–Seidel over the contacts), moving positions only: it
//      changes no velocity, so it adds no kinetic energy.
// Passes 2–4 sweep the contacts tile by tile: a tile is a run of consecutive detection
// chunks (bodies near in the grid, so a tile's bodies stay in cache during its sweep), its
// contacts in colour order (a greedy colouring: no two contacts of one colour share a
// particle). Tiles t and t + 2 share no body, so the even tiles run in parallel, then the odd
// ones: the same bits on any thread count.
// Pairwise impulses are equal and opposite (momentum is conserved to rounding), and no pass
// raises the kinetic energy for restitution <= 1 — except the shock propagation, which acts
// only on particles connected through contacts to a collider (which takes up momentum
// anyway), and which can raise it where a lower particle moves up into an upper one.
// Limits: the spheres do not rotate (no rolling; friction slows the relative sliding); a
// pair not on a touching course at detection but pushed into contact within the step by
// another contact's impulse is found, and separated, at the next step.
// Fast paths (src/sim/fast/, the same bits, off with PARTSIM_REFERENCE=1): detection four
// candidates at a time (swept_filter.h), the sweeps four contacts of one colour at a time
// (contact_sweeps.h), and the phases around them on two threads or more (contact_phases.cpp).
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <vector>

#include "core/stop_flag.h"
#include "sim/collider.h"
#include "sim/contact_grid.h"
#include "sim/fast/contact_sweeps.h"
#include "sim/params.h"
#include "sim/particle_state.h"

namespace partsim {

class ParticleSystem;

class ParticleContacts {
 public:
  explicit ParticleContacts(ParticleContactParams p) : params_(p) {}

  // A collider as a static body of infinite mass, with its surface's restitution and
  // friction. Its `contacts` count grows by the particle contacts it had.
  void addCollider(Collider& c, ContactParams surface);
  // Pairs of particles both in [first, first + count) are skipped (a cloth's own particles).
  void addGroup(std::size_t first, std::size_t count);

  // One step: x0 holds the positions at the start of the step of length h, ps the
  // integrator's result. restSpeed: impacts whose outgoing speed e·|u_n| would be below it
  // get no bounce (World::restSpeed).
  void step(ParticleSystem& ps, const double* x0, double h, double restSpeed);
  // Pushes apart particles that overlap each other or a collider, by projection (positions
  // only), before the first step: a [[particles]] block is placed at random. Detects again
  // after each round of `iterations` sweeps, up to `rounds` times.
  void separate(ParticleSystem& ps, int rounds = 50);

  const ParticleContactParams& params() const { return params_; }
  // For tests: detection tests one candidate at a time (the reference, also taken when
  // fast::enabled() is off) instead of a run of them at once; the same contacts in the same
  // order either way.
  void useReferenceDetection(bool on) { referenceDetection_ = on; }
  // For tests: a hash (FNV-1a) of what the last step's phases around the sweeps left: the
  // contacts in order with their records, colours, tiles and (tile, colour) keys, the level
  // schedule, the bodies in contact, the collider counts and the runs of stored impulses.
  std::uint64_t phaseDigest() const;
  // For tests: the contacts that detection finds for a step of length h from the positions x0
  // with the velocities ps.v (h = 0: separate()'s touching pairs), in detection order, before
  // any solve. i and j are bodies in the grid's order; i >= 0xFFFF0000 names collider
  // i − 0xFFFF0000, in the order of addCollider.
  struct Detected {
    std::uint32_t i, j;
    double n[3], gap, toi, e, plane;
    std::uint64_t keyA, keyB;
    std::uint32_t low;
    std::uint8_t surface;
  };
  std::vector<Detected> detect(const ParticleSystem& ps, const double* x0, double h);
  double seconds = 0.0;
  long long contacts = 0;      // contacts found, summed over the steps
  long long lastContacts = 0;  // in the last step
  std::size_t lastTiles = 0;   // tiles of the last step's sweeps (colour())

 private:
  // Contact::i from kStatic on names a collider (i − kStatic), below it a body.
  static constexpr std::uint32_t kStatic = 0xFFFF0000u;
  static bool isStatic(std::uint32_t i) { return i >= kStatic; }
  static constexpr int kColours = 64;  // colours kept in a body's mask; more go to one colour

  // A body's hot data in three arrays parallel to one another, in grid order (bodies that
  // are near in space are near in memory): what the velocity sweeps read and write (Motion),
  // what the detection and the projection read (Shape), and the rest (Body).
  // Motion (32 bytes): v[3], the integrator's velocity, then corrected; invMass. Shape (32
  // bytes): x[3], x0, after the solve the end position; radius. (sim/fast/contact_sweeps.h
  // declares them: the AVX2 sweeps read and write them too, and the run
  // detection reads each as four doubles.)
  using Motion = fast::ContactMotion;
  using Shape = fast::ContactShape;
  struct Body {
    double shift[3];  // position correction of the impacts (impulses act from their time on)
    double reach;     // how far (m) from x0 it looks for contact partners' x0
    double tau;       // the fraction of the step from which its velocity holds (impacts)
    std::uint32_t particle;
    std::uint32_t group;  // 0: none; g: in addGroup's g-th range
    bool fast;            // it moves more than dSlow_ in the step
  };
  // A contact in two records: what every sweep reads and writes (Contact, 72 bytes: a sweep
  // streams through all of them, so the fewer bytes the faster), and what only detection,
  // the warm start, the collision pass, the collider projection and the impulse store read
  // (ContactInfo), parallel to it (the shock's frozen side is frozen_, one byte a contact). The
  // effective mass 1 / (w_i + w_j) is recomputed from the bodies' inverse masses where needed (the
  // same expression, so the same bits), and the friction coefficient found through i (friction()).
  // Contact (fast::ContactRow): i, j, the bodies (i = kStatic + s for collider s; j is the
  // particle); n[3], the unit normal from i to j (from the surface to the particle); gap,
  // n·(x0_j − x0_i) − (r_i + r_j) (surface: distance − r), < 0 overlap; lambdaN, lambdaT[3],
  // the contact pass's accumulated impulses.
  using Contact = fast::ContactRow;
  struct ContactInfo {
    double toi;                // the fraction of the step at which they first touch
    double e;                  // restitution
    double plane;              // a collider's: its surface's tangent plane is n·x = plane
    std::uint64_t keyA, keyB;  // ParticleState::ContactImpulse key
    std::uint32_t low;         // the particle of id keyA (its run in the impulse store)
    std::uint8_t surface;      // a collider's: which of its surfaces (SurfacePoint::id)
  };
  // Detection's output, per detection chunk. Its constructor leaves every field unset: the
  // finders write each field in place (emplace_back() without zeroing 136 bytes first).
  struct Found {
    Found() {}  // NOLINT: no initialisation, on purpose
    Contact c;
    ContactInfo info;
  };
  struct Range {  // contacts_[projOrder_[begin .. end)] of the level schedule; parallel or not
    std::size_t begin, end;
    bool parallel;
  };
  struct Static {
    Collider* collider;
    ContactParams surface;
  };

  void gatherBodies(const ParticleSystem& ps, const double* x0, double h);
  // Detection chunk by chunk; with stored (last step's impulses, findRuns() done), each
  // chunk's contacts are warm-started from them as soon as found.
  void findContacts(double h, const std::vector<ParticleState::ContactImpulse>* stored);
  void findPairs(std::size_t k, double h, std::vector<Found>& out) const;
  void findPairsRun(std::size_t k, double h, std::vector<Found>& out) const;  // the fast path
  void pairContact(std::size_t k, std::size_t other, double h, std::vector<Found>& out) const;
  void findStatic(std::size_t k, std::size_t s, double h, std::vector<Found>& out) const;
  void findRuns(const ParticleSystem& ps);  // each particle's run of stored impulses
  void warmStart(const std::vector<ParticleState::ContactImpulse>& stored,
                 std::vector<Found>& found) const;
  // The lowest colour none of the contacts of i and j has so far (kColours when all are
  // taken), marked taken in their masks (colourMask_; i a collider: j's alone).
  int takeColour(std::uint32_t i, std::uint32_t j) {
    const bool pair = !isStatic(i);
    const std::uint64_t used = (pair ? colourMask_[i] : 0) | colourMask_[j];
    const int k = used == ~std::uint64_t{0} ? kColours : std::countr_zero(~used);
    if (k < kColours) {
      const std::uint64_t bit = std::uint64_t{1} << k;
      if (pair) colourMask_[i] |= bit;
      colourMask_[j] |= bit;
    }
    return k;
  }
  void colour();
  void colourInOrder();  // colour()'s first pass and counting sort (the reference)
  void sortInOrder(std::size_t tileChunks, std::size_t tiles);
  std::size_t chooseTiles();  // detection chunks per tile of the sweeps
  // The fast paths of the serial phases (sim/fast/contact_phases.cpp): the same outputs,
  // bit for bit, with all but the greedy colouring in parallel. colour()'s first pass (masks,
  // colours, chunk spans, inContact_, staticCounts_) and its counting sort by (tile, colour);
  // the level schedule; the impulse store; the runs of stored impulses.
  void summariseChunk(std::size_t chunk);
  void colourInChunks();
  void sortInChunks(std::size_t tileChunks, std::size_t tiles);
  void scheduleLevelsInParallel();  // its five steps:
  void adjacencyInParallel();
  std::uint32_t levelsInParallel();
  void sortGroupsInParallel(std::uint32_t levels);
  void colourGroupsInParallel(std::size_t groups);
  void orderGroupsInParallel(std::size_t groups);
  void storeImpulsesInParallel(ParticleSystem& ps);
  void findRunsInParallel(const ParticleSystem& ps);
  void collisionPass(double h, double restSpeed);
  void contactPass(double h);
  void scheduleLevels();
  // Contact k's frozen side (frozen_) and group in the level schedule (projGroup_), from its
  // bodies' levels (level_; `levels` of them); returns the group.
  std::uint32_t classify(std::size_t k, std::uint32_t levels);
  void positionPass(double h);
  void projectAll();  // the projection sweeps, until nothing overlaps
  void scatter(ParticleSystem& ps) const;
  void storeImpulses(ParticleSystem& ps);
  static void sortByB(std::vector<ParticleState::ContactImpulse>& out, std::size_t b,
                      std::size_t e);                                        // out[b, e) by key b
  void storeImpulse(std::size_t q, ParticleState::ContactImpulse& r) const;  // contact q's

  // The contact's effective mass 1 / (w_i + w_j) (a collider: w_i = 0) and friction.
  double massN(const Contact& c) const;
  double friction(const Contact& c) const;
  // One impact at contacts_[q]; true if it applied one.
  bool collide(std::size_t q, double h, double restSpeed);
  void solveContact(Contact& c, double h);  // one sequential impulse
  void applyWarmStart(Contact& c);          // the contact pass's warm start of one contact
  bool project(std::size_t q);              // one position projection; true if it moved a particle
  void applyImpulse(const Contact& c, const double* p);  // v_i −= w_i p, v_j += w_j p
  // fn(q) (true: it changed something) for every contact q, tile by tile (colour()), the
  // even tiles in parallel, then the odd ones; returns how many changed.
  template <class Fn>
  long long eachColour(Fn&& fn);
  // fn(b, e, coloured) (returns how many it changed) for every run contacts_[b, e) of one
  // colour, in eachColour's order; coloured: a colour below kColours (no two of its contacts
  // share a particle), not the leftover one.
  template <class Fn>
  long long eachRun(Fn&& fn);
  // The AVX2 sweeps (sim/fast/contact_sweeps.h) where fast::enabled() and the CPU has AVX2.
  bool simdSweeps() const;
  fast::SweepBodies sweepBodies();
  void solveAll(double h);  // one iteration of the contact pass over every contact
  // fn(q) (true: it changed something) for every contact q level by level (the level
  // schedule), each colour of a level in parallel; returns how many changed.
  template <class Fn>
  long long eachLevel(Fn&& fn);
  bool shock(std::size_t q, double h);  // shock propagation at one contact

  ParticleContactParams params_;
  bool referenceDetection_ = false;
  std::vector<Static> statics_;
  std::vector<double> staticFriction_;  // statics_[s].surface.friction (the AVX2 sweeps)
  const std::uint64_t* ids_ = nullptr;  // the particles' ids, during step()
  // Ctrl-C (core/stop_flag.h), during step(): detection skips its remaining chunks, and the
  // World stops the run after the step.
  const StopFlag* stop_ = nullptr;
  std::vector<std::pair<std::size_t, std::size_t>> groups_;  // [first, end) particle ranges

  // Scratch of one step (not state: step() rebuilds all of it).
  ContactGrid grid_;
  double rMax_ = 0.0, dMax_ = 0.0;  // largest radius, largest step displacement h|v|
  double dSlow_ = 0.0;              // displacements up to this are slow (a quarter of rMax)
  std::vector<Body> bodies_;
  std::vector<Motion> motion_;  // parallel to bodies_
  std::vector<Shape> shape_;    // parallel to bodies_
  // The run detection (sim/fast/swept_filter.h, reading Shape and Motion as four doubles a
  // body), when on, and its choice of partners: +inf for a slow body, k for a fast one.
  bool runDetection_ = false;
  std::vector<double> rank_;
  std::vector<const PlaneCollider*> planes_;  // per collider: itself if a plane, else nullptr
  std::vector<std::uint8_t> inContact_;       // per body
  std::vector<std::vector<Found>> chunkContacts_;
  std::vector<Contact> contacts_;       // by tile, then by colour
  std::vector<ContactInfo> info_;       // parallel to contacts_
  std::vector<std::uint8_t> colours_;   // per contact in detection order
  std::vector<std::size_t> tileStart_;  // contacts_ of tile t: [tileStart_[t], [t + 1])
  // colour()'s counting sort by (tile, colour): after it, keyStart_[key] is the end of the
  // run of contacts_ of key = tile · (kColours + 1) + colour (and the start of key + 1's).
  std::vector<std::size_t> keyStart_;
  std::vector<std::uint32_t> chunkLo_, chunkHi_;  // per detection chunk: the bodies it spans
  std::vector<std::uint64_t> colourMask_;         // per body: the colours of its contacts so far
  std::vector<std::uint32_t> runStart_, runEnd_;  // per particle: its stored impulses
  // The level schedule (scheduleLevels): per body its level, the contact graph's
  // adjacency, the breadth-first queue; the contacts in schedule order and its ranges.
  std::vector<std::uint32_t> level_, adjStart_, adj_, queue_, projOrder_, projGroup_;
  std::vector<std::uint32_t> adjFill_;  // per body: where its next neighbour goes in adj_
  std::vector<Range> projRanges_;
  std::vector<std::size_t> groupStart_, nextGroup_;  // scheduleLevels' counting sort by level
  static constexpr std::uint32_t kGroupMask = (std::uint32_t{1} << 31) - 1;  // projGroup_'s level
  std::vector<std::array<std::uint32_t, 2>> ends_;       // per contact (contacts_'s order): i, j
  std::vector<std::array<std::uint32_t, 2>> groupEnds_;  // ends_ in byGroup_'s order
  // Per contact, in the shock propagation: 1 = i does not move, 2 = j does not, 0 = neither.
  std::vector<std::uint8_t> frozen_;
  std::vector<fast::ProjectRow> projectRows_;  // the AVX2 projection's copy of contacts_
  std::vector<std::uint32_t> byGroup_;
  std::vector<std::uint32_t> storeCount_;
  // The fast paths' scratch: each detection chunk's contacts' bodies, its first contact, its
  // count per colour (then its positions in the counting sort; in the level schedule, per
  // chunk of contacts and group); per group of the level schedule, the prefix sums of its
  // contacts kept and of its ranges; the breadth-first search's frontier, block by block.
  std::vector<std::vector<std::array<std::uint32_t, 2>>> chunkEnds_;
  bool chunksSummarised_ = false;  // chunkEnds_, chunkLo_, chunkHi_ hold this detection's
  std::vector<std::size_t> chunkFirst_;
  std::vector<std::size_t> chunkKeys_;
  std::vector<std::size_t> groupKept_, groupRanges_;
  std::vector<std::vector<std::uint32_t>> frontier_;
  std::vector<long long> staticCounts_;
};

}  // namespace partsim
