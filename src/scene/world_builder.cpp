#include "scene/world_builder.h"

#include <cmath>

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

void placeBlock(ParticleSystem& ps, const BlockSpec& b, int colorMap, std::uint64_t seed,
                std::uint64_t stream, const StopFlag* stop) {
  Pcg32 rng(seed, stream);
  ParticleInit p;
  p.mass = b.mass;
  p.radius = b.radius;
  p.colorMap = static_cast<std::int16_t>(colorMap);
  std::copy(b.color.begin(), b.color.end(), p.color);
  for (long long i = 0; i < b.count; ++i) {
    if (i % kStopPollParticles == 0) pollStop(stop);
    for (int k = 0; k < 3; ++k) p.x[k] = rng.uniform(b.min[k], b.max[k]);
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

// The [[force]] objects (registry), the [[spring]]s, then the cloths' springs. Returns the
// largest |g| of the gravity forces.
double addForces(ParticleSystem& ps, const SceneSpec& spec, std::vector<ClothBuild>& cloths) {
  ForceTarget forces{.particles = ps, .seed = spec.seed};
  for (std::size_t i = 0; i < spec.forces.size(); ++i) {
    forces.stream = kForceStream + i;
    typeNamed(forceTypes(), spec.forces[i].type, "[[force]]").build(spec.forces[i], forces);
  }
  if (!spec.springs.empty()) {
    std::vector<SpringDef> defs;
    for (const auto& s : spec.springs) {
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
    ps.addForce(std::make_unique<DampedSprings>(std::move(defs)));
  }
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
    world.trails = std::make_unique<TrailHistory>(spec.trails);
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
  pollStop(stop);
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
