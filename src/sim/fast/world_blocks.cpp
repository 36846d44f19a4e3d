// world_blocks.cpp — fast layer: one step of a separable system (every force per-particle),
// block by block: integrate a block of World::kBlock particles (sim/fast/particle_block.h),
// collide it, next block; runs of consecutive blocks on the thread pool. The same arithmetic
// per particle as World::integrate() + World::collide() (the reference, which
// PARTSIM_REFERENCE=1 selects), in one pass over memory. The forces and the collider are
// timed on a sample of the blocks only (World::kTimedEvery), scaled up to all particles.
#include <algorithm>
#include <mutex>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/fast/particle_block.h"
#include "sim/world.h"

namespace partsim {

bool World::steppedInBlocks() const {
  return !flow && !selfCollision && particles.count() > 0 &&
         (colliders.size() <= 1 || particleContacts) && integrator->stepsBlockwise() &&
         particles.separable();
}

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
  if (!blockWorkers_ || blockWorkers_->method != integrator->name()) {
    blockWorkers_ = std::make_shared<BlockWorkers>();
    blockWorkers_->method = std::string(integrator->name());
  }
  BlockWorkers& workers = *blockWorkers_;
  // What a run of blocks did: collisions, its evaluations per step, its time and the part of
  // it spent colliding (for the timers only; they never feed back into the state).
  struct Run {
    CollideCounts counts;
    long long evals = 0;
    double seconds = 0.0, collideSeconds = 0.0;
    std::size_t timedParticles = 0;  // in the blocks whose forces and collisions were timed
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
          if (keepPrev) std::copy_n(ps.x.data() + 3 * b, 3 * (e - b), xPrev_.data() + 3 * b);
          const bool timed = k % kTimedEvery == 0;
          w->block.setRange(b, e, t0);
          w->block.setTimed(timed);
          const long long before = w->integrator->derivEvals();
          w->integrator->step(w->block, h);
          r.evals = w->integrator->derivEvals() - before;
          if (timed) r.timedParticles += e - b;
          if (!collider) continue;
          const double c0 = timed ? Stopwatch::now() : 0.0;
          r.counts = r.counts + collideBlock(b, e, keepPrev ? xPrev_.data() : nullptr);
          if (timed) r.collideSeconds += Stopwatch::now() - c0;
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
        return a;
      });
  ps.t = t0 + h;
  integrator->addDerivEvals(all.evals);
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
  const double collideSeconds = all.collideSeconds * sampled * scale;
  if (collider) {
    collider->contacts += all.counts.contacts;
    collider->seconds += collideSeconds;
  }
  integrateSeconds_ += wall - collideSeconds;
}

CollideCounts World::collideBlock(std::size_t begin, std::size_t end, const double* prev) {
  // World::collide for one collider, on particles [begin, end).
  std::fill(particles.resting.begin() + static_cast<std::ptrdiff_t>(begin),
            particles.resting.begin() + static_cast<std::ptrdiff_t>(end), std::uint8_t{0});
  return colliders.front()->collideRange(particles, prev, restSpeed, begin, end);
}

}  // namespace partsim
