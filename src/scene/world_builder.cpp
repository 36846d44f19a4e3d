#include "scene/world_builder.h"

#include <cmath>
#include <numbers>

#include "scene/scene_types.h"
#include "sim/forces/spring.h"
#include "sim/random.h"

namespace partsim {
namespace {

// PCG32 streams, one per randomised thing, so adding an emitter never changes a block.
constexpr std::uint64_t kBlockStream = 1000;
constexpr std::uint64_t kEmitterStream = 2000;
constexpr std::uint64_t kForceStream = 3000;  // + index of the [[force]] (wind turbulence)

// Throws InterruptedError when `stop` asks (core/stop_flag.h).
void pollStop(const StopFlag* stop) {
  if (stop) stop->throwIfRequested("while building the scene");
}

// Two unit vectors that make (e1, e2, n) an orthonormal basis.
void planeBasis(const Vec3d& n, Vec3d& e1, Vec3d& e2) {
  const Vec3d helper = std::abs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  e1 = {n[1] * helper[2] - n[2] * helper[1], n[2] * helper[0] - n[0] * helper[2],
        n[0] * helper[1] - n[1] * helper[0]};
  const double len = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (double& c : e1) c /= len;
  e2 = {n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]};
}

// A position uniform in the block's shape: in the box; in the spherical shell between
// inner_radius and outer_radius (radius by inverting the volume fraction, r = cbrt(ri³ +
// u (ro³ - ri³)), direction from a point uniform in the unit ball); in the annulus of a disc
// or ring (r = sqrt(ri² + u (ro² - ri²)), angle uniform) plus a uniform offset of up to
// thickness/2 along the normal.
void samplePosition(const BlockSpec& b, Pcg32& rng, double* x) {
  if (b.shape == "box") {
    for (int k = 0; k < 3; ++k) x[k] = rng.uniform(b.min[k], b.max[k]);
    return;
  }
  const double ri = b.innerRadius, ro = b.outerRadius;
  if (b.shape == "sphere") {
    double d[3], r2;
    do {
      for (double& c : d) c = rng.symmetric();
      r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    } while (r2 > 1.0 || r2 < 1e-12);
    const double r = std::cbrt(ri * ri * ri + rng.uniform() * (ro * ro * ro - ri * ri * ri));
    for (int k = 0; k < 3; ++k) x[k] = b.center[k] + r * d[k] / std::sqrt(r2);
    return;
  }
  Vec3d e1, e2;
  planeBasis(b.normal, e1, e2);
  const double r = std::sqrt(ri * ri + rng.uniform() * (ro * ro - ri * ri));
  const double angle = 2.0 * std::numbers::pi * rng.uniform();
  const double h = b.thickness * (rng.uniform() - 0.5);
  for (int k = 0; k < 3; ++k)
    x[k] = b.center[k] + r * (std::cos(angle) * e1[k] + std::sin(angle) * e2[k]) + h * b.normal[k];
}

void placeBlock(ParticleSystem& ps, const BlockSpec& b, int colorMap, std::uint64_t seed,
                std::uint64_t stream, const StopFlag* stop) {
  Pcg32 rng(seed, stream);
  const Vec3d& w = b.angularVelocity;
  const bool rotating = w[0] != 0.0 || w[1] != 0.0 || w[2] != 0.0;
  const Vec3d centre = b.rotationCenter();
  ParticleInit p;
  p.mass = b.mass;
  p.radius = b.radius;
  p.colorMap = static_cast<std::int16_t>(colorMap);
  std::copy(b.color.begin(), b.color.end(), p.color);
  for (long long i = 0; i < b.count; ++i) {
    if (i % kStopPollParticles == 0) pollStop(stop);
    samplePosition(b, rng, p.x);
    double j[3] = {0, 0, 0};
    if (b.velocityJitter > 0.0) {
      // Uniform in the ball of radius velocity_jitter (rejection sampling).
      double r2;
      do {
        for (double& c : j) c = rng.symmetric();
        r2 = j[0] * j[0] + j[1] * j[1] + j[2] * j[2];
      } while (r2 > 1.0);
    }
    for (int k = 0; k < 3; ++k) p.v[k] = b.velocity[k] + b.velocityJitter * j[k];
    if (rotating) {  // v += w x (x - c): a rigid rotation about c
      const double r[3] = {p.x[0] - centre[0], p.x[1] - centre[1], p.x[2] - centre[2]};
      p.v[0] += w[1] * r[2] - w[2] * r[1];
      p.v[1] += w[2] * r[0] - w[0] * r[2];
      p.v[2] += w[0] * r[1] - w[1] * r[0];
    }
    ps.add(p);
  }
}

// The colour map a coloring asks for, as an index into world.colorMaps (-1: none).
int addColorMap(World& world, const ColoringSpec& c) {
  if (c.by == "none") return -1;
  ColorMap m;
  m.by = c.by == "age"     ? ColorMap::By::Age
         : c.by == "speed" ? ColorMap::By::Speed
                           : ColorMap::By::Id;
  m.lo = c.speedLo;
  m.hi = c.speedHi;
  m.stops = c.colors;
  world.colorMaps.push_back(m);
  return static_cast<int>(world.colorMaps.size()) - 1;
}

// The explicit particles, then the blocks', then the cloths' (whose springs are returned).
std::vector<ClothBuild> addParticles(World& world, const SceneSpec& spec, const StopFlag* stop) {
  ParticleSystem& ps = world.particles;
  long long fixed = static_cast<long long>(spec.particles.size());
  for (const auto& b : spec.blocks) fixed += b.count;
  for (const auto& c : spec.cloths) fixed += static_cast<long long>(c.params.nu) * c.params.nv;
  ps.reserve(static_cast<std::size_t>(fixed));
  for (const auto& p : spec.particles) ps.add(p);
  for (std::size_t i = 0; i < spec.blocks.size(); ++i)
    placeBlock(ps, spec.blocks[i], addColorMap(world, spec.blocks[i].coloring), spec.seed,
               kBlockStream + i, stop);
  // Cloth particles come after the explicit ones (so [[spring]] indices are unchanged) and,
  // like them, before any emitted particle: see World::permanent.
  std::vector<ClothBuild> cloths;
  for (const auto& c : spec.cloths) {
    pollStop(stop);
    cloths.push_back(buildCloth(ps, c.params));
    ClothMesh m;
    m.first = cloths.back().first;
    m.count = cloths.back().count;
    m.triangles = std::move(cloths.back().triangles);
    m.frontColor = c.frontColor;
    m.backColor = c.backColor;
    m.showParticles = c.showParticles;
    world.cloths.push_back(std::move(m));
  }
  world.permanent = ps.count();
  return cloths;
}

// The self-collision stage of the cloths that ask for it (none: no stage), before their
// springs move into the force objects: it needs to know which pairs they join.
void addSelfCollision(World& world, const SceneSpec& spec, const std::vector<ClothBuild>& cloths) {
  std::vector<ClothSelfCollision::Cloth> colliding;
  for (std::size_t i = 0; i < cloths.size(); ++i) {
    const ClothParams& p = spec.cloths[i].params;
    if (!p.selfCollision) continue;
    ClothSelfCollision::Cloth c{cloths[i].first, cloths[i].count, p.thickness, {}};
    for (const auto* kind : {&cloths[i].structural, &cloths[i].shear, &cloths[i].bend})
      for (const SpringDef& d : *kind) c.joined.emplace_back(d.a, d.b);
    colliding.push_back(std::move(c));
  }
  if (!colliding.empty())
    world.selfCollision = std::make_unique<ClothSelfCollision>(world.particles, colliding);
}

// The [[spring]]s (and spring [[rope]]s) with their rest lengths resolved: a rest left out
// is the initial distance. `shownOnly`: just those drawn ([[spring]] show).
std::vector<SpringDef> springDefs(const ParticleSystem& ps, const SceneSpec& spec,
                                  bool shownOnly = false) {
  std::vector<SpringDef> defs;
  for (const auto& s : spec.springs) {
    if (shownOnly && !s.show) continue;
    SpringDef d{s.a, s.b, s.ks, s.kd, s.rest};
    if (s.rest < 0.0) {
      double l2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double dx = ps.x[3 * s.a + k] - ps.x[3 * s.b + k];
        l2 += dx * dx;
      }
      d.rest = std::sqrt(l2);
    }
    defs.push_back(d);
  }
  return defs;
}

// [render] springs, arrows: the drawing objects of the model, only where the scene asks
// (sim/model_draw.h). Called before anything moves the particles (the rest lengths).
void addModelDraw(World& world, const SceneSpec& spec) {
  if (spec.draw.springs) {
    std::vector<SpringDef> shown = springDefs(world.particles, spec, true);
    if (!shown.empty())
      world.springLines = std::make_unique<SpringLines>(std::move(shown), spec.draw.springLines);
  }
  if (spec.draw.arrows) world.arrows = std::make_unique<ParticleArrows>(spec.draw.arrowParams);
}

// The [[force]] objects (registry), the [[spring]]s, then the cloths' springs. Returns the
// largest |g| of the gravity forces.
double addForces(ParticleSystem& ps, const SceneSpec& spec, std::vector<ClothBuild>& cloths) {
  ForceTarget forces{.particles = ps, .seed = spec.seed};
  for (std::size_t i = 0; i < spec.forces.size(); ++i) {
    forces.stream = kForceStream + i;
    typeNamed(forceTypes(), spec.forces[i].type, "[[force]]").build(spec.forces[i], forces);
  }
  if (!spec.springs.empty()) ps.addForce(std::make_unique<DampedSprings>(springDefs(ps, spec)));
  // One force object per spring kind per cloth: "cloth structural springs x4032".
  for (std::size_t i = 0; i < cloths.size(); ++i) {
    const std::string label =
        cloths.size() == 1 ? std::string("cloth") : "cloth " + std::to_string(i + 1);
    for (auto [kind, defs] :
         {std::pair{"structural", &cloths[i].structural}, std::pair{"shear", &cloths[i].shear},
          std::pair{"bend", &cloths[i].bend}})
      if (!defs->empty())
        ps.addForce(
            std::make_unique<DampedSprings>(std::move(*defs), label + " " + kind + " springs"));
  }
  return forces.gravity;
}

// The integrator and the step settings; `gravity` (the largest |g|) sets the rest speed.
void setUpStepping(World& world, const SceneSpec& spec, double gravity) {
  IntegratorOptions io;
  io.dt = spec.dt;
  io.tolerance = spec.tolerance;
  io.cgTolerance = spec.cgTolerance;
  io.cgMaxIterations = spec.cgMaxIterations;
  io.cgPreconditioner = spec.cgPreconditioner;
  io.cgWarmStart = spec.cgWarmStart;
  if (spec.trails > 0) {
    world.trails = std::make_unique<TrailHistory>(spec.trails, spec.draw.trailParticles);
    world.trailWidth = spec.trailWidth;
  }
  world.integrator = makeIntegrator(spec.integrator, io);
  world.dt = spec.dt;
  world.maxSpeed = spec.maxSpeed;
  // A contact whose outgoing normal speed is below what gravity adds in a couple of steps
  // comes to rest: otherwise a particle on the ground would hop by g·h every step.
  const double frameStep = 1.0 / spec.fps;
  const double h = frameStep / std::ceil(frameStep / spec.dt - 1e-9);
  world.restSpeed = spec.restSpeed > 0.0 ? spec.restSpeed : std::max(1e-3, 2.0 * gravity * h);
}

// [collisions] particles = true: the contact stage, with every collider as a static body of
// its surface's restitution and friction, and each cloth's own pairs skipped.
void addParticleContacts(World& world, const CollisionsSpec& c,
                         const std::vector<ContactParams>& surfaces) {
  world.particleContacts = std::make_unique<ParticleContacts>(c.params);
  for (std::size_t k = 0; k < world.colliders.size(); ++k)
    world.particleContacts->addCollider(*world.colliders[k], surfaces[k]);
  for (const ClothMesh& m : world.cloths) world.particleContacts->addGroup(m.first, m.count);
  world.particleContacts->separate(world.particles);  // frame 0 shows no overlap
}

}  // namespace

std::unique_ptr<World> buildWorld(const SceneSpec& spec, const StopFlag* stop) {
  pollStop(stop);
  auto world = std::make_unique<World>();
  world->setStopFlag(stop);
  std::vector<ClothBuild> cloths = addParticles(*world, spec, stop);
  addSelfCollision(*world, spec, cloths);
  pollStop(stop);
  addModelDraw(*world, spec);
  const double gravity = addForces(world->particles, spec, cloths);
  std::vector<ContactParams> surfaces;  // per built collider, its [[collider]]'s keys
  for (const auto& c : spec.colliders) {
    typeNamed(colliderTypes(), c.type, "[[collider]]").build(c, *world);
    surfaces.resize(world->colliders.size(), c.contact);  // a type may build several
  }
  if (!spec.constraints.defs.empty()) {  // only scenes that declare constraints have them
    auto c = std::make_unique<Constraints>(spec.constraints.defs, spec.constraints.params);
    c->settle(world->particles);  // frame 0 on the constraints, its velocities along them
    world->particles.setConstraints(std::move(c));
    world->showConstraints = spec.constraints.show;
  }
  if (spec.collisions.particles) addParticleContacts(*world, spec.collisions, surfaces);
  for (std::size_t i = 0; i < spec.emitters.size(); ++i) {
    const EmitterSpec& e = spec.emitters[i];
    EmitterParams p = e.params;
    p.colorMap = addColorMap(*world, e.coloring);
    world->emitters.push_back(std::make_unique<Emitter>(p, spec.seed, kEmitterStream + i));
  }
  if (!spec.fields.empty()) {  // a flow scene: x' = sum of g(x, t), integrated as first order
    world->flow = std::make_unique<FlowSystem>(world->particles);
    for (const auto& g : spec.fields)
      typeNamed(fieldTypes(), g.type, "[[field]]").build(g, *world->flow);
    world->flow->syncVelocities();  // frame 0 shows the flow velocity too
  }
  setUpStepping(*world, spec, gravity);
  return world;
}

std::vector<std::unique_ptr<World>> buildLanes(const SceneSpec& spec, const StopFlag* stop) {
  std::vector<std::unique_ptr<World>> lanes;
  if (spec.compareIntegrators.empty()) {
    lanes.push_back(buildWorld(spec, stop));
    return lanes;
  }
  for (const auto& name : spec.compareIntegrators) {
    SceneSpec copy = spec;
    copy.integrator = name;
    lanes.push_back(buildWorld(copy, stop));
  }
  return lanes;
}

std::array<float, 3> laneOffset(const SceneSpec& spec, std::size_t k, std::size_t n) {
  const double s = static_cast<double>(k) - 0.5 * static_cast<double>(n - 1);
  return {static_cast<float>(s * spec.compareOffset[0]),
          static_cast<float>(s * spec.compareOffset[1]),
          static_cast<float>(s * spec.compareOffset[2])};
}

void fillLanesFrame(const SceneSpec& spec, std::vector<std::unique_ptr<World>>& lanes, Frame& out,
                    Frame& scratch) {
  if (lanes.size() == 1) {
    lanes.front()->fillFrame(out);
    return;
  }
  out.clear();
  out.time = lanes.front()->particles.t;
  for (std::size_t lane = 0; lane < lanes.size(); ++lane) {
    lanes[lane]->fillFrame(scratch);
    out.appendShifted(scratch, laneOffset(spec, lane, lanes.size()));
  }
}

}  // namespace partsim
