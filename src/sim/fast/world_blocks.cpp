// world_blocks.cpp — fast layer: one step of a separable system (every force per-particle),
// block by block: integrate a block of World::kBlock particles (sim/fast/particle_block.h),
// collide it, next block; runs of consecutive blocks on the thread pool. The same arithmetic
// per particle as World::integrate() + World::collide() (the reference, which
// PARTSIM_REFERENCE=1 selects), in one pass over memory. The forces and the collider are
// timed on a sample of the blocks only (World::kTimedEvery), scaled up to all particles.
#include <algorithm>
#include <cstring>
#include <mutex>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/fast/particle_block.h"
#include "sim/fast/resting_contact.h"
#include "sim/world.h"

namespace partsim {

bool World::steppedInBlocks() const {
  return !flow && !selfCollision && particles.count() > 0 &&
         (colliders.size() <= 1 || particleContacts) && integrator->stepsBlockwise() &&
         particles.separable();
}

// A block is at most one tile of the balance's terms and of the evaluation: each sum over a
// block is one tile's, however it is gathered (fast::collidePlaneBalanced, startCapture).
static_assert(World::kBlock <= fast::BlockForces::kTile &&
              fast::ParticleBlock::kTile == fast::BlockForces::kTile);

bool World::balanceInBlocks() const { return !particleContacts && fast::rangeEnergy(particles); }

struct World::BlockWorkers {
  struct Worker {
    explicit Worker(ParticleSystem& ps) : block(ps) {}
    std::unique_ptr<Integrator> integrator;
    fast::ParticleBlock block;
  };
  std::string method;  // the integrator the workers copy
  std::mutex mutex;
  std::vector<std::unique_ptr<Worker>> all;
  std::vector<Worker*> idle;

  Worker* take(ParticleSystem& ps) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!idle.empty()) {
      Worker* w = idle.back();
      idle.pop_back();
      return w;
    }
    all.push_back(std::make_unique<Worker>(ps));
    all.back()->integrator = makeIntegrator(method);
    return all.back().get();
  }
  void give(Worker* w) {
    std::lock_guard<std::mutex> lock(mutex);
    idle.push_back(w);
  }
};

void World::integrateAndCollideBlocks(double h) {
  ParticleSystem& ps = particles;
  const double t0 = ps.t;
  const std::size_t n = ps.count(), blocks = (n + kBlock - 1) / kBlock;
  // With particle contacts the blocks only integrate (keeping x0): the contact stage follows.
  Collider* collider = colliders.empty() || particleContacts ? nullptr : colliders.front().get();
  const bool keepPrev = particleContacts || (collider && collider->needsPrevious());
  if (keepPrev) xPrev_.resize(ps.x.size());
  if (collider) prepareContacts();
  // A plane whose particles touch it at one point each: the fast layer's pass.
  const auto* plane =
      collider && ps.moreContacts.empty() ? dynamic_cast<const PlaneCollider*>(collider) : nullptr;
  if (!blockWorkers_ || blockWorkers_->method != integrator->name()) {
    blockWorkers_ = std::make_shared<BlockWorkers>();
    blockWorkers_->method = std::string(integrator->name());
  }
  BlockWorkers& workers = *blockWorkers_;
  // The energy balance (when tracked), block by block (World::integrateTracked and
  // postStepTracked): each block's power at the start of the step (on the first step only:
  // then the end of the last step's), at the end before the collisions and after them, and
  // the energy its collisions changed.
  EnergyBalance* balance = balance_.get();
  // Under symplectic Euler, fused forces and the plane's pass, the terms come from the loops
  // the step runs anyway (balanceInPass): the power before the collisions and Σ |v|² after
  // them from the plane's pass (fast::collidePlaneBalanced), the contact forces' power at the
  // start of the step from its evaluation (BlockForces::startCapture), added to the drag
  // power after the last step's collisions (the same state: see addBlockBalance).
  // Symplectic Euler's update in the blocks' force loop (ParticleBlock::stepSymplecticEuler:
  // the in-place step's bits).
  const bool fusedEuler = integrator->name() == "symplectic-euler";
  const bool inPass = balance && balanceInPass && plane && fusedEuler && fast::fusedForcesOnly(ps);
  if (balance && blockBalance_.size() != 4 * blocks) {
    blockBalance_.assign(4 * blocks, 0.0);
    startFromPass_ = false;
  }
  const bool fromPass = inPass && startFromPass_;
  const bool startPower = balance && !fromPass && !balance->powerValid;
  // Blocks stuck on the plane (fast::stuckOnPlane) whose last step started and ended stuck:
  // under symplectic Euler and fused forces the step leaves them as they are, so it is
  // skipped; their balance terms stay those of that last step (the same, see its proof).
  // Not with emitters: stuck_[k] speaks of the particles block k held.
  const bool skipStuck = plane && !keepPrev && emitters.empty() &&
                         integrator->name() == "symplectic-euler" && fast::fusedForcesOnly(ps);
  if (!skipStuck)
    stuck_.clear();
  else if (stuck_.size() != blocks)
    stuck_.assign(blocks, 0);
  // What a run of blocks did: collisions, its evaluations per step, its time and the part of
  // it spent colliding (for the timers only; they never feed back into the state).
  struct Run {
    CollideCounts counts;
    long long evals = 0;
    double seconds = 0.0, collideSeconds = 0.0;
    std::size_t timedParticles = 0;  // in the blocks whose forces and collisions were timed
    long long skipped = 0;           // blocks skipped as stuck
    bool skippedFirst = false;       // block 0 among them: its force calls not counted
  };
  Stopwatch sw;
  const Run all = parallel::reduceExact(
      blocks, 1, Run{},
      [&](std::size_t kb, std::size_t ke) {
        Run r;
        Stopwatch rw;
        BlockWorkers::Worker* w = workers.take(ps);
        for (std::size_t k = kb; k < ke; ++k) {
          const std::size_t b = k * kBlock, e = std::min(n, b + kBlock);
          // Tested only where the last step ended stuck (an outside change since then can
          // only make it not stuck: then no skip, and the step is not taken as a proof).
          const std::uint8_t was = skipStuck ? stuck_[k] : 0;
          const bool startStuck =
              (was & kEndedStuck) && fast::stuckOnPlane(*plane, ps, restSpeed, b, e);
          if (startStuck &&
              (was & kStartedStuck)) {  // the step is the identity: one contact per particle
            r.counts.contacts += static_cast<long long>(e - b);
            r.skippedFirst |= k == 0;
            ++r.skipped;
            if (k % kTimedEvery == 0) r.timedParticles += e - b;  // timed at no cost
            continue;
          }
          if (keepPrev) std::copy_n(ps.x.data() + 3 * b, 3 * (e - b), xPrev_.data() + 3 * b);
          const bool timed = k % kTimedEvery == 0;
          w->block.setRange(b, e, t0);
          w->block.setTimed(timed);
          double* work = balance ? &blockBalance_[4 * k] : nullptr;
          if (work && !fromPass) work[0] = startPower ? w->block.power(t0) : 0.0;
          if (fromPass) w->block.captureNextContactPower();
          if (fusedEuler) {
            w->block.stepSymplecticEuler(h);
            r.evals = 1;
          } else {
            const long long before = w->integrator->derivEvals();
            w->integrator->step(w->block, h);
            r.evals = w->integrator->derivEvals() - before;
          }
          if (timed) r.timedParticles += e - b;
          const double t1 = w->block.time();
          if (inPass) {
            // work[2] holds the drag power after the last step's collisions, P = -k Σ |v|²:
            // with the contact power at the same state it is power() there, summed as
            // power() sums it (the forces' part + the contact part).
            if (fromPass) work[0] = work[2] + w->block.startContactPower();
            fast::PlaneBalance terms;
            const double c0 = timed ? Stopwatch::now() : 0.0;
            const CollideCounts counts =
                fast::collidePlaneBalanced(*plane, ps, restSpeed, b, e, w->block.forces(), terms);
            r.counts = r.counts + counts;
            if (timed) r.collideSeconds += Stopwatch::now() - c0;
            const fast::BlockForces& forces = w->block.forces();
            work[1] = forces.dragPower(terms.speed2Before) + terms.contactBefore;
            work[2] = forces.dragPower(terms.speed2After);
            work[3] = terms.change;
            if (skipStuck) markStuck(k, counts, startStuck, *plane, b, e);
            continue;
          }
          if (!collider) {
            if (work) work[1] = work[2] = w->block.power(t1), work[3] = 0.0;
            continue;
          }
          // A pass with no contact on a block without resting particles changed nothing.
          const bool rested =
              work && ps.contactsEnabled && std::memchr(ps.resting.data() + b, 1, e - b) != nullptr;
          // The plane's pass measures its energy change itself; another keeps the state.
          if (work) work[1] = w->block.beginCollisions(t1, /*keep=*/!plane);
          double g[3], planeChange = 0.0;
          if (work && plane) w->block.gravity(g);
          const double c0 = timed ? Stopwatch::now() : 0.0;
          const CollideCounts counts = collideBlock(b, e, keepPrev ? xPrev_.data() : nullptr, plane,
                                                    work && plane ? g : nullptr, &planeChange);
          r.counts = r.counts + counts;
          if (timed) r.collideSeconds += Stopwatch::now() - c0;
          if (work && (rested || counts.contacts > 0)) {
            const fast::BlockForces::CollisionTerms terms =
                w->block.endCollisions(t1, /*kept=*/!plane);
            work[2] = terms.after;
            work[3] = plane ? planeChange : terms.change;
          } else if (work) {
            work[2] = work[1];
            work[3] = 0.0;
          }
          if (skipStuck) markStuck(k, counts, startStuck, *plane, b, e);
        }
        workers.give(w);
        r.seconds = rw.seconds();
        return r;
      },
      [](Run a, const Run& b) {
        a.counts = a.counts + b.counts;
        a.evals = std::max(a.evals, b.evals);
        a.seconds += b.seconds;
        a.collideSeconds += b.collideSeconds;
        a.timedParticles += b.timedParticles;
        a.skipped += b.skipped;
        a.skippedFirst |= b.skippedFirst;
        return a;
      });
  ps.t = t0 + h;
  // A fixed-step method evaluates as often every step; with every block skipped, as before.
  if (all.evals > 0) blockEvals_ = all.evals;
  skippedBlocks_ += all.skipped;
  integrator->addDerivEvals(blockEvals_);
  if (all.skippedFirst)  // block 0 counts each force's calls (BlockForces::forces)
    for (const auto& force : ps.forces()) force->calls += blockEvals_;
  if (balance) addBlockBalance(*balance, h, inPass);
  startFromPass_ = inPass;
  // The timers: thread seconds of the timed blocks, scaled up to all particles and then to
  // the wall time the step took.
  const double wall = sw.seconds(), scale = all.seconds > 0.0 ? wall / all.seconds : 0.0;
  const double sampled = all.timedParticles > 0
                             ? static_cast<double>(n) / static_cast<double>(all.timedParticles)
                             : 0.0;
  const auto& forces = ps.forces();
  for (auto& w : workers.all) {
    std::vector<double>& sec = w->block.forceSeconds();
    for (std::size_t k = 0; k < sec.size() && k < forces.size(); ++k) {
      forces[k]->seconds += sec[k] * sampled * scale;
      sec[k] = 0.0;
    }
  }
  const double collideSeconds = std::min(wall, all.collideSeconds * sampled * scale);
  if (collider) {
    collider->contacts += all.counts.contacts;
    collider->seconds += collideSeconds;
  }
  integrateSeconds_ += wall - collideSeconds;
}

void World::markStuck(std::size_t k, const CollideCounts& counts, bool startStuck,
                      const PlaneCollider& plane, std::size_t begin, std::size_t end) {
  // Stuck at the end needs every particle on the plane.
  const bool endStuck = counts.contacts == static_cast<long long>(end - begin) &&
                        fast::stuckOnPlane(plane, particles, restSpeed, begin, end);
  stuck_[k] = endStuck ? static_cast<std::uint8_t>(kEndedStuck | (startStuck ? kStartedStuck : 0))
                       : std::uint8_t{0};
}

void World::addBlockBalance(EnergyBalance& b, double h, bool inPass) {
  // The blocks' terms summed in block order (the same for every thread count), then the
  // trapezoidal rule of integrateTracked and the collisions' part of postStepTracked. The
  // power after the collisions is the next step's start (the stages after the blocks change
  // neither x nor v where the blocks track the balance: World::balanceInBlocks). In the pass
  // (inPass) each block's start is its own (work[0]) and its after-term only the drag part:
  // the next step completes it, so no power is valid between the steps.
  double start = 0.0, end = 0.0, after = 0.0, collisions = 0.0;
  for (std::size_t k = 0; k < blockBalance_.size(); k += 4) {
    start += blockBalance_[k];
    end += blockBalance_[k + 1];
    after += blockBalance_[k + 2];
    collisions += blockBalance_[k + 3];
  }
  const double p0 = b.powerValid ? b.power : start;
  b.forceWork += 0.5 * h * (p0 + end);
  b.collisionWork += collisions;
  b.power = inPass ? 0.0 : after;
  b.powerValid = !inPass;
}

CollideCounts World::collideBlock(std::size_t begin, std::size_t end, const double* prev,
                                  const PlaneCollider* plane, const double* gravity,
                                  double* change) {
  // World::collide for one collider, on particles [begin, end); a plane with one surface per
  // particle in one branch-free pass (sim/fast/resting_contact.h).
  if (plane) return fast::collidePlane(*plane, particles, restSpeed, begin, end, gravity, change);
  std::fill(particles.resting.begin() + static_cast<std::ptrdiff_t>(begin),
            particles.resting.begin() + static_cast<std::ptrdiff_t>(end), std::uint8_t{0});
  return colliders.front()->collideRange(particles, prev, restSpeed, begin, end);
}

}  // namespace partsim
