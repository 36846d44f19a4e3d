#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/fast_paths.h"
#include "core/parallel.h"
#include "core/stopwatch.h"

namespace partsim {

double World::advanceTo(double target) {
  const double interval = target - particles.t;
  if (interval <= 0.0) return 0.0;
  if (integrator->adaptive()) {
    double smallest = interval;
    while (particles.t < target) {
      const double t0 = particles.t;
      const double h = integrateTracked(target - t0);
      if (target - particles.t < 1e-12 * std::max(1.0, std::abs(target))) particles.t = target;
      postStepTracked(t0, h);
      throwIfStopRequested();
      smallest = std::min(smallest, h);
    }
    particles.t = target;
    return smallest;
  }
  const auto n = std::max<long long>(1, static_cast<long long>(std::ceil(interval / dt - 1e-9)));
  const double h = interval / static_cast<double>(n);
  for (long long i = 0; i < n; ++i) {
    step(h);
    throwIfStopRequested();
  }
  particles.t = target;  // exact frame time, free of the rounding of n additions of h
  return h;
}

void World::throwIfStopRequested() const {
  if (!particles.stopRequested()) return;
  std::ostringstream s;
  s << "interrupted at step " << steps_ << " (t = " << particles.t << " s)";
  throw InterruptedError(s.str(), particles.stop->signal());
}

void World::step(double h) {
  const double t0 = particles.t;
  if (fast::enabled() && steppedInBlocks() && (!balance_ || balanceInBlocks())) {
    integrateAndCollideBlocks(h);  // the fast layer: sim/fast/world_blocks.cpp (and the balance)
    postStep(t0, h, /*collided=*/!particleContacts);  // the contact stage runs after the blocks
  } else if (balance_) {  // the same arithmetic as the blocks, with the power between stages
    postStepTracked(t0, integrateTracked(h));
  } else {
    postStep(t0, integrate(h));  // an adaptive integrator may take less than h
  }
}

void World::postStep(double t0, double h, bool collided) {
  lastStep_ = h;
  // Projection puts the particles back on their constraints; both methods measure |C|, |Ċ|.
  if (Constraints* c = particles.constraints()) c->afterStep(particles);
  if (selfCollision) selfCollision->apply(particles);  // before the colliders: they end legal
  if (!collided) collide(h);
  if (selfCollision) selfCollision->markRestingContacts(particles, !colliders.empty());
  ageAndRemove(h);
  emit(t0, h);
  if (flow) flow->syncVelocities();  // v = g(x, t), emitted particles included
  ++steps_;
}

bool World::hasCollisionStage() const {
  const Constraints* c = particles.constraints();
  return particleContacts || selfCollision || !colliders.empty() ||
         (c && c->method() == ConstraintMethod::Projection);
}

void World::trackEnergyBalance() {
  if (!energyBalanceMeaningful() || (particles.conservative() && !hasCollisionStage())) return;
  balance_ = std::make_unique<EnergyBalance>();
}

double World::integrateTracked(double hMax) {
  if (!balance_) return integrate(hMax);
  EnergyBalance& b = *balance_;
  const double p0 = b.powerValid ? b.power : particles.nonConservativePower();
  const double h = integrate(hMax);
  b.power = particles.nonConservativePower();
  b.forceWork += 0.5 * h * (p0 + b.power);  // trapezoidal rule
  b.powerValid = !hasCollisionStage();      // only collisions change the state after this
  return h;
}

void World::postStepTracked(double t0, double h) {
  if (!balance_ || !hasCollisionStage()) {
    postStep(t0, h);
    return;
  }
  const double before = energy();
  postStep(t0, h);
  balance_->collisionWork += energy() - before;
}

double World::integrate(double hMax) {
  if (particles.count() == 0) {
    particles.t += hMax;
    return hMax;
  }
  // The swept path (spheres, particle contacts) and the corner fallback (several colliders)
  // need the positions at the start of the step.
  const bool keepPrev = particleContacts || colliders.size() > 1 ||
                        std::any_of(colliders.begin(), colliders.end(),
                                    [](const auto& c) { return c->needsPrevious(); });
  if (keepPrev) {
    xPrev_.resize(particles.x.size());
    parallel::copy(particles.x.data(), particles.x.size(), xPrev_.data());
  }
  if (selfCollision) selfCollision->beginStep(particles);  // x0 of the step's paths
  Stopwatch sw;
  // An implicit step lands particles on the colliders, unless the contact stage owns them.
  particles.setColliders(particleContacts ? nullptr : &colliders);
  OdeSystem& sys = flow ? static_cast<OdeSystem&>(*flow) : particles;
  const double h = integrator->advance(sys, hMax);  // = hMax unless adaptive
  integrateSeconds_ += sw.seconds();
  return h;
}

void World::collide(double h) {
  if (particleContacts) {  // spheres against spheres and colliders (sim/particle_contacts.h)
    particleContacts->step(particles, xPrev_.data(), h, restSpeed);
    return;
  }
  if (colliders.empty()) return;
  std::fill(particles.resting.begin(), particles.resting.end(), std::uint8_t{0});
  prepareContacts();
  const double* prev = xPrev_.size() == particles.x.size() ? xPrev_.data() : nullptr;
  // Corners: pushing a particle out of one collider can push it into another (a wedge of
  // two planes), so repeat until no collider had to move anyone (a box of six axis-aligned
  // planes needs one pass; sharp wedges converge geometrically).
  const int passes = colliders.size() > 1 ? 16 : 1;
  std::size_t moved = 0;
  for (int pass = 0; pass < passes; ++pass) {
    moved = 0;
    for (auto& c : colliders) {
      Stopwatch sw;
      moved += c->collide(particles, pass == 0 ? prev : nullptr, restSpeed);
      c->seconds += sw.seconds();
    }
    if (moved == 0) return;
  }
  if (colliders.size() > 1 && prev != nullptr) restoreLegalPositions(prev);
}

void World::prepareContacts() {
  ParticleSystem& ps = particles;
  ps.stickSpeed = restSpeed;
  ps.contactsEnabled = true;
  ps.severalContacts = colliders.size() > 1 || !colliders.front()->oneSurface();
  if (ps.severalContacts && ps.moreContacts.size() != ps.count())
    ps.moreContacts.resize(ps.count());
}

void World::restoreLegalPositions(const double* prev) {
  // A very sharp corner did not settle in the passes: a particle still on the wrong side
  // of some collider (by more than kSurfaceEpsilon) goes back to where it was at the start of the
  // step (on the legal side of all of them) and stops there; the next step's contacts start from a
  // legal state.
  ParticleSystem& ps = particles;
  parallel::forRange(ps.count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double* x = &ps.x[3 * i];
      const bool illegal = std::any_of(colliders.begin(), colliders.end(), [&](const auto& c) {
        return c->distance(x) < -kSurfaceEpsilon;  // closer is on the surface (collider.h)
      });
      if (!illegal) continue;
      std::copy_n(prev + 3 * i, 3, x);
      std::fill_n(&ps.v[3 * i], 3, 0.0);
    }
  });
}

void World::ageAndRemove(double h) {
  if (emitters.empty()) return;  // only emitted particles have lifetimes
  const std::size_t n = particles.count();
  dead_.resize(n);
  // Permanent particles never die (world.h).
  const std::size_t deaths = parallel::sumCounts<std::size_t>(
      n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
        std::size_t died = 0;
        for (std::size_t i = b; i < e; ++i) {
          particles.age[i] += h;
          const double life = particles.lifetime[i];
          dead_[i] = i >= permanent && life > 0.0 && particles.age[i] >= life;
          died += dead_[i];
        }
        return died;
      });
  if (deaths > 0) particles.removeIf(dead_);
}

void World::emit(double t0, double h) {
  for (auto& e : emitters) e->emit(particles, t0, h);
}

void World::checkStable() const {
  const ParticleSystem& ps = particles;
  const std::size_t n = ps.count();
  const double max2 = maxSpeed * maxSpeed;
  const auto speed2 = [&](std::size_t i) {  // may overflow to +inf: then above max_speed too
    const double* v = &ps.v[3 * i];
    return v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  };
  const auto isFinite = [&](std::size_t i) {  // no NaN or Inf in x or v
    const double* x = &ps.x[3 * i];
    const double* v = &ps.v[3 * i];
    return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]) &&
           std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
  };
  // The first offending particle, as a scan in index order finds it (parallel.h).
  const std::size_t i = parallel::findFirst(n, parallel::kGrainParticles, [&](std::size_t j) {
    return !(isFinite(j) && speed2(j) <= max2);
  });
  if (i < n) throw UnstableError(instabilityMessage(i, isFinite(i)));
}

std::string World::instabilityMessage(std::size_t i, bool finite) const {
  const ParticleSystem& ps = particles;
  const double* x = &ps.x[3 * i];
  const double* v = &ps.v[3 * i];
  const bool initial = steps_ == 0;  // the scene's own state: no step has been taken
  std::ostringstream msg;
  msg.precision(6);
  if (initial)
    msg << "the initial state is unstable (t = " << ps.t << " s, before any step): particle ";
  else
    msg << "simulation became unstable by step " << steps_ << " (t = " << ps.t << " s): particle ";
  msg << ps.id[i] << " has position (" << x[0] << ", " << x[1] << ", " << x[2] << ") and velocity ("
      << v[0] << ", " << v[1] << ", " << v[2] << ")";
  if (!finite)
    msg << " (not finite)";
  else  // hypot: the speed of a finite velocity, also where its square overflows
    msg << ", speed " << std::hypot(v[0], v[1], v[2]) << " m/s > max_speed " << maxSpeed << " m/s";
  msg << ". Effects acting on it: ";
  bool first = true;
  std::vector<const Force*> involved;
  for (const auto& force : ps.forces()) {
    const std::string why = force->involvement(ps, i, lastStep_);
    if (why.empty()) continue;
    msg << (first ? "" : ", ") << why;
    first = false;
    involved.push_back(force.get());
  }
  const Constraints* held = ps.constraints();
  if (held && std::none_of(held->defs().begin(), held->defs().end(), [&](const ConstraintDef& d) {
        return d.a == i || (d.type == ConstraintType::Rod && d.b == i);
      }))
    held = nullptr;  // not on any constraint
  if (const Constraints* c = held) {
    msg << (first ? "" : ", ") << "constraints ("
        << (c->method() == ConstraintMethod::Lagrange ? "lagrange" : "projection") << ")";
    first = false;
  }
  if (flow)
    for (std::size_t k = 0; k < flow->fields().size(); ++k)
      msg << (k || !first ? ", " : "") << "field " << flow->fields()[k]->name();
  if (first && !flow) msg << "none";
  if (initial) {
    msg << ". Hint: the scene gives it this state; check its position and velocity, or raise "
           "[solver] max_speed.";
  } else if (ps.constraints() && ps.constraints()->method() == ConstraintMethod::Lagrange) {
    msg << "; integrator " << integrator->name() << " with a step of " << lastStep_
        << " s. Hint: use a smaller dt (fast, light particles between taut rods need one), or "
           "[constraints] method = \"projection\".";
  } else {
    msg << "; integrator " << integrator->name() << " with a step of " << lastStep_
        << " s. Hint: " << instabilityHint(std::string(integrator->name()), involved);
  }
  return msg.str();
}

// What to change, given the integrator and the forces on the particle: implicit Euler is
// suggested only where it would help (it is not in use and a force on the particle has
// Jacobians, so it would treat it implicitly); under implicit Euler, the forces it treats
// explicitly (no Jacobians) are named as what limits the step.
std::string World::instabilityHint(const std::string& integratorName,
                                   const std::vector<const Force*>& involved) {
  std::string implicitOnes, explicitOnes;
  for (const Force* f : involved) {
    if (f->name() == "gravity") continue;  // constant: never the cause
    std::string& list = f->hasJacobians() ? implicitOnes : explicitOnes;
    list += (list.empty() ? "" : ", ") + f->name();
  }
  if (integratorName == "implicit-euler") {
    if (explicitOnes.empty()) return "use a smaller dt (implicit-euler is already in use).";
    return "use a smaller dt: implicit-euler is in use but treats " + explicitOnes +
           " explicitly (no Jacobians), so that limits the step.";
  }
  if (implicitOnes.empty()) return "use a smaller dt.";
  return "use a smaller dt, or integrator = \"implicit-euler\" (it treats " + implicitOnes +
         " implicitly).";
}

std::array<float, 3> World::particleColor(std::size_t i) const {
  const ParticleSystem& ps = particles;
  const int m = ps.colorMap[i];
  if (m < 0) return {ps.color[3 * i], ps.color[3 * i + 1], ps.color[3 * i + 2]};
  const ColorMap& map = colorMaps[static_cast<std::size_t>(m)];
  double s = 0.0;
  switch (map.by) {
    case ColorMap::By::Age:
      s = ps.lifetime[i] > 0.0 ? ps.age[i] / ps.lifetime[i] : 0.0;
      break;
    case ColorMap::By::Speed: {
      const double* v = &ps.v[3 * i];
      s = (std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - map.lo) / (map.hi - map.lo);
      break;
    }
    case ColorMap::By::Id:  // golden-ratio hashing spreads consecutive ids over the ramp
      s = std::fmod(static_cast<double>(ps.id[i]) * 0.6180339887498949, 1.0);
      break;
  }
  return map.at(s);
}

void World::fillParticles(Frame& frame) const {
  const ParticleSystem& ps = particles;
  const std::size_t n = ps.count();
  frame.time = ps.t;
  frame.positions.resize(3 * n);
  frame.colors.resize(3 * n);
  frame.radii.assign(ps.radius.begin(), ps.radius.end());
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = 3 * b; i < 3 * e; ++i) frame.positions[i] = static_cast<float>(ps.x[i]);
    for (std::size_t i = b; i < e; ++i) {
      const auto c = particleColor(i);
      std::copy_n(c.data(), 3, &frame.colors[3 * i]);
    }
  });
}

void World::fillMoving(Frame& frame) const {
  fillParticles(frame);
  if (!cloths.empty()) exportCloth(frame);
}

void World::fillFrame(Frame& frame) {
  const ParticleSystem& ps = particles;
  fillParticles(frame);
  frame.trails.clear();
  if (trails) {  // only scenes that ask for trails keep a history
    std::vector<std::pair<std::size_t, std::size_t>> hidden;
    for (const ClothMesh& c : cloths)
      if (!c.showParticles) hidden.emplace_back(c.first, c.count);  // drawn as a mesh only
    trails->setHidden(std::move(hidden));
    trails->record(ps);
    frame.trails.emplace_back();
    trails->fill(ps, frame.colors, frame.trails.back());
    frame.trails.back().width = trailWidth;
  }
  if (showConstraints && particles.constraints()) exportConstraints(frame);
  if (springLines) {
    frame.trails.emplace_back();
    springLines->fill(ps, frame.trails.back());
  }
  if (arrows)
    arrows->fill(particles, frame.arrows);
  else
    frame.arrows.clear();
  frame.spheres.assign(shownSpheres.begin(), shownSpheres.end());
  frame.boxes.assign(shownBoxes.begin(), shownBoxes.end());
  frame.planes.assign(shownPlanes.begin(), shownPlanes.end());
  if (cloths.empty())
    frame.meshes.clear();  // no cloth, no mesh work
  else
    exportCloth(frame);
}

void World::exportCloth(Frame& frame) const {
  const ParticleSystem& ps = particles;
  frame.meshes.resize(cloths.size());
  bool hide = false;
  for (std::size_t k = 0; k < cloths.size(); ++k) {
    const ClothMesh& c = cloths[k];
    MeshDraw& m = frame.meshes[k];
    const double* x = &ps.x[3 * c.first];
    m.positions.resize(3 * c.count);
    for (std::size_t i = 0; i < 3 * c.count; ++i) m.positions[i] = static_cast<float>(x[i]);
    m.indices.assign(c.triangles.begin(), c.triangles.end());
    m.frontColor = c.frontColor;
    m.backColor = c.backColor;
    hide = hide || !c.showParticles;
  }
  if (!hide) return;
  // Stable compaction of the sphere arrays, skipping the hidden cloths' ranges (in build
  // order, so ascending and disjoint).
  std::size_t out = 0, from = 0;
  const auto keep = [&](std::size_t end) {  // keeps particles [from, end)
    if (out != from) {
      std::copy(frame.positions.begin() + 3 * from, frame.positions.begin() + 3 * end,
                frame.positions.begin() + 3 * out);
      std::copy(frame.colors.begin() + 3 * from, frame.colors.begin() + 3 * end,
                frame.colors.begin() + 3 * out);
      std::copy(frame.radii.begin() + from, frame.radii.begin() + end, frame.radii.begin() + out);
    }
    out += end - from;
  };
  for (const ClothMesh& c : cloths) {
    if (c.showParticles) continue;
    keep(c.first);
    from = c.first + c.count;
  }
  keep(ps.count());
  frame.positions.resize(3 * out);
  frame.colors.resize(3 * out);
  frame.radii.resize(out);
}

void World::exportConstraints(Frame& frame) const {
  TrailDraw lines;
  lines.fade = false;
  lines.width = 2.5f;
  lines.offsets.push_back(0);
  const auto point = [&](const double* p, std::array<float, 3> rgb) {
    for (int k = 0; k < 3; ++k) lines.points.push_back(static_cast<float>(p[k]));
    lines.colors.insert(lines.colors.end(), rgb.begin(), rgb.end());
  };
  const auto close = [&] {
    lines.offsets.push_back(static_cast<std::uint32_t>(lines.points.size() / 3));
  };
  const std::array<float, 3> rod{0.85f, 0.85f, 0.9f}, wire{0.55f, 0.75f, 1.0f};
  const double* x = particles.x.data();
  for (const ConstraintDef& c : particles.constraints()->defs()) {
    if (c.type == ConstraintType::Wire) {
      // e1, e2: an orthonormal basis of the circle's plane (n × a non-parallel axis).
      const auto& n = c.normal;
      const std::array<double, 3> axis =
          std::abs(n[0]) < 0.9 ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 1, 0};
      std::array<double, 3> e1{n[1] * axis[2] - n[2] * axis[1], n[2] * axis[0] - n[0] * axis[2],
                               n[0] * axis[1] - n[1] * axis[0]};
      const double len = std::hypot(e1[0], e1[1], e1[2]);
      for (double& e : e1) e /= len;
      const std::array<double, 3> e2{n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2],
                                     n[0] * e1[1] - n[1] * e1[0]};
      constexpr int kSegments = 64;
      for (int s = 0; s <= kSegments; ++s) {
        const double a = 2.0 * 3.141592653589793 * s / kSegments;
        double p[3];
        for (int k = 0; k < 3; ++k)
          p[k] = c.point[k] + c.length * (std::cos(a) * e1[k] + std::sin(a) * e2[k]);
        point(p, wire);
      }
    } else {
      point(c.type == ConstraintType::Rod ? &x[3 * c.b] : c.point.data(), rod);
      point(&x[3 * c.a], rod);
    }
    close();
  }
  frame.trails.push_back(std::move(lines));
}

std::vector<EffectTiming> World::effectTimings() const {
  std::vector<EffectTiming> out;
  std::string method(integrator->name());
  if (const std::string stats = integrator->statistics(); !stats.empty())
    method += " (" + stats + ")";  // e.g. implicit-euler's CG iterations and warnings
  out.push_back({"integrator", method, integrateSeconds_, integrator->derivEvals()});
  for (const auto& f : particles.forces())
    out.push_back({"force", f->name(), f->seconds, f->calls});
  if (flow)
    for (const auto& g : flow->fields()) out.push_back({"field", g->name(), g->seconds, g->calls});
  if (const Constraints* c = particles.constraints())
    out.push_back({"constraint",
                   c->method() == ConstraintMethod::Lagrange ? "lagrange" : "projection",
                   c->seconds, c->solves()});
  if (particleContacts)
    out.push_back(
        {"contacts", "particle contacts", particleContacts->seconds, particleContacts->contacts});
  for (const auto& c : colliders) out.push_back({"collider", c->name(), c->seconds, c->contacts});
  if (selfCollision)
    out.push_back(
        {"collider", selfCollision->name(), selfCollision->seconds, selfCollision->contacts});
  for (const auto& e : emitters) out.push_back({"emitter", "emitter", e->seconds, e->emitted});
  return out;
}

}  // namespace partsim
