// floor_simulate.cpp — the "floor" of the 1M-particle row of scripts/bench.sh: what
// `partsim simulate SCENE` costs when written by hand for exactly this workload. Same
// process layout as partsim: parse the scene (partsim's parser), place the first
// [[particles]] block with the same generator calls, step to the end in the same frame
// intervals, print the energy. The step is the same arithmetic as partsim's (gravity + drag,
// symplectic Euler, one plane with restitution, resting contact and Coulomb friction), in
// plain structure-of-arrays loops over blocks of 512 particles: a vectorisable pass for the
// particles away from the plane (contact test as an arithmetic select), then a scalar pass
// for the few at it. Prints the same energy as partsim's summary (bit-identical arithmetic).
// Only scenes of that shape: one block, forces gravity and drag, one plane collider.
// Usage: floor_simulate SCENE.toml [--state FILE]   (--state: the final x and v, one particle a
// line "i,x,y,z,vx,vy,vz" with 17 digits, to compare with the last frame of partsim's --trace)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "core/multiversion.h"
#include "scene/scene_spec.h"
#include "sim/random.h"

using namespace partsim;

namespace {

struct Floor {
  std::vector<double> x, v, m, w;  // w = 1/m
  std::vector<std::uint8_t> resting, sticking, flag;
  std::vector<float> normal;  // contact normal of resting particles (as partsim: floats)
  double g[3] = {0, 0, 0}, k = 0.0;
  double p[3] = {0, 0, 0}, n[3] = {0, 1, 0}, restitution = 0.5, friction = 0.0;
  double restSpeed = 0.05;
  float frictionF = 0.0f;

  double distance(const double* q) const {
    return (q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1] + (q[2] - p[2]) * n[2];
  }

  // The force on particle i with the resting-contact correction (partsim:
  // ParticleSystem::applyContactForces), for a resting particle only.
  void restingForce(std::size_t i, double* fi) {
    const float* nrm = &normal[3 * i];
    const double fn = fi[0] * nrm[0] + fi[1] * nrm[1] + fi[2] * nrm[2];
    if (fn >= 0.0) {
      sticking[i] = 0;
      return;
    }
    for (int c = 0; c < 3; ++c) fi[c] -= fn * nrm[c];
    const double normalForce = -fn, mu = frictionF;
    if (mu <= 0.0) return;
    const double* vi = &v[3 * i];
    const double vn = vi[0] * nrm[0] + vi[1] * nrm[1] + vi[2] * nrm[2];
    double vt[3], vt2 = 0.0, ft2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      vt[c] = vi[c] - vn * nrm[c];
      vt2 += vt[c] * vt[c];
      ft2 += fi[c] * fi[c];
    }
    const double limit = mu * normalForce;
    if (vt2 < restSpeed * restSpeed && ft2 <= limit * limit) {
      for (int c = 0; c < 3; ++c) fi[c] = 0.0;
      sticking[i] = 1;
      return;
    }
    sticking[i] = 0;
    const double* dir = vt2 > 0.0 ? vt : fi;
    const double len = std::sqrt(vt2 > 0.0 ? vt2 : ft2);
    if (len > 0.0) {
      const double s = limit / len;
      for (int c = 0; c < 3; ++c) fi[c] -= s * dir[c];
    }
  }

  // The plane's response (partsim: PlaneCollider + respond in sim/collider.cpp).
  void collide(std::size_t i) {
    double* xi = &x[3 * i];
    const double d = distance(xi);
    if (d >= 1e-9) return;
    if (d < 0.0)
      for (int c = 0; c < 3; ++c) xi[c] -= d * n[c];
    double* vi = &v[3 * i];
    const double vn = vi[0] * n[0] + vi[1] * n[1] + vi[2] * n[2];
    double vt[3];
    for (int c = 0; c < 3; ++c) vt[c] = vi[c] - vn * n[c];
    bool rest;
    if (vn > -restSpeed) {
      rest = vn < restSpeed;
      if (vn < 0.0)
        for (int c = 0; c < 3; ++c) vi[c] = vt[c];
    } else {
      const double outgoing = -restitution * vn;
      rest = outgoing < restSpeed;
      const double keep = 1.0 - friction;
      for (int c = 0; c < 3; ++c) vi[c] = keep * vt[c] + (rest ? 0.0 : outgoing) * n[c];
      for (int c = 0; c < 3; ++c) vt[c] *= keep;
    }
    if (!rest) return;
    resting[i] = 1;
    for (int c = 0; c < 3; ++c) normal[3 * i + c] = static_cast<float>(n[c]);
    const double vt2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
    if (sticking[i] && vt2 < restSpeed * restSpeed)
      for (int c = 0; c < 3; ++c) vi[c] = std::max(0.0, vn) * n[c];
  }

  // One step of particles [b, e). Multi-versioned like partsim's force and rk4 loops
  // (core/multiversion.h), so that the floor gets the same vector width on this CPU.
  PARTSIM_MULTIVERSION void stepBlock(std::size_t b, std::size_t e, double h) {
    // Pass 1, vectorisable: particles neither resting nor ending the step at the plane.
    // The others (flag) keep their state for pass 2 (an arithmetic select, no branch).
    for (std::size_t i = b; i < e; ++i) {
      double xn[3], vn[3];
      for (int c = 0; c < 3; ++c) {
        const double f = (m[i] * g[c] + 0.0) - k * v[3 * i + c];  // f = 0 + m g - k v
        vn[c] = v[3 * i + c] + h * (f * w[i]);
        xn[c] = x[3 * i + c] + h * vn[c];
      }
      const double d = (xn[0] - p[0]) * n[0] + (xn[1] - p[1]) * n[1] + (xn[2] - p[2]) * n[2];
      const bool special = (resting[i] != 0) | (d < 1e-9);
      flag[i] = special;
      for (int c = 0; c < 3; ++c) {
        v[3 * i + c] = special ? v[3 * i + c] : vn[c];
        x[3 * i + c] = special ? x[3 * i + c] : xn[c];
      }
    }
    // Pass 2, scalar: the flagged ones, the whole step as partsim takes it.
    for (std::size_t i = b; i < e; ++i) {
      if (!flag[i]) continue;
      double f[3];
      for (int c = 0; c < 3; ++c) f[c] = (m[i] * g[c] + 0.0) - k * v[3 * i + c];
      if (resting[i]) restingForce(i, f);
      for (int c = 0; c < 3; ++c) {
        v[3 * i + c] += h * (f[c] * w[i]);
        x[3 * i + c] += h * v[3 * i + c];
      }
      resting[i] = 0;
      collide(i);
    }
  }

  double energy() const {
    double ke = 0.0, pe = 0.0;
    const std::size_t count = m.size();
    for (std::size_t i = 0; i < count; ++i) {
      const double* vi = &v[3 * i];
      ke += 0.5 * m[i] * (vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]);
    }
    for (std::size_t i = 0; i < count; ++i) {
      const double* xi = &x[3 * i];
      pe -= m[i] * (g[0] * xi[0] + g[1] * xi[1] + g[2] * xi[2]);
    }
    return ke + pe;
  }
};

}  // namespace

int main(int argc, char** argv) try {
  const bool dumpState = argc == 4 && std::string(argv[2]) == "--state";
  if (argc != 2 && !dumpState) {
    std::fprintf(stderr, "usage: floor_simulate SCENE.toml [--state FILE]\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const SceneSpec spec = parseScene(argv[1]);
  if (spec.blocks.size() != 1 || spec.colliders.size() != 1 || spec.colliders[0].type != "plane" ||
      spec.integrator != "symplectic-euler") {
    std::fprintf(stderr,
                 "floor_simulate: needs one [[particles]] block, one plane, "
                 "symplectic-euler\n");
    return 2;
  }
  Floor fl;
  double gmax = 0.0;
  for (const ForceSpec& f : spec.forces) {
    if (f.type == "gravity") {
      for (int c = 0; c < 3; ++c) fl.g[c] += f.g[c];
      gmax = std::max(gmax, std::sqrt(f.g[0] * f.g[0] + f.g[1] * f.g[1] + f.g[2] * f.g[2]));
    } else if (f.type == "drag") {
      fl.k = f.k;
    }
  }
  const ColliderSpec& col = spec.colliders[0];
  const double len = std::sqrt(col.normal[0] * col.normal[0] + col.normal[1] * col.normal[1] +
                               col.normal[2] * col.normal[2]);
  for (int c = 0; c < 3; ++c) fl.p[c] = col.point[c], fl.n[c] = col.normal[c] / len;
  fl.restitution = col.contact.restitution;
  fl.friction = col.contact.friction;
  fl.frictionF = static_cast<float>(col.contact.friction);
  const double frameStep = 1.0 / spec.fps;
  const double hNominal = frameStep / std::ceil(frameStep / spec.dt - 1e-9);
  fl.restSpeed = spec.restSpeed > 0.0 ? spec.restSpeed : std::max(1e-3, 2.0 * gmax * hNominal);

  // Placement: partsim's placeBlock (scene/world_builder.cpp), the same generator calls.
  const BlockSpec& b = spec.blocks[0];
  const auto count = static_cast<std::size_t>(b.count);
  fl.x.resize(3 * count);
  fl.v.resize(3 * count);
  fl.m.assign(count, b.mass);
  fl.w.assign(count, 1.0 / b.mass);
  fl.resting.assign(count, 0);
  fl.sticking.assign(count, 0);
  fl.flag.assign(count, 0);
  fl.normal.assign(3 * count, 0.0f);
  Pcg32 rng(spec.seed, 1000);
  for (std::size_t i = 0; i < count; ++i) {
    for (int c = 0; c < 3; ++c) fl.x[3 * i + c] = rng.uniform(b.min[c], b.max[c]);
    double j[3] = {0, 0, 0};
    if (b.velocityJitter > 0.0) {
      double r2;
      do {
        for (double& c : j) c = rng.symmetric();
        r2 = j[0] * j[0] + j[1] * j[1] + j[2] * j[2];
      } while (r2 > 1.0);
    }
    for (int c = 0; c < 3; ++c) fl.v[3 * i + c] = b.velocity[c] + b.velocityJitter * j[c];
  }
  const auto t1 = std::chrono::steady_clock::now();
  const double e0 = fl.energy();

  // The frame loop of partsim's pipeline: equal steps per frame interval (World::advanceTo).
  constexpr std::size_t kBlock = 512;
  double t = 0.0;
  long long steps = 0;
  const int frames = spec.frameCount();
  for (int frame = 1; frame < frames; ++frame) {
    const double target = static_cast<double>(frame) / spec.fps;
    const double interval = target - t;
    const auto nSteps =
        std::max<long long>(1, static_cast<long long>(std::ceil(interval / spec.dt - 1e-9)));
    const double h = interval / static_cast<double>(nSteps);
    for (long long s = 0; s < nSteps; ++s, ++steps)
      for (std::size_t i = 0; i < count; i += kBlock)
        fl.stepBlock(i, std::min(count, i + kBlock), h);
    t = target;
  }
  const auto t2 = std::chrono::steady_clock::now();
  const double e1 = fl.energy();
  const auto secs = [](auto a, auto z) { return std::chrono::duration<double>(z - a).count(); };
  std::printf(
      "floor_simulate: %zu particles, %lld steps\n  build      %.3f s\n  simulate   %.3f s"
      "\n  energy     %g J -> %g J (%.17g)\n",
      count, steps, secs(t0, t1), secs(t1, t2), e0, e1, e1);
  if (dumpState) {
    std::FILE* out = std::fopen(argv[3], "w");
    if (!out) {
      std::fprintf(stderr, "floor_simulate: cannot write %s\n", argv[3]);
      return 2;
    }
    for (std::size_t i = 0; i < count; ++i) {
      const double* xi = &fl.x[3 * i];
      const double* vi = &fl.v[3 * i];
      std::fprintf(out, "%zu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", i, xi[0], xi[1], xi[2], vi[0],
                   vi[1], vi[2]);
    }
    std::fclose(out);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "floor_simulate: %s\n", e.what());
  return 2;
}
