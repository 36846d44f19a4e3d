// cmd_compare.cpp — `partsim compare`: one World per integrator, each simulated on the main
// thread one after another (so each tile's measured cost is its own), drawn by one Renderer
// at tile size with the scene's camera, composed into a grid with a label per tile, and
// written as PNG frames + MP4 (+ compare.csv) through the same staging folder and sinks as
// `render`. Alongside runs a reference (rk4 at the tiles' step / 16 by default;
// implicit-euler for a scene that uses it); a tile's
// error is the RMS distance of its free particles to the reference's, matched by id.
//
// Choices (README "compare"): [compare] lanes of a scene are not drawn — their integrators
// are the default tile list and the tiles show the base scene; a tile whose simulation
// throws (UnstableError, or a RunError such as a dopri5 step underflow) freezes on its last
// good frame, greyed, with a banner, and the run goes on and exits 0.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "app/compare.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/compare_tiles.h"
#include "io/png_sink.h"
#include "io/staging_dir.h"
#include "io/video_sink.h"
#include "render/renderer.h"
#include "scene/world_builder.h"
#include "sim/position_error.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kDefaultIntegrators = {
    "euler", "midpoint", "rk4", "symplectic-euler", "verlet", "implicit-euler"};
// Velocity-field scenes are first order: only the generic methods apply.
const std::vector<std::string> kDefaultFlowIntegrators = {"euler", "midpoint", "rk4", "dopri5"};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string validList() {
  std::string list;
  for (const auto& n : integratorNames()) list += (list.empty() ? "" : ", ") + n;
  return list;
}

// "--integrators a,b,c" -> names, each known and listed once (InputError naming the flag).
std::vector<std::string> parseIntegrators(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::string name = trim(item);
    if (name.empty())
      throw InputError("--integrators: empty name in \"" + text +
                       "\" (expected a comma-separated list of: " + validList() + ")");
    const auto& known = integratorNames();
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw InputError("--integrators: unknown integrator \"" + name + "\" (valid: " + validList() +
                       ")");
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw InputError("--integrators: \"" + name + "\" is listed twice");
    names.push_back(name);
  }
  if (names.empty())
    throw InputError("--integrators: expected a comma-separated list of: " + validList());
  return names;
}

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string stepText(double h) {
  return h >= 0.1 ? format("%.4g s", h) : format("%.4g ms", 1e3 * h);
}

// One tile: a World of its own and what its label and the summary say.
struct Tile {
  std::string name;
  std::unique_ptr<World> world;
  double e0 = 0.0;
  bool driftMeaningful = false;
  double simSeconds = 0.0;
  int framesAdvanced = 0;
  bool stopped = false;  // unstable or failed: frozen on its last good frame
  std::string stopKind;  // "UNSTABLE" or "FAILED"
  std::string stopMessage;
  double stopTime = 0.0;  // the output-frame time whose check (or advance) failed
  long long stopStep = 0;
  int lastGoodFrame = 0;
  Image image;  // the last rendered (good) frame; greyed once stopped
  PositionError error;
  bool errorKnown = false;
  double drift = 0.0;
  TileLabel label;
};

struct Reference {
  std::unique_ptr<World> world;
  bool alive = false;
  double seconds = 0.0;
  std::string failure;
};

std::string titleOf(const Tile& t, const SceneSpec& spec, double h) {
  if (t.world->integrator->adaptive()) return t.name + "  tol " + format("%.2g", spec.tolerance);
  return t.name + "  dt " + stepText(h);
}

void updateLabel(Tile& t) {
  t.label.cost = t.framesAdvanced > 0
                     ? "cost " + format("%.3g", 1e3 * t.simSeconds / t.framesAdvanced) + " ms/frame"
                     : std::string("cost - ms/frame");
  t.label.error = t.errorKnown ? "err " + format("%.2e", t.error.rms) + " m rms" : "err n/a";
  t.label.drift = t.driftMeaningful ? "drift " + format("%.2e", t.drift) : "drift n/a";
}

void csvRow(std::ostringstream& csv, int k, double time, const Tile& t) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%d,%.17g,%s,%s,%lld,%.6f,%.6f,", k, time, t.name.c_str(),
                t.stopped ? (t.stopKind == "UNSTABLE" ? "unstable" : "failed") : "ok",
                t.world->steps(), t.simSeconds,
                t.framesAdvanced > 0 ? 1e3 * t.simSeconds / t.framesAdvanced : 0.0);
  csv << buf;
  if (t.errorKnown) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%zu,", t.error.rms, t.error.max, t.error.matched);
    csv << buf;
  } else {
    csv << ",,0,";
  }
  if (t.driftMeaningful) {
    std::snprintf(buf, sizeof buf, "%.17g", t.drift);
    csv << buf;
  }
  csv << "\n";
}

// Advances one world to `target` and runs the guard; a partsim error stops it.
// Returns false (and fills kind/message) when it did not get there in a good state.
bool advance(World& w, double target, double& seconds, std::string& kind, std::string& message) {
  Stopwatch sw;
  try {
    w.advanceTo(target);
    w.checkStable();
  } catch (const UnstableError& e) {
    seconds += sw.seconds();
    kind = "UNSTABLE", message = e.what();
    return false;
  } catch (const RunError& e) {
    seconds += sw.seconds();
    kind = "FAILED", message = e.what();
    return false;
  }
  seconds += sw.seconds();
  return true;
}

}  // namespace

int cmdCompare(const CompareOptions& o) {
  Stopwatch wall;
  installInterruptHandlers();

  // --- the scene, the integrators, the grid: all input checked before any output exists ---
  Overrides noSize = o.overrides;
  noSize.width.reset();
  noSize.height.reset();
  SceneSpec spec = loadScene(o.scene, noSize);
  const double sceneAspect = static_cast<double>(spec.render.width) / spec.render.height;
  if (o.overrides.width) spec.render.width = *o.overrides.width;
  if (o.overrides.height) spec.render.height = *o.overrides.height;
  validateOverrides(spec);
  const bool hadLanes = !spec.compareIntegrators.empty();
  std::vector<std::string> names;
  if (!o.integrators.empty())
    names = parseIntegrators(o.integrators);
  else if (hadLanes)
    names = spec.compareIntegrators;
  else
    names = spec.fields.empty() ? kDefaultIntegrators : kDefaultFlowIntegrators;
  spec.compareIntegrators.clear();  // tiles, not lanes: every tile shows the base scene

  const int width = spec.render.width, height = spec.render.height;
  const TileGrid grid = layoutTiles(width, height, static_cast<int>(names.size()), sceneAspect);
  if (grid.tileW < 16 || grid.tileH < 16)
    throw InputError("--size: " + std::to_string(width) + "x" + std::to_string(height) +
                     " is too small for " + std::to_string(names.size()) +
                     " tiles (each needs at least 16x16 pixels)");
  std::vector<SceneSpec> tileSpecs;
  for (const auto& name : names) {
    SceneSpec s = spec;
    s.integrator = name;
    s.render.width = grid.tileW;
    s.render.height = grid.tileH;
    try {
      validateOverrides(s);
    } catch (const InputError& e) {
      std::string m = e.what();
      if (m.rfind("--integrator:", 0) == 0) m = "--integrators:" + m.substr(13);
      throw InputError(m);
    }
    tileSpecs.push_back(std::move(s));
  }
  if (o.referenceSubsteps < 0) throw InputError("--reference-substeps: expected 0 or more");
  // Explicit references blow up on the stiff springs an implicit-euler scene was made for.
  const std::string refName =
      !o.reference.empty() ? o.reference
                           : (spec.integrator == "implicit-euler" ? "implicit-euler" : "rk4");
  SceneSpec refSpec = spec;
  refSpec.integrator = refName;
  if (o.referenceSubsteps > 0) {
    try {
      validateOverrides(refSpec);
    } catch (const InputError& e) {
      std::string m = e.what();
      if (m.rfind("--integrator:", 0) == 0) m = "--reference:" + m.substr(13);
      throw InputError(m);
    }
  }

  const std::string outDir =
      o.outDir.empty() ? (fs::path("output") / (spec.name + "-compare")).string() : o.outDir;
  const std::string videoName = spec.name + "-compare.mp4";
  StagingDir staging(outDir);

  // --- worlds, reference, renderer, sinks ---
  Stopwatch sw;
  const double interval = 1.0 / spec.fps;
  const double h = interval / std::ceil(interval / spec.dt - 1e-9);  // what World::advanceTo takes
  std::vector<Tile> tiles(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    Tile& t = tiles[i];
    t.name = names[i];
    t.world = buildWorld(tileSpecs[i]);
    t.e0 = t.world->energy();
    t.driftMeaningful = t.world->emitters.empty() && std::abs(t.e0) > 0.0;
    t.label.title = titleOf(t, spec, h);
  }
  Reference ref;
  if (o.referenceSubsteps > 0) {
    refSpec.dt = h / o.referenceSubsteps;
    ref.world = buildWorld(refSpec);
    // The same resting-contact threshold as the tiles (it is derived from the step): the
    // reference differs from them in the integration only.
    ref.world->restSpeed = tiles.front().world->restSpeed;
    ref.alive = true;
  }
  Renderer renderer(tileSpecs.front().render, spec.camera);
  std::unique_ptr<PngSink> png;
  if (o.png) {
    const int workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    png = std::make_unique<PngSink>(staging.path(), workers, 2 * workers);
  }
  VideoSink video(staging.path() + "/" + videoName, width, height, spec.fps,
                  VideoOptions{spec.video.crf, spec.video.preset});
  const double buildSeconds = sw.seconds();

  std::ostringstream csv;
  csv << "frame,t,integrator,status,steps,sim_seconds,ms_per_frame,error_rms,error_max,matched,"
         "drift\n";
  const std::vector<std::string> legend = {
      "err: RMS distance of the free particles",
      o.referenceSubsteps > 0
          ? "  to " + refName + " at dt/" + std::to_string(o.referenceSubsteps) + ", metres"
          : std::string("  (no reference run)"),
      "drift: |E - E0| / |E0|", "cost: simulation wall time per frame"};

  const int frames = spec.frameCount();
  Progress progress(frames, o.quiet);
  double renderSeconds = 0.0, readbackSeconds = 0.0, composeSeconds = 0.0, waitSeconds = 0.0;
  Frame frame;
  Image composite(width, height);
  for (int k = 0; k < frames; ++k) {
    if (interrupted()) {
      progress.finish();
      std::fprintf(stderr, "partsim: interrupted at frame %d/%d; partial output removed\n", k,
                   frames);
      return 128 + interruptSignal();
    }
    const double target = static_cast<double>(k) / spec.fps;  // as `render` computes it
    // Simulate: every live tile, then the reference (k = 0: the guard on the initial state).
    for (Tile& t : tiles) {
      if (t.stopped) continue;
      std::string kind, message;
      const bool ok = k == 0 ? advance(*t.world, 0.0, t.simSeconds, kind, message)
                             : advance(*t.world, target, t.simSeconds, kind, message);
      if (k > 0) ++t.framesAdvanced;
      if (!ok) {
        t.stopped = true;
        t.stopKind = kind;
        t.stopMessage = message;
        t.stopTime = target;
        t.stopStep = t.world->steps();
        t.lastGoodFrame = k - 1;
        if (!t.image.empty()) greyOut(t.image, {0, 0, t.image.width, t.image.height});
        updateLabel(t);  // the cost with the failed frame; error and drift as last measured
        progress.finish();
        std::fprintf(stderr, "partsim compare: %s: %s (its tile stays on frame %d)\n",
                     t.name.c_str(), message.c_str(), std::max(0, k - 1));
      }
    }
    if (ref.alive) {
      std::string kind, message;
      if (!advance(*ref.world, target, ref.seconds, kind, message)) {
        ref.alive = false;
        ref.failure = "became " + std::string(kind == "UNSTABLE" ? "unstable" : "failed") +
                      " at t <= " + format("%.4g", target) +
                      " s: errors n/a from then on (try a larger --reference-substeps, or "
                      "--reference implicit-euler for stiff springs)";
        progress.finish();
        std::fprintf(stderr,
                     "partsim compare: the reference (%s at dt/%d): %s (errors n/a from "
                     "here on)\n",
                     refName.c_str(), o.referenceSubsteps, message.c_str());
      }
    }
    // Measure: error against the reference, energy drift (frozen tiles keep their values).
    for (Tile& t : tiles) {
      if (t.stopped) continue;
      if (ref.alive) {
        t.error = positionError(t.world->particles, ref.world->particles);
        t.errorKnown = t.error.matched > 0;
      } else {
        t.errorKnown = false;
      }
      if (t.driftMeaningful) t.drift = std::abs(t.world->energy() - t.e0) / std::abs(t.e0);
      updateLabel(t);
    }
    // Draw: each live tile through the one renderer; compose the grid with the labels.
    for (Tile& t : tiles) {
      if (t.stopped) continue;
      sw.restart();
      t.world->fillFrame(frame);
      frame.index = k;
      renderer.render(frame);
      renderSeconds += sw.seconds();
      sw.restart();
      renderer.readback(t.image);
      readbackSeconds += sw.seconds();
    }
    sw.restart();
    fillBackground(composite);
    for (std::size_t i = 0; i < tiles.size(); ++i) {
      Tile& t = tiles[i];
      const Rect at = grid.tile(static_cast<int>(i));
      if (!t.image.empty()) blitTile(composite, t.image, at);
      drawTileLabel(composite, at, t.label);
      if (t.stopped)
        drawBanner(composite, at, t.stopKind + " at t = " + format("%.3g", t.stopTime) + " s");
    }
    if (grid.cells() > static_cast<int>(tiles.size()))
      drawTextLines(composite, grid.tile(static_cast<int>(tiles.size())), legend);
    for (const Tile& t : tiles) csvRow(csv, k, target, t);
    composeSeconds += sw.seconds();
    sw.restart();
    video.push(composite);
    if (png) png->push(k, composite);
    waitSeconds += sw.seconds();
    progress.update(k + 1);
  }

  sw.restart();
  if (png) png->finish();
  video.finish();
  {
    const std::string path = staging.path() + "/compare.csv";
    std::ofstream out(path, std::ios::binary);
    out << csv.str();
    if (!out.good()) throw RunError("writing " + path + " failed");
  }
  waitSeconds += sw.seconds();
  staging.publish();
  progress.finish();

  // --- summary ---
  std::printf(
      "partsim compare: %s, %zu integrators, %d frames at %dx%d (%dx%d tiles of %dx%d) "
      "in %.2f s\n",
      spec.name.c_str(), tiles.size(), frames, width, height, grid.cols, grid.rows, grid.tileW,
      grid.tileH, wall.seconds());
  if (hadLanes)
    std::printf("  the scene's [compare] lanes are not drawn: each tile shows the base scene\n");
  std::printf("  %-17s %-11s %9s %9s %10s %12s %12s  %s\n", "integrator", "step", "steps", "sim s",
              "ms/frame", "err rms (m)", "drift", "result");
  int stoppedCount = 0;
  for (const Tile& t : tiles) {
    const std::string step = t.world->integrator->adaptive() ? "adaptive" : format("%.4g s", h);
    const std::string err = t.errorKnown ? format("%.3e", t.error.rms) : std::string("n/a");
    const std::string drift = t.driftMeaningful ? format("%.3e", t.drift) : std::string("n/a");
    std::string result = "stable";
    if (t.stopped) {
      ++stoppedCount;
      result = (t.stopKind == "UNSTABLE" ? "UNSTABLE by step " : "FAILED by step ") +
               std::to_string(t.stopStep) + " (t <= " + format("%.4g", t.stopTime) +
               " s), frozen on frame " + std::to_string(std::max(0, t.lastGoodFrame));
    }
    std::printf("  %-17s %-11s %9lld %9.3f %10.4f %12s %12s  %s\n", t.name.c_str(), step.c_str(),
                t.world->steps(), t.simSeconds,
                t.framesAdvanced > 0 ? 1e3 * t.simSeconds / t.framesAdvanced : 0.0, err.c_str(),
                drift.c_str(), result.c_str());
  }
  if (ref.world)
    std::printf("  reference  %s at %.4g s (dt/%d): %lld steps, %.3f s%s\n", refName.c_str(),
                h / o.referenceSubsteps, o.referenceSubsteps, ref.world->steps(), ref.seconds,
                ref.alive ? "" : ("; " + ref.failure).c_str());
  else
    std::printf("  reference  none (--reference-substeps 0): errors n/a\n");
  std::printf(
      "  err = RMS over the free particles (matched by id) of the distance to the "
      "reference at the same frame; drift = |E - E0| / |E0| (n/a with emitters or E0 = 0)\n");
  if (stoppedCount > 0) {
    std::printf("  unstable:");
    for (const Tile& t : tiles)
      if (t.stopped) std::printf(" %s (t <= %.4g s)", t.name.c_str(), t.stopTime);
    std::printf("\n");
  }
  std::printf("  %-10s %8.3f s\n", "build", buildSeconds);
  std::printf("  %-10s %8.3f s   %s\n", "render", renderSeconds, renderer.description().c_str());
  std::printf("  %-10s %8.3f s\n", "read-back", readbackSeconds);
  std::printf("  %-10s %8.3f s   grid, labels, CSV\n", "compose", composeSeconds);
  if (png)
    std::printf("  %-10s %8.3f s   CPU time on worker threads, overlapped\n", "png",
                png->encodeSeconds());
  std::printf("  %-10s %8.3f s   libx264 %s CRF %d on its own thread, overlapped\n", "encode",
              video.encodeSeconds(), spec.video.preset.c_str(), spec.video.crf);
  std::printf("  %-10s %8.3f s   main thread blocked on full PNG/video queues\n", "wait",
              waitSeconds);
  std::printf("  wrote      %s/%s %s compare.csv\n", outDir.c_str(),
              png ? (" (" + std::to_string(frames) + " PNG frames)").c_str() : "",
              videoName.c_str());
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace partsim
