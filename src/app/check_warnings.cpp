// check_warnings.cpp — the rules of check_warnings.h.
//
// Stiffness: each effect is reduced to the test equation of a linear stability analysis
// (Hairer & Wanner, "Solving ODEs II", IV.2): a spring system's fastest mode is an
// oscillator of angular frequency w with damping rate g, bounded by Gershgorin's circle
// theorem on M^-1 K (w^2 <= max_i 2 sum_j ks_j / m_i over the springs j at particle i, and
// the same with kd for g); drag and wind are a decay of rate k/m. The integrator's
// amplification per step rho follows from its stability function (euler 1 + z, midpoint the
// 2nd-order Taylor polynomial, rk4 the 4th, implicit Euler 1/(1 - z) for a force with
// Jacobians and 1 + z for one it treats explicitly) or, for symplectic Euler and velocity
// Verlet, from the eigenvalues of the step matrix of the damped oscillator. An effect is
// flagged when rho^N, its amplitude's growth over the run's N steps, exceeds 10; the
// largest growth is named as the culprit, with the dt that would keep it below 10.
// dopri5 chooses its own step and is not flagged.
#include "app/check_warnings.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>

#include "app/memory_estimate.h"

namespace partsim {

namespace {

using cd = std::complex<double>;

constexpr double kGrowthLimit = 10.0;  // amplitude growth over the run that is flagged

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// ---- stiffness ---------------------------------------------------------------------------

// An effect as a test equation: x'' = -w2 x - g x' (w2 = omega^2, g = damping rate, 1/s).
struct Mode {
  std::string effect;   // "[[spring]] 3 (particles 2-3)", "[[force]] 1 (drag)"
  std::string numbers;  // "ks·h²/m = 5.2, kd·h/m = 0.01"
  double w2 = 0, g = 0;
  bool hasJacobians = true;  // implicit Euler treats it implicitly
};

// Spectral radius of the 2x2 matrix [[a, b], [c, d]].
double spectralRadius(double a, double b, double c, double d) {
  const double tr = a + d, det = a * d - b * c;
  const cd disc = std::sqrt(cd(tr * tr / 4 - det, 0));
  return std::max(std::abs(tr / 2 + disc), std::abs(tr / 2 - disc));
}

// Amplification per step of `integrator` at step h on the mode.
double amplification(const std::string& integrator, const Mode& m, double h) {
  if (integrator == "symplectic-euler" || integrator == "verlet") {
    // v' = v + h (-w2 x - g v), x' = x + h v' on (v, x).
    const double a = 1 - h * m.g, b = -h * m.w2;
    return spectralRadius(a, b, h * a, 1 + h * b);
  }
  // eigenvalues of the first-order system: lambda = -g/2 +- sqrt(g^2/4 - w2)
  const cd root = std::sqrt(cd(m.g * m.g / 4 - m.w2, 0));
  double rho = 0;
  for (const cd lambda : {-m.g / 2 + root, -m.g / 2 - root}) {
    const cd z = h * lambda;
    cd r;
    if (integrator == "implicit-euler")
      r = m.hasJacobians ? 1.0 / (1.0 - z) : 1.0 + z;
    else if (integrator == "euler")
      r = 1.0 + z;
    else if (integrator == "midpoint")
      r = 1.0 + z + z * z / 2.0;
    else  // rk4
      r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    rho = std::max(rho, std::abs(r));
  }
  return rho;
}

// log of the amplitude growth over `duration` at step h.
double logGrowth(const std::string& integrator, const Mode& m, double h, double duration) {
  return std::ceil(duration / h) * std::log(std::max(amplification(integrator, m, h), 1e-300));
}

// The largest step at which the mode does not grow (rho <= 1), or, for a method that grows
// at every step (euler, midpoint on an undamped oscillator), the largest that keeps the
// growth over the run below kGrowthLimit. Bisection on log h.
double safeStep(const std::string& integrator, const Mode& m, double h, double duration) {
  const bool stableExists = amplification(integrator, m, h * 1e-6) <= 1 + 1e-12;
  auto ok = [&](double step) {
    return stableExists ? amplification(integrator, m, step) <= 1 + 1e-12
                        : logGrowth(integrator, m, step, duration) <= std::log(kGrowthLimit);
  };
  double lo = std::log(h * 1e-6), hi = std::log(h);
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (ok(std::exp(mid)) ? lo : hi) = mid;
  }
  return std::exp(lo);
}

double particleMass(const SceneSpec& s, std::size_t i) {
  return s.particles[i].pinned ? std::numeric_limits<double>::infinity() : s.particles[i].mass;
}

// The lightest movable particle's mass (what drag and wind are stiffest on).
double lightestMass(const SceneSpec& s) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.particles.size(); ++i) m = std::min(m, particleMass(s, i));
  for (const auto& b : s.blocks) m = std::min(m, b.mass);
  for (const auto& e : s.emitters) m = std::min(m, e.params.mass);
  for (const auto& c : s.cloths)
    m = std::min(m, c.params.mass / (static_cast<double>(c.params.nu) * c.params.nv));
  return m;
}

// [[spring]]: the Gershgorin bound at the particle where it is largest.
void springModes(const SceneSpec& s, double h, std::vector<Mode>& out) {
  if (s.springs.empty()) return;
  std::vector<double> ks(s.particles.size(), 0.0), kd(s.particles.size(), 0.0);
  for (const auto& sp : s.springs)
    for (const std::size_t i : {sp.a, sp.b}) ks[i] += sp.ks, kd[i] += sp.kd;
  std::size_t worst = 0;
  double w2 = -1;
  for (std::size_t i = 0; i < ks.size(); ++i)
    if (const double v = 2 * ks[i] / particleMass(s, i); v > w2) w2 = v, worst = i;
  if (w2 <= 0) return;
  Mode m;
  m.effect = "[[spring]] at [[particle]] " + std::to_string(worst);
  m.w2 = w2;
  m.g = 2 * kd[worst] / particleMass(s, worst);
  m.numbers = fmt("2·Σks·h²/m = %.3g, 2·Σkd·h/m = %.3g", w2 * h * h, m.g * h);
  out.push_back(m);
}

// [[cloth]] k: an interior particle has 4 structural, 4 shear and 4 bend springs.
void clothModes(const SceneSpec& s, double h, std::vector<Mode>& out) {
  for (std::size_t k = 0; k < s.cloths.size(); ++k) {
    const ClothParams& c = s.cloths[k].params;
    const double m = c.mass / (static_cast<double>(c.nu) * c.nv);
    Mode mode;
    mode.effect = "[[cloth]] " + std::to_string(k);
    mode.w2 = 8 * (c.structural.ks + c.shear.ks + c.bend.ks) / m;
    mode.g = 8 * (c.structural.kd + c.shear.kd + c.bend.kd) / m;
    mode.numbers = fmt("8·Σks·h²/m = %.3g (m = %.3g kg per particle)", mode.w2 * h * h, m);
    out.push_back(mode);
  }
}

// [[force]] drag and wind: a decay of rate k/m on the lightest particle.
void dampingModes(const SceneSpec& s, double h, std::vector<Mode>& out) {
  const double m = lightestMass(s);
  if (!std::isfinite(m)) return;
  for (std::size_t k = 0; k < s.forces.size(); ++k) {
    const ForceSpec& f = s.forces[k];
    if ((f.type != "drag" && f.type != "wind") || f.k <= 0) continue;
    Mode mode;
    mode.effect = "[[force]] " + std::to_string(k) + " (" + f.type + ")";
    mode.g = f.k / m;
    mode.hasJacobians = f.type == "drag";
    mode.numbers = fmt("k·h/m = %.3g (k = %g, lightest m = %.3g kg)", mode.g * h, f.k, m);
    out.push_back(mode);
  }
}

std::vector<std::string> integratorsOf(const SceneSpec& s) {
  return s.compareIntegrators.empty() ? std::vector<std::string>{s.integrator}
                                      : s.compareIntegrators;
}

void stiffnessWarnings(const SceneSpec& s, std::vector<CheckWarning>& out) {
  // the step in use: each frame is ceil((1/fps)/dt) equal steps (docs/scene-format.md)
  const double frameStep = 1.0 / s.fps;
  const double h = frameStep / std::ceil(frameStep / s.dt - 1e-9);
  std::vector<Mode> modes;
  springModes(s, h, modes);
  clothModes(s, h, modes);
  dampingModes(s, h, modes);
  for (const std::string& integ : integratorsOf(s)) {
    if (integ == "dopri5") continue;
    std::vector<std::pair<double, const Mode*>> flagged;
    for (const Mode& m : modes)
      if (const double lg = logGrowth(integ, m, h, s.duration); lg > std::log(kGrowthLimit))
        flagged.emplace_back(lg, &m);
    std::sort(flagged.begin(), flagged.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t k = 0; k < flagged.size(); ++k) {
      const Mode& m = *flagged[k].second;
      std::string msg = (k == 0 ? "the culprit: " : "also: ") + m.effect + " under " + integ +
                        " at dt " + fmt("%g", h) + ": " + m.numbers + "; amplitude ×" +
                        fmt("%.3g", std::exp(std::min(flagged[k].first, 700.0))) +
                        " over the run. Use dt ≤ " + fmt("%.3g", safeStep(integ, m, h, s.duration));
      if (integ == "implicit-euler" && !m.hasJacobians)
        msg += " (implicit-euler is in use but treats " + m.effect + " explicitly)";
      else if (integ != "implicit-euler" && m.hasJacobians)
        msg += ", or integrator = \"implicit-euler\" (it treats this implicitly)";
      out.push_back({"stiffness", msg});
    }
  }
}

// ---- geometry ------------------------------------------------------------------------------

double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }

// Where particles start and how fast: one entry per explicit particle, block corner and
// emitter.
struct Source {
  Vec3d x;
  double speed;
};

std::vector<Source> sources(const SceneSpec& s) {
  std::vector<Source> out;
  for (const auto& p : s.particles)
    if (!p.pinned) out.push_back({{p.x[0], p.x[1], p.x[2]}, std::hypot(p.v[0], p.v[1], p.v[2])});
  for (const auto& b : s.blocks) {
    // the corners of the box that holds the block's shape, at the block's fastest speed
    Vec3d lo = b.min, hi = b.max;
    if (b.shape != "box")
      for (int k = 0; k < 3; ++k)
        lo[k] = b.center[k] - b.outerRadius, hi[k] = b.center[k] + b.outerRadius;
    const Vec3d rc = b.rotationCenter();
    std::vector<Vec3d> corners;
    double reach = 0;  // the farthest corner from the rotation centre
    for (int c = 0; c < 8; ++c) {
      corners.push_back({c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]});
      const Vec3d& x = corners.back();
      reach = std::max(reach, norm({x[0] - rc[0], x[1] - rc[1], x[2] - rc[2]}));
    }
    const double speed = norm(b.velocity) + b.velocityJitter + norm(b.angularVelocity) * reach;
    for (const Vec3d& x : corners) out.push_back({x, speed});
  }
  for (const auto& e : s.emitters)
    out.push_back({e.params.position, e.params.speed + e.params.speedJitter});
  return out;
}

const ForceSpec* gravityOf(const SceneSpec& s) {
  for (const auto& f : s.forces)
    if (f.type == "gravity" && norm(f.g) > 0) return &f;
  return nullptr;
}

// Only gravity and drag act (no springs, cloth, fields or other forces): then nothing rises
// above h0 + v²/(2g).
bool ballisticOnly(const SceneSpec& s) {
  if (!s.springs.empty() || !s.cloths.empty() || !s.fields.empty()) return false;
  for (const auto& f : s.forces)
    if (f.type != "gravity" && f.type != "drag") return false;
  return true;
}

float largestRadius(const SceneSpec& s) {
  float r = 0;
  for (const auto& p : s.particles) r = std::max(r, p.radius);
  for (const auto& b : s.blocks) r = std::max(r, b.radius);
  for (const auto& e : s.emitters) r = std::max(r, e.params.size + e.params.sizeJitter);
  return r;
}

// The lowest point of a collider along `up` that a particle could touch from below.
double lowestPoint(const ColliderSpec& c, const Vec3d& up) {
  if (c.type == "sphere") return dot(c.center, up) - c.radius;
  if (c.type == "box") {
    double lo = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 8; ++k)
      lo = std::min(lo, dot({k & 1 ? c.boxMax[0] : c.boxMin[0], k & 2 ? c.boxMax[1] : c.boxMin[1],
                             k & 4 ? c.boxMax[2] : c.boxMin[2]},
                            up));
    return lo;
  }
  // a plane facing down (a ceiling): its surface; a plane facing up is a floor (reachable)
  return dot(c.normal, up) < -0.99 ? dot(c.point, up) : -std::numeric_limits<double>::infinity();
}

void colliderWarnings(const SceneSpec& s, std::vector<CheckWarning>& out) {
  const std::vector<Source> src = sources(s);
  if (src.empty()) return;
  const ForceSpec* grav = gravityOf(s);
  const float rMax = largestRadius(s);
  const double contactR = s.collisions.particles ? rMax : 0.0;
  // Unreachable: under gravity alone, a collider above the highest point any particle reaches.
  if (grav && ballisticOnly(s)) {
    const double g = norm(grav->g);
    const Vec3d up{-grav->g[0] / g, -grav->g[1] / g, -grav->g[2] / g};
    double reach = -std::numeric_limits<double>::infinity();
    for (const Source& p : src) reach = std::max(reach, dot(p.x, up) + p.speed * p.speed / (2 * g));
    for (std::size_t k = 0; k < s.colliders.size(); ++k) {
      const ColliderSpec& c = s.colliders[k];
      if (c.type == "box" && c.inside) continue;  // a container holds them
      const double low = lowestPoint(c, up);
      if (low > reach + contactR)
        out.push_back({"unreachable", "[[collider]] " + std::to_string(k) + " (" + c.type +
                                          ") is out of reach: " + "its lowest point is " +
                                          fmt("%.3g", low - reach) +
                                          " m above the highest any particle gets (h + v²/2g)"});
    }
  }
  for (std::size_t k = 0; k < s.colliders.size(); ++k) {
    const ColliderSpec& c = s.colliders[k];
    if (c.type != "plane") continue;
    const double n = norm(c.normal);
    auto side = [&](const Vec3d& x) {
      return ((x[0] - c.point[0]) * c.normal[0] + (x[1] - c.point[1]) * c.normal[1] +
              (x[2] - c.point[2]) * c.normal[2]) /
             n;
    };
    // Every particle behind the plane: its normal points away from all of them.
    if (std::all_of(src.begin(), src.end(), [&](const Source& p) { return side(p.x) < 0; }))
      out.push_back({"wrong-side", "every particle starts behind [[collider]] " +
                                       std::to_string(k) +
                                       " (plane): its normal points away from them, so the "
                                       "first step puts them all on the plane; flip `normal`?"});
    // A hidden floor above the drawn ground: everything comes to rest in mid-air.
    const double upness = c.normal[1] / n;
    const double above = c.point[1] - s.render.groundHeight;
    if (!c.show && s.render.ground && upness > 0.99 && above > std::max(0.01, 2.0 * rMax))
      out.push_back({"hidden-floor", "[[collider]] " + std::to_string(k) +
                                         " (plane, show = false) lies " + fmt("%.3g", above) +
                                         " m above the drawn ground (ground_height " +
                                         fmt("%g", s.render.groundHeight) +
                                         "): particles will rest on an invisible floor in "
                                         "mid-air; set show = true or move it"});
  }
  // A drawn sphere whose size disagrees with where particles stop: their centres stop at
  // `radius` (+ their radius with [collisions] particles), their surfaces at that minus r.
  for (std::size_t k = 0; k < s.colliders.size(); ++k) {
    const ColliderSpec& c = s.colliders[k];
    if (c.type != "sphere" || !c.show || c.drawRadius < 0) continue;
    const double surface = c.radius + contactR - rMax;  // where a resting particle's surface is
    const double off = surface - c.drawRadius;
    if (std::abs(off) > std::max(1e-3, static_cast<double>(rMax)))
      out.push_back({"collider-radius",
                     "[[collider]] " + std::to_string(k) + " (sphere) is drawn at radius " +
                         fmt("%g", c.drawRadius) + " m but particles of radius " + fmt("%g", rMax) +
                         " m stop with their surface at " + fmt("%.3g", surface) +
                         " m from its centre: they " + (off > 0 ? "float " : "sink ") +
                         fmt("%.3g", std::abs(off)) + " m " + (off > 0 ? "off it" : "into it") +
                         (s.collisions.particles ? "" : " (colliders meet particle centres)")});
  }
}

// A drawn box whose draw_margin disagrees with where particles stop: the drawn faces lie
// draw_margin beyond the collision surface, a resting particle's surface r beyond it for
// point contacts and on it with [collisions] particles.
void boxMarginWarnings(const SceneSpec& s, std::vector<CheckWarning>& out) {
  const float rMax = largestRadius(s);
  const double expected = s.collisions.particles ? 0.0 : rMax;
  for (std::size_t k = 0; k < s.colliders.size(); ++k) {
    const ColliderSpec& c = s.colliders[k];
    if (c.type != "box" || !c.show) continue;
    const double off = c.drawMargin - expected;  // > 0: the drawn face is beyond the particles
    if (std::abs(off) > std::max(1e-3, static_cast<double>(rMax)))
      out.push_back(
          {"collider-radius",
           "[[collider]] " + std::to_string(k) + " (box) is drawn " + fmt("%g", c.drawMargin) +
               " m beyond its surface but particles of radius " + fmt("%g", rMax) + " m stop " +
               fmt("%.3g", expected) + " m beyond it: they " + (off > 0 ? "float " : "sink ") +
               fmt("%.3g", std::abs(off)) + " m " + (off > 0 ? "off" : "into") +
               " its drawn faces; draw_margin = " + fmt("%.3g", expected) + " fits"});
  }
}

// Fast particles against small colliders: a particle that moves more than a particle radius
// ([collisions]) or half a sphere collider's radius per step can pass through.
void speedWarnings(const SceneSpec& s, std::vector<CheckWarning>& out) {
  double v = 0;
  double top = -std::numeric_limits<double>::infinity(), bottom = -top;
  for (const Source& p : sources(s)) {
    v = std::max(v, p.speed);
    top = std::max(top, p.x[1]);
    bottom = std::min(bottom, p.x[1]);
  }
  if (const ForceSpec* g = gravityOf(s); g && std::isfinite(top)) {
    for (const auto& c : s.colliders)
      if (c.type == "plane") bottom = std::min(bottom, c.point[1]);
    v += std::sqrt(2 * norm(g->g) * std::max(0.0, top - bottom));  // a fall through the scene
  }
  const double travel = v * s.dt;
  if (travel <= 0) return;
  auto flag = [&](const std::string& what, double scale) {
    if (travel > scale)
      out.push_back(
          {"speed", fmt("particles up to %.3g m/s move %.3g m per step (dt %g)", v, travel, s.dt) +
                        ", more than " + what + fmt(" (%.3g m): contacts can be missed", scale) +
                        fmt("; use dt ≤ %.3g", scale / v)});
  };
  if (s.collisions.particles) {
    float rMin = std::numeric_limits<float>::infinity();
    for (const auto& p : s.particles) rMin = std::min(rMin, p.radius);
    for (const auto& b : s.blocks) rMin = std::min(rMin, b.radius);
    for (const auto& e : s.emitters) rMin = std::min(rMin, e.params.size - e.params.sizeJitter);
    if (std::isfinite(rMin) && rMin > 0) flag("the smallest particle radius", rMin);
  }
  for (std::size_t k = 0; k < s.colliders.size(); ++k)
    if (s.colliders[k].type == "sphere")
      flag("half the radius of [[collider]] " + std::to_string(k), s.colliders[k].radius / 2);
}

// ---- run size -----------------------------------------------------------------------------

// Seconds per particle and step by integrator, calibrated on the shipped scenes
// (docs/notes-app.md#check-warnings): an order of magnitude, not a promise.
double secondsPerParticleStep(const std::string& integ) {
  if (integ == "implicit-euler") return 8e-6;  // CG solves
  if (integ == "rk4") return 3e-7;
  if (integ == "dopri5") return 5e-7;
  if (integ == "midpoint") return 1.6e-7;
  return 8e-8;
}
// Force evaluations per step (pairwise attraction costs per evaluation).
double evaluationsPerStep(const std::string& integ) {
  if (integ == "rk4") return 4;
  if (integ == "dopri5") return 6;
  if (integ == "midpoint" || integ == "verlet") return 2;
  return 1;
}
constexpr double kPairSeconds = 1.2e-8;         // [[force]] attraction, per pair and evaluation
constexpr double kContactSeconds = 1.4e-6;      // per particle and step with [collisions]
constexpr double kPixelSeconds = 5e-8;          // drawing and PNG, per pixel and frame
constexpr double kDrawnParticleSeconds = 2e-6;  // per particle and frame
constexpr double kPngBytesPerPixel = 0.15;      // a shipped scene's frame: 0.07 to 0.15
constexpr double kMp4BytesPerPixel = 0.02;      // H.264 at CRF 20, per pixel and frame

void runWarnings(const RunSize& r, const RunLimits& l, std::vector<CheckWarning>& out) {
  if (r.seconds > l.seconds)
    out.push_back({"run-time", fmt("the render would take about %.3g hours (threshold %.3g h): "
                                   "shorten duration, lower fps or size, or use --shard",
                                   r.seconds / 3600, l.seconds / 3600)});
  if (r.outputBytes > l.outputBytes)
    out.push_back({"output-size", "the render would write about " + formatBytes(r.outputBytes) +
                                      " (threshold " + formatBytes(l.outputBytes) +
                                      "): use --no-png, a smaller size, or fewer frames"});
  if (r.availableBytes > 0 && r.memoryBytes > l.memoryFraction * r.availableBytes)
    out.push_back(
        {"memory", "the render needs about " + formatBytes(r.memoryBytes) + ", " +
                       fmt("%.0f%%", 100 * r.memoryBytes / r.availableBytes) + " of the " +
                       formatBytes(r.availableBytes) + " available" +
                       (r.memoryBytes > r.availableBytes ? " (more than there is)" : "")});
}

}  // namespace

RunSize estimateRunSize(const SceneSpec& s) {
  RunSize r;
  r.frames = s.frameCount();
  const double frameStep = 1.0 / s.fps;
  const double stepsPerFrame = std::ceil(frameStep / s.dt - 1e-9);
  const double particles = static_cast<double>(s.maxParticleEstimate());
  const double pixels = static_cast<double>(s.render.width) * s.render.height;
  // Frame intervals simulated: the shown ones, the preroll's m frames before frame 0, and with
  // motion_blur = N the sub-frames of every shown interval (re-simulated up to (N-1)/N of it).
  const double shownIntervals = static_cast<double>(std::max<long long>(0, r.frames - 1));
  const int blur = std::max(1, s.render.motionBlur);
  const double intervals =
      shownIntervals + s.prerollFrames() + shownIntervals * static_cast<double>(blur - 1) / blur;
  for (const std::string& integ : integratorsOf(s)) {
    const double steps = stepsPerFrame * intervals;
    r.steps += steps;
    r.particleSteps += steps * particles;
    r.seconds += steps * particles *
                 (secondsPerParticleStep(integ) + (s.collisions.particles ? kContactSeconds : 0));
    for (const auto& f : s.forces)  // all pairs: n (n - 1) / 2 per evaluation
      if (f.type == "attraction")
        r.seconds +=
            steps * evaluationsPerStep(integ) * particles * (particles - 1) / 2 * kPairSeconds;
  }
  const double frames = static_cast<double>(r.frames);
  r.seconds += frames * blur * (pixels * kPixelSeconds + particles * kDrawnParticleSeconds);
  r.outputBytes = frames * pixels * (kPngBytesPerPixel + kMp4BytesPerPixel);
  return r;
}

std::vector<CheckWarning> checkWarnings(const SceneSpec& s, const RunSize& size,
                                        const RunLimits& limits) {
  std::vector<CheckWarning> out;
  if (s.fields.empty()) {  // a flow scene has no forces, colliders act the same
    stiffnessWarnings(s, out);
    speedWarnings(s, out);
  }
  colliderWarnings(s, out);
  boxMarginWarnings(s, out);
  runWarnings(size, limits, out);
  return out;
}

}  // namespace partsim
