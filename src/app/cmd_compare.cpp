// cmd_compare.cpp — `partsim compare`: one World per integrator, each simulated on the main
// thread one after another (so each tile's measured cost is its own), drawn by one Renderer
// at tile size with the scene's camera, composed into a grid with a label per tile, and
// written as PNG frames + MP4 (+ compare.csv) through the same staging folder and sinks as
// `render`. Alongside runs a reference (rk4 at the tiles' step / 16 by default;
// implicit-euler for a scene that uses it); a tile's error is the RMS distance of its free
// particles to the reference's, matched by id.
//
// Stages: plan (every input checked, before any output exists) -> open the staging folder
// -> build worlds, reference, renderer and sinks -> frame loop (app/frame_loop.h: simulate
// and measure -> draw the tiles and compose the grid -> CSV rows, PNG, MP4) -> finish ->
// summary.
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
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "app/compare.h"
#include "app/frame_loop.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "app/run_outputs.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/compare_tiles.h"
#include "io/png_sink.h"
#include "io/staging_dir.h"
#include "io/video_sink.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "scene/world_builder.h"
#include "sim/position_error.h"
#include "solvers/integrator.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

// The default lanes: every fixed-step method of the registry (an adaptive one chooses its own
// steps, so its lane would not show what a step size costs).
const std::vector<std::string>& defaultIntegrators() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const std::string& n : integratorNames())
      if (!makeIntegrator(n)->adaptive()) out.push_back(n);
    return out;
  }();
  return names;
}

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

// |E - E0 - W_nc| / |E0| (World::EnergyBalance; no balance tracked: W_nc = 0).
double energyBalance(const World& w, double e0) {
  const World::EnergyBalance* b = w.energyBalance();
  return std::abs(w.energy() - e0 - (b ? b->work() : 0.0)) / std::abs(e0);
}

std::string stepText(double h) {
  return h >= 0.1 ? format("%.4g s", h) : format("%.4g ms", 1e3 * h);
}

// One tile: a World of its own and what its label and the summary say.
struct Tile {
  std::string name;
  std::unique_ptr<World> world;
  double e0 = 0.0;
  bool balanceMeaningful = false;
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
  double balance = 0.0;   // |E - E0 - W_nc| / |E0| (World::EnergyBalance)
  double horizon = -1.0;  // first frame time with RMS error > --horizon-error (-1: not yet)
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
  t.label.balance = t.balanceMeaningful ? "balance " + format("%.2e", t.balance) : "balance n/a";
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
  if (t.balanceMeaningful) {
    std::snprintf(buf, sizeof buf, "%.17g", t.balance);
    csv << buf;
  }
  csv << "\n";
}

// Advances one world to `target` and runs the guard; a partsim error stops it.
// Returns false (and fills kind/message) when it did not get there in a good state.
bool advanceGuarded(World& w, double target, double& seconds, std::string& kind,
                    std::string& message) {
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

// ---- plan: the scene, the integrators, the grid ----------------------------------------------

// Everything decided from the options and the scene, all checked before any output exists.
struct ComparePlan {
  SceneSpec spec;         // the base scene at the video's size, without [compare] lanes
  bool hadLanes = false;  // the scene had [compare] lanes (their integrators are the tiles)
  std::vector<std::string> names;    // one tile per integrator
  std::vector<SceneSpec> tileSpecs;  // spec with the tile's integrator, at tile size
  TileGrid grid;
  std::string refName;  // the reference's integrator
  SceneSpec refSpec;    // its scene (dt set when the worlds are built)
  double h = 0.0;       // the tiles' step: what World::advanceTo takes for spec.dt
  int frames = 0;
  std::string outDir, videoName;
};

// validateOverrides(s), its "--integrator:" messages renamed to `flag` (the flag that set it).
void validateAs(const SceneSpec& s, const std::string& flag) {
  try {
    validateOverrides(s);
  } catch (const InputError& e) {
    std::string m = e.what();
    if (m.rfind("--integrator:", 0) == 0) m = flag + ":" + m.substr(13);
    throw InputError(m);
  }
}

// The scene at the video's size (--size is the whole video, not a tile); `sceneAspect` is the
// scene's own width/height, which its camera was framed for.
SceneSpec loadCompareScene(const CompareOptions& o, double& sceneAspect) {
  Overrides noSize = o.overrides;
  noSize.width.reset();
  noSize.height.reset();
  SceneSpec spec = loadScene(o.scene, noSize);
  sceneAspect = static_cast<double>(spec.render.width) / spec.render.height;
  if (o.overrides.width) spec.render.width = *o.overrides.width;
  if (o.overrides.height) spec.render.height = *o.overrides.height;
  validateOverrides(spec);
  return spec;
}

std::vector<std::string> tileIntegrators(const CompareOptions& o, const SceneSpec& spec) {
  if (!o.integrators.empty()) return parseIntegrators(o.integrators);
  if (!spec.compareIntegrators.empty()) return spec.compareIntegrators;
  // Velocity-field scenes are first order: only the generic methods apply. Lagrange
  // constraints leave out the methods that cannot keep them (implicit-euler).
  if (!spec.fields.empty()) return firstOrderIntegratorNames();
  std::vector<std::string> names;
  for (const std::string& n : defaultIntegrators())
    if (constraintIntegratorProblem(spec, n).empty()) names.push_back(n);
  return names;
}

TileGrid layoutGrid(const SceneSpec& spec, std::size_t tiles, double sceneAspect) {
  const int width = spec.render.width, height = spec.render.height;
  const TileGrid grid = layoutTiles(width, height, static_cast<int>(tiles), sceneAspect);
  if (grid.tileW < 16 || grid.tileH < 16)
    throw InputError("--size: " + std::to_string(width) + "x" + std::to_string(height) +
                     " is too small for " + std::to_string(tiles) +
                     " tiles (each needs at least 16x16 pixels)");
  return grid;
}

void planTiles(ComparePlan& p) {
  for (const auto& name : p.names) {
    SceneSpec s = p.spec;
    s.integrator = name;
    s.render.width = p.grid.tileW;
    s.render.height = p.grid.tileH;
    validateAs(s, "--integrators");
    p.tileSpecs.push_back(std::move(s));
  }
}

void planReference(const CompareOptions& o, ComparePlan& p) {
  if (o.referenceSubsteps < 0) throw InputError("--reference-substeps: expected 0 or more");
  if (!(o.horizonError > 0) || !std::isfinite(o.horizonError))
    throw InputError("--horizon-error: expected a length > 0 (m)");
  // Explicit references blow up on the stiff springs an implicit-euler scene was made for.
  p.refName = !o.reference.empty()
                  ? o.reference
                  : (p.spec.integrator == "implicit-euler" ? "implicit-euler" : "rk4");
  p.refSpec = p.spec;
  p.refSpec.integrator = p.refName;
  if (o.referenceSubsteps > 0) validateAs(p.refSpec, "--reference");
}

// Each tile and the reference is a world of the whole scene: together they count against the
// particle limit (SceneLimits::kMaxParticles).
void checkCompareParticles(const ComparePlan& p, const CompareOptions& o) {
  const auto worlds = static_cast<long long>(p.names.size()) + (o.referenceSubsteps > 0 ? 1 : 0);
  const long long each = p.spec.maxParticleEstimate();
  if (each * worlds > SceneLimits::kMaxParticles)
    throw InputError("--integrators: " + std::to_string(worlds) +
                     " worlds (the tiles and the reference) of up to " + std::to_string(each) +
                     " particles each hold " + std::to_string(each * worlds) +
                     ", more than the limit of " + std::to_string(SceneLimits::kMaxParticles));
}

ComparePlan planCompare(const CompareOptions& o) {
  ComparePlan p;
  double sceneAspect = 1.0;
  p.spec = loadCompareScene(o, sceneAspect);
  p.hadLanes = !p.spec.compareIntegrators.empty();
  p.names = tileIntegrators(o, p.spec);
  p.spec.compareIntegrators.clear();  // tiles, not lanes: every tile shows the base scene
  p.grid = layoutGrid(p.spec, p.names.size(), sceneAspect);
  planTiles(p);
  planReference(o, p);
  checkCompareParticles(p, o);
  p.outDir =
      o.outDir.empty() ? (fs::path("output") / (p.spec.name + "-compare")).string() : o.outDir;
  p.videoName = p.spec.name + "-compare.mp4";
  const double interval = 1.0 / p.spec.fps;
  p.h = interval / std::ceil(interval / p.spec.dt - 1e-9);
  p.frames = p.spec.frameCount();
  return p;
}

// ---- the run: the frame loop's stages --------------------------------------------------------

struct CompareTimes {
  double build = 0, render = 0, readback = 0, compose = 0, wait = 0;
};

class CompareRun final : public FrameStages {
 public:
  CompareRun(const ComparePlan& plan, const CompareOptions& o);
  void advance(int k) override;  // every live tile, then the reference; errors, balance, labels
  void draw(int k) override;     // each live tile through the one renderer; the grid composed
  void write(int k) override;    // CSV rows, the composite to the MP4 and PNG sinks
  void finish();                 // drain the sinks, write compare.csv, publish the folder
  void printSummary(double wall) const;
  Progress& progress() { return *progress_; }

 private:
  void buildTiles();
  void buildReference();
  void advanceTile(Tile& t, int k, double target);
  void stopTile(Tile& t, int k, double target, const std::string& kind, const std::string& msg);
  void advanceReference(double target);
  void measure(double time);
  void renderTiles(int k);
  void compose();
  void printTileRow(const Tile& t) const;
  void printRankings() const;  // by horizon and by final error, and whether they differ
  void printReferenceLines() const;
  void printTimes() const;

  const ComparePlan& plan_;
  const CompareOptions& o_;
  StagingDir staging_;  // first: an unwritable folder fails before any world is built
  std::vector<Tile> tiles_;
  Reference ref_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<PngSink> png_;
  std::unique_ptr<VideoSink> video_;
  CompareTimes times_;
  std::ostringstream csv_;
  std::vector<std::string> legend_;
  Frame frame_;
  Image composite_;
  std::optional<Progress> progress_;
};

CompareRun::CompareRun(const ComparePlan& plan, const CompareOptions& o)
    : plan_(plan), o_(o), staging_(plan.outDir) {
  Stopwatch sw;
  buildTiles();
  buildReference();
  renderer_ = std::make_unique<Renderer>(plan.tileSpecs.front().render, plan.spec.camera);
  if (o.png) png_ = openPngSink(staging_.path());
  const int width = plan.spec.render.width, height = plan.spec.render.height;
  video_ = openVideoSink(staging_.path() + "/" + plan.videoName, width, height, plan.spec);
  times_.build = sw.seconds();

  csv_ << "frame,t,integrator,status,steps,sim_seconds,ms_per_frame,error_rms,error_max,matched,"
          "balance\n";
  legend_ = {"err: RMS distance of the free particles",
             o.referenceSubsteps > 0 ? "  to " + plan.refName + " at dt/" +
                                           std::to_string(o.referenceSubsteps) + ", metres"
                                     : std::string("  (no reference run)"),
             "balance: |E - E0 - W_nc| / |E0|, W_nc: drag, wind, damping, contacts",
             "cost: simulation wall time per frame", "marker: as in partsim study's plots"};
  composite_ = Image(width, height);
  progress_.emplace(plan.frames, o.quiet);
}

void CompareRun::buildTiles() {
  tiles_.resize(plan_.names.size());
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    Tile& t = tiles_[i];
    t.name = plan_.names[i];
    t.world = buildWorld(plan_.tileSpecs[i], &interruptFlag());
    t.e0 = t.world->energy();
    t.balanceMeaningful = t.world->energyBalanceMeaningful() && std::abs(t.e0) > 0.0;
    if (t.balanceMeaningful) t.world->trackEnergyBalance();
    t.label.title = titleOf(t, plan_.spec, plan_.h);
    t.label.integrator = t.name;
  }
}

void CompareRun::buildReference() {
  if (o_.referenceSubsteps <= 0) return;
  SceneSpec refSpec = plan_.refSpec;
  refSpec.dt = plan_.h / o_.referenceSubsteps;
  ref_.world = buildWorld(refSpec, &interruptFlag());
  // The same resting-contact threshold as the tiles (it is derived from the step): the
  // reference differs from them in the integration only.
  ref_.world->restSpeed = tiles_.front().world->restSpeed;
  ref_.alive = true;
}

// ---- advance: simulate and measure ----

// Frame k's time as `render` computes it (SceneSpec::frameTime); frame 0 after a [scene]
// preroll of m frames is reached as render reaches it, through frames -m .. 0 one by one.
void CompareRun::advance(int k) {
  const int from = k == 0 ? -plan_.spec.prerollFrames() : k;
  for (int j = from; j <= k; ++j) {
    const double target = plan_.spec.frameTime(j);
    for (Tile& t : tiles_)
      if (!t.stopped) advanceTile(t, k, target);  // j = from = 0 or -m: the initial state's guard
    if (ref_.alive) advanceReference(target);
  }
  measure(plan_.spec.frameTime(k));
}

void CompareRun::advanceTile(Tile& t, int k, double target) {
  std::string kind, message;
  const bool ok = advanceGuarded(*t.world, target, t.simSeconds, kind, message);
  if (k > 0) ++t.framesAdvanced;
  if (!ok) stopTile(t, k, target, kind, message);
}

// The tile freezes on its last good frame, greyed; the run goes on.
void CompareRun::stopTile(Tile& t, int k, double target, const std::string& kind,
                          const std::string& msg) {
  t.stopped = true;
  t.stopKind = kind;
  t.stopMessage = msg;
  t.stopTime = target;
  t.stopStep = t.world->steps();
  t.lastGoodFrame = k - 1;
  if (!t.image.empty()) greyOut(t.image, {0, 0, t.image.width, t.image.height});
  updateLabel(t);  // the cost with the failed frame; error and balance as last measured
  progress_->finish();
  std::fprintf(stderr, "partsim: warning: compare: %s: %s (its tile stays on frame %d)\n",
               t.name.c_str(), msg.c_str(), std::max(0, k - 1));
}

// A failed reference leaves the errors n/a from this frame on.
void CompareRun::advanceReference(double target) {
  std::string kind, message;
  if (advanceGuarded(*ref_.world, target, ref_.seconds, kind, message)) return;
  ref_.alive = false;
  ref_.failure = "became " + std::string(kind == "UNSTABLE" ? "unstable" : "failed") +
                 " at t <= " + format("%.4g", target) +
                 " s: errors n/a from then on (try a larger --reference-substeps, or "
                 "--reference implicit-euler for stiff springs)";
  progress_->finish();
  std::fprintf(stderr,
               "partsim: warning: compare: the reference (%s at dt/%d): %s (errors n/a from "
               "here on)\n",
               plan_.refName.c_str(), o_.referenceSubsteps, message.c_str());
}

// Error against the reference, energy balance (frozen tiles keep their values).
void CompareRun::measure(double time) {
  for (Tile& t : tiles_) {
    if (t.stopped) {
      if (t.horizon < 0) t.horizon = t.stopTime;  // blown up: no prediction after this
      continue;
    }
    if (ref_.alive) {
      t.error = positionError(t.world->particles, ref_.world->particles);
      t.errorKnown = t.error.matched > 0;
      if (t.errorKnown && t.horizon < 0 && t.error.rms > o_.horizonError) t.horizon = time;
    } else {
      t.errorKnown = false;
    }
    if (t.balanceMeaningful) t.balance = energyBalance(*t.world, t.e0);
    updateLabel(t);
  }
}

// ---- draw: render the tiles, compose the grid ----

void CompareRun::draw(int k) {
  renderTiles(k);
  compose();
}

void CompareRun::renderTiles(int k) {
  Stopwatch sw;
  for (Tile& t : tiles_) {
    if (t.stopped) continue;
    sw.restart();
    t.world->fillFrame(frame_);
    frame_.index = k;
    if (plan_.spec.camera.moves()) renderer_->setCamera(cameraFor(plan_.spec.camera, frame_));
    renderer_->render(frame_);
    times_.render += sw.seconds();
    sw.restart();
    renderer_->readback(t.image);
    times_.readback += sw.seconds();
  }
}

void CompareRun::compose() {
  Stopwatch sw;
  const TileGrid& grid = plan_.grid;
  fillBackground(composite_);
  for (std::size_t i = 0; i < tiles_.size(); ++i) {
    const Tile& t = tiles_[i];
    const Rect at = grid.tile(static_cast<int>(i));
    if (!t.image.empty()) blitTile(composite_, t.image, at);
    drawTileLabel(composite_, at, t.label);
    if (t.stopped)
      drawBanner(composite_, at, t.stopKind + " at t = " + format("%.3g", t.stopTime) + " s");
  }
  if (grid.cells() > static_cast<int>(tiles_.size()))
    drawTextLines(composite_, grid.tile(static_cast<int>(tiles_.size())), legend_);
  times_.compose += sw.seconds();
}

// ---- write: CSV rows and the sinks ----

void CompareRun::write(int k) {
  Stopwatch sw;
  const double time = plan_.spec.frameTime(k);
  for (const Tile& t : tiles_) csvRow(csv_, k, time, t);
  times_.compose += sw.seconds();
  sw.restart();
  video_->push(composite_);
  if (png_) png_->push(k, composite_);
  times_.wait += sw.seconds();
}

void CompareRun::finish() {
  Stopwatch sw;
  if (png_) png_->finish();
  video_->finish();
  const std::string path = staging_.path() + "/compare.csv";
  std::ofstream out(path, std::ios::binary);
  out << csv_.str();
  if (!out.good()) throw RunError("writing " + path + " failed");
  out.close();
  times_.wait += sw.seconds();
  staging_.publish();
}

// ---- summary ----

void CompareRun::printTileRow(const Tile& t) const {
  const std::string step = t.world->integrator->adaptive() ? "adaptive" : format("%.4g s", plan_.h);
  const std::string err = t.errorKnown ? format("%.3e", t.error.rms) : std::string("n/a");
  const std::string balance = t.balanceMeaningful ? format("%.3e", t.balance) : std::string("n/a");
  std::string result = "stable";
  if (t.stopped)
    result = (t.stopKind == "UNSTABLE" ? "UNSTABLE by step " : "FAILED by step ") +
             std::to_string(t.stopStep) + " (t <= " + format("%.4g", t.stopTime) +
             " s), frozen on frame " + std::to_string(std::max(0, t.lastGoodFrame));
  const std::string horizon = t.horizon >= 0 ? format("%.4g", t.horizon)
                              : ref_.world   ? "> " + format("%.4g", plan_.spec.duration)
                                             : std::string("n/a");
  std::printf("  %-17s %-11s %9lld %9.3f %10.4f %12s %12s %11s  %s\n", t.name.c_str(), step.c_str(),
              t.world->steps(), t.simSeconds,
              t.framesAdvanced > 0 ? 1e3 * t.simSeconds / t.framesAdvanced : 0.0, err.c_str(),
              balance.c_str(), horizon.c_str(), result.c_str());
}

// The tiles' names ordered by `better` (a stable sort: ties keep the --integrators order).
template <class Better>
std::vector<std::string> ranking(const std::vector<Tile>& tiles, Better better) {
  std::vector<const Tile*> order;
  for (const Tile& t : tiles) order.push_back(&t);
  std::stable_sort(order.begin(), order.end(),
                   [&](const Tile* a, const Tile* b) { return better(*a, *b); });
  std::vector<std::string> names;
  for (const Tile* t : order) names.push_back(t->name);
  return names;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

void CompareRun::printRankings() const {
  if (!ref_.world || tiles_.size() < 2) return;
  const auto horizonOf = [](const Tile& t) {  // never passed: longest
    return t.horizon >= 0 ? t.horizon : std::numeric_limits<double>::infinity();
  };
  const auto errorOf = [](const Tile& t) {  // unknown or blown up: worst
    return t.errorKnown && !t.stopped ? t.error.rms : std::numeric_limits<double>::infinity();
  };
  const auto byHorizon =
      ranking(tiles_, [&](const Tile& a, const Tile& b) { return horizonOf(a) > horizonOf(b); });
  const auto byError =
      ranking(tiles_, [&](const Tile& a, const Tile& b) { return errorOf(a) < errorOf(b); });
  std::printf("  ranking    by horizon: %s; by final err: %s%s\n", joined(byHorizon).c_str(),
              joined(byError).c_str(),
              byHorizon == byError ? ""
                                   : " (they differ: past the horizon the final error ranks "
                                     "chance, not accuracy)");
}

void CompareRun::printReferenceLines() const {
  if (ref_.world)
    std::printf("  reference  %s at %.4g s (dt/%d): %lld steps, %.3f s%s\n", plan_.refName.c_str(),
                plan_.h / o_.referenceSubsteps, o_.referenceSubsteps, ref_.world->steps(),
                ref_.seconds, ref_.alive ? "" : ("; " + ref_.failure).c_str());
  else
    std::printf("  reference  none (--reference-substeps 0): errors n/a\n");
  std::printf(
      "  err = RMS over the free particles (matched by id) of the distance to the "
      "reference at the same frame; balance = |E - E0 - W_nc| / |E0|, W_nc the work of drag, "
      "wind, vortex, damping, contacts and collisions (n/a with emitters, velocity fields or "
      "E0 = 0)\n");
  if (ref_.world)
    std::printf(
        "  horizon = the first frame time at which err passes %g m (--horizon-error): how "
        "long the tile's answer can be trusted in a chaotic scene\n",
        o_.horizonError);
  const bool anyStopped =
      std::any_of(tiles_.begin(), tiles_.end(), [](const Tile& t) { return t.stopped; });
  if (anyStopped) {
    std::printf("  unstable:");
    for (const Tile& t : tiles_)
      if (t.stopped) std::printf(" %s (t <= %.4g s)", t.name.c_str(), t.stopTime);
    std::printf("\n");
  }
}

void CompareRun::printTimes() const {
  std::printf("  %-10s %8.3f s\n", "build", times_.build);
  std::printf("  %-10s %8.3f s   %s\n", "render", times_.render, renderer_->description().c_str());
  std::printf("  %-10s %8.3f s\n", "read-back", times_.readback);
  std::printf("  %-10s %8.3f s   grid, labels, CSV\n", "compose", times_.compose);
  printSinkLines(stdout, png_.get(), video_.get(), times_.wait);
}

void CompareRun::printSummary(double wall) const {
  const SceneSpec& spec = plan_.spec;
  const TileGrid& grid = plan_.grid;
  std::printf(
      "partsim compare: %s, %zu integrators, %d frames at %dx%d (%dx%d tiles of %dx%d) "
      "in %.2f s\n",
      spec.name.c_str(), tiles_.size(), plan_.frames, spec.render.width, spec.render.height,
      grid.cols, grid.rows, grid.tileW, grid.tileH, wall);
  if (plan_.hadLanes)
    std::printf("  the scene's [compare] lanes are not drawn: each tile shows the base scene\n");
  std::printf("  %-17s %-11s %9s %9s %10s %12s %12s %11s  %s\n", "integrator", "step", "steps",
              "sim s", "ms/frame", "err rms (m)", "balance", "horizon (s)", "result");
  for (const Tile& t : tiles_) printTileRow(t);
  printReferenceLines();
  printRankings();
  printTimes();
  std::printf("  wrote      %s/%s %s compare.csv\n", plan_.outDir.c_str(),
              png_ ? (" (" + std::to_string(plan_.frames) + " PNG frames)").c_str() : "",
              plan_.videoName.c_str());
  std::fflush(stdout);
}

}  // namespace

int cmdCompare(const CompareOptions& o) {
  Stopwatch wall;
  installInterruptHandlers();
  const ComparePlan plan = planCompare(o);
  CompareRun run(plan, o);
  const int rc = runFrameLoop({.first = 0, .last = plan.frames - 1, .total = plan.frames},
                              run.progress(), run);
  if (rc != kExitOk) return rc;
  run.finish();
  run.progress().finish();
  run.printSummary(wall.seconds());
  return kExitOk;
}

}  // namespace partsim
