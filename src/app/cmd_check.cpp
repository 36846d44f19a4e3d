// cmd_check.cpp — `partsim check SCENE`: validate, then print what would be simulated, the
// run's size and the warnings of check_warnings.h (a valid scene exits 0 with warnings too).
#include <cmath>
#include <cstdio>

#include "app/check_warnings.h"
#include "app/commands.h"
#include "app/memory_estimate.h"
#include "scene/world_builder.h"

namespace partsim {

namespace {

// "40 s", "12 min", "3.2 h" (the time estimate is an order of magnitude).
std::string formatDuration(double seconds) {
  char buf[32];
  if (seconds < 90)
    std::snprintf(buf, sizeof buf, "%.2g s", seconds);
  else if (seconds < 5400)
    std::snprintf(buf, sizeof buf, "%.2g min", seconds / 60);
  else
    std::snprintf(buf, sizeof buf, "%.2g h", seconds / 3600);
  return buf;
}

}  // namespace

int cmdCheck(const std::string& scenePath, const Overrides& o, bool force) {
  const SceneSpec s = loadScene(scenePath, o);
  // What `render` of this scene would need (PNG frames and the MP4): refused as render would.
  const MemoryEstimate memory = estimateMemory(s, {.render = true, .png = true, .video = true});
  checkMemory(s, memory, force);
  const double frameStep = 1.0 / s.fps;
  const double steps = std::ceil(frameStep / s.dt - 1e-9);
  std::printf("%s: valid scene \"%s\"\n", scenePath.c_str(), s.name.c_str());
  std::printf("  time       %g s at %d fps = %d frames", s.duration, s.fps, s.frameCount());
  if (s.prerollFrames() > 0)
    std::printf(", after a preroll of %d frames (frame 0 at t = %g s)", s.prerollFrames(),
                s.frameTime(0));
  std::printf("\n");
  std::printf("  solver     %s, dt %g s (%g steps of %.6g s per frame)\n", s.integrator.c_str(),
              s.dt, steps, frameStep / steps);
  if (s.integrator == "implicit-euler")
    std::printf(
        "  cg         to %g relative residual (at most %d iterations), %s preconditioner%s\n",
        s.cgTolerance, s.cgMaxIterations, s.cgPreconditioner.c_str(),
        s.cgWarmStart ? ", warm start" : "");
  std::printf("  particles  %zu explicit", s.particles.size());
  long long blocks = 0;
  for (const auto& b : s.blocks) blocks += b.count;
  if (!s.blocks.empty()) std::printf(", %lld in %zu [[particles]] blocks", blocks, s.blocks.size());
  if (!s.emitters.empty()) std::printf(", %zu emitters", s.emitters.size());
  std::printf(" (at most ~%lld at once)\n", s.maxParticleEstimate());
  std::printf("  forces    ");
  for (const auto& f : s.forces) std::printf(" %s", f.type.c_str());
  if (!s.springs.empty()) std::printf(" springs x%zu", s.springs.size());
  if (s.forces.empty() && s.springs.empty()) std::printf(" none");
  if (!s.fields.empty()) {  // a flow scene: velocity fields instead of forces
    std::printf("\n  fields    ");
    for (const auto& g : s.fields) std::printf(" %s", g.type.c_str());
    std::printf(" (first order: dx/dt = g(x, t))");
  }
  for (const auto& c : s.cloths) {
    const ClothParams& p = c.params;
    std::printf("\n  cloth      %dx%d particles, %.3g kg, %zu pinned", p.nu, p.nv, p.mass,
                p.pins.size());
    if (!p.selfCollision) continue;
    // A particle crossing the middle of a grid cell passes its corners at half the cell's
    // diagonal: a thinner cloth can slip through itself there (docs/scene-format.md).
    const double su = std::hypot(p.u[0], p.u[1], p.u[2]) / (p.nu - 1);
    const double sv = std::hypot(p.v[0], p.v[1], p.v[2]) / (p.nv - 1);
    const double halfDiagonal = 0.5 * std::hypot(su, sv);
    std::printf(", self-collision at %.3g m", p.thickness);
    if (p.thickness <= halfDiagonal)
      std::printf(
          " (warning: not above half a grid cell's diagonal, %.3g m: layers can slip "
          "through between particles)",
          halfDiagonal);
  }
  std::printf("\n  colliders ");
  for (const auto& c : s.colliders) std::printf(" %s", c.type.c_str());
  if (s.colliders.empty()) std::printf(" none");
  std::printf("\n  render     %dx%d, %dx MSAA, ground %s; video H.264 %s CRF %d\n", s.render.width,
              s.render.height, s.render.msaa, s.render.ground ? "on" : "off",
              s.video.preset.c_str(), s.video.crf);
  std::string limit;
  const double available = availableMemory(&limit);
  std::printf("  memory     %s to render; %s available (%s)\n", memory.describe().c_str(),
              formatBytes(available).c_str(), limit.c_str());
  RunSize size = estimateRunSize(s);
  size.memoryBytes = memory.total();
  size.availableBytes = available;
  std::printf(
      "  run        %lld frames, %.4g steps, %.3g particle-steps; writes about %s; "
      "takes about %s\n",
      size.frames, size.steps, size.particleSteps, formatBytes(size.outputBytes).c_str(),
      formatDuration(size.seconds).c_str());
  const std::vector<CheckWarning> warnings = checkWarnings(s, size);
  for (const CheckWarning& w : warnings)
    std::printf("  warning    %s: %s\n", w.kind.c_str(), w.message.c_str());
  if (warnings.empty()) std::printf("  warnings   none\n");
  return 0;
}

}  // namespace partsim
