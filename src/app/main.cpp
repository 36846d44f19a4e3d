// main.cpp — the partsim command line (CLI11): render, simulate, check, diff, gallery, study,
// compare, assemble.
// Exit status (CONTRACT.md): 0 ok, 1 failed run or comparison, 2 bad input or usage,
// 3 unstable simulation.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "app/cache_commands.h"
#include "app/commands.h"
#include "app/compare.h"
#include "app/gl_option.h"
#include "app/pipeline.h"
#include "app/review_commands.h"
#include "app/study.h"
#include "app/threads.h"
#include "core/error.h"

using namespace partsim;

namespace {

struct CommonFlags {
  std::string scene, size, integrator;
  int fps = 0;
  double duration = 0, dt = 0;
  unsigned long long seed = 0;
  GLBackend gl = GLBackend::OSMesa;  // --gl (addGLOption)
  int threads = 0;                   // --threads; 0: not given
};

void addThreadsOption(CLI::App* cmd, CommonFlags& f) {
  cmd->add_option("--threads", f.threads,
                  "Simulation threads (default: $PARTSIM_THREADS, else min(2, cores)); the "
                  "result is bit-identical for every count")
      ->check(CLI::Range(1, 256));
}

void addSceneOverrides(CLI::App* cmd, CommonFlags& f, bool withRenderFlags) {
  cmd->add_option("scene", f.scene, "Scene file (TOML)")->required();
  if (withRenderFlags) {
    cmd->add_option("--size", f.size, "Frame size WxH, e.g. 1280x720 (overrides [render])");
    cmd->add_option("--fps", f.fps, "Frames per second (overrides [scene] fps)");
  }
  cmd->add_option("--duration", f.duration, "Simulated seconds (overrides [scene] duration)");
  cmd->add_option("--integrator", f.integrator,
                  "euler | midpoint | rk4 | symplectic-euler | verlet | implicit-euler | dopri5");
  cmd->add_option("--dt", f.dt, "Time step in seconds (overrides [solver] dt)");
  cmd->add_option("--seed", f.seed, "Random seed (overrides [scene] seed)");
}

Overrides toOverrides(CLI::App* cmd, const CommonFlags& f) {
  Overrides o;
  auto given = [&](const char* name) {
    try {
      return cmd->get_option(name)->count() > 0;
    } catch (const CLI::OptionNotFound&) {
      return false;
    }
  };
  if (given("--size")) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(f.size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X'))
      throw InputError("--size: expected WxH (e.g. 1280x720), got \"" + f.size + "\"");
    o.width = w;
    o.height = h;
  }
  if (given("--fps")) o.fps = f.fps;
  if (given("--duration")) o.duration = f.duration;
  if (given("--dt")) o.dt = f.dt;
  if (given("--integrator")) o.integrator = f.integrator;
  if (given("--seed")) o.seed = f.seed;
  if (given("--gl")) o.gl = f.gl;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"partsim — physically based particle animations, rendered headlessly"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "partsim 0.1.0");

  CommonFlags rf;
  RunOptions ro;
  bool noPng = false, noVideo = false;
  auto* render = app.add_subcommand("render", "Simulate and render frames (PNG) and a video (MP4)");
  addSceneOverrides(render, rf, true);
  render->add_option("-o,--output", ro.outDir, "Output folder (default: output/<scene name>)");
  render->add_flag("--no-png", noPng, "Do not write PNG frames");
  render->add_flag("--no-video", noVideo, "Do not write the MP4");
  render->add_option("--trace", ro.tracePath, "Also write the trace CSV");
  render->add_flag("-q,--quiet", ro.quiet, "No progress line on stderr");
  addGLOption(render, rf.gl);
  std::string frameRange;
  render->add_option("--from-cache", ro.fromCache,
                     "Draw the frames stored by `simulate --cache DIR` (no simulation)");
  render->add_option("--frames", frameRange,
                     "Only frames A to B, inclusive (A:B); no MP4; other frames in the output "
                     "folder stay (shards)");
  const char* substepHelp =
      "When the blow-up guard fires, retry the frame from its start at dt/2, dt/4, ... (up to "
      "dt/256); the summary lists the retried frames";
  render->add_flag("--substep-on-instability", ro.substepOnInstability, substepHelp);
  addThreadsOption(render, rf);

  CommonFlags sf;
  RunOptions so;
  auto* simulate = app.add_subcommand("simulate", "Simulate without rendering (no GL context)");
  addSceneOverrides(simulate, sf, true);
  simulate->add_option("--trace", so.tracePath, "Write the trace CSV (t,id,x,y,z,vx,vy,vz)");
  simulate->add_option("--cache", so.cacheDir,
                       "Store every frame's state in this folder for `render --from-cache`");
  simulate->add_flag("-q,--quiet", so.quiet, "No progress line on stderr");
  simulate->add_flag("--substep-on-instability", so.substepOnInstability, substepHelp);
  addThreadsOption(simulate, sf);

  CommonFlags cf;
  auto* check = app.add_subcommand("check", "Validate a scene and print what it would simulate");
  addSceneOverrides(check, cf, true);

  DiffOptions dopt;
  std::string maxDiffering = "0";
  auto* diff = app.add_subcommand("diff", "Compare two PNG images");
  diff->add_option("a", dopt.a, "First image (or folder of frame_*.png)")->required();
  diff->add_option("b", dopt.b, "Second image (or folder of frame_*.png)")->required();
  diff->add_option("--diff", dopt.diffOut, "Write a picture of where they differ");
  DiffSheetOptions sheet;
  diff->add_option("--sheet", sheet.path,
                   "Two folders: write the contact sheet of the worst frames here (default: " +
                       std::string(kDefaultDiffSheet) + " in the current folder)");
  auto* sheetRows = diff->add_option("--sheet-rows", sheet.rows,
                                     "Two folders: worst frames on the sheet (0: no sheet)")
                        ->capture_default_str()
                        ->check(CLI::Range(0, 1000));
  diff->add_option("--threshold", dopt.threshold,
                   "Channel difference (0-255) above which a pixel counts as differing")
      ->capture_default_str()
      ->check(CLI::Range(0, 255));
  diff->add_option("--max-differing", maxDiffering,
                   "Differing pixels allowed: a count (e.g. 10) or a percentage (e.g. 0.5%)")
      ->capture_default_str();
  diff->add_option("--min-psnr", dopt.minPsnr, "Fail below this PSNR in dB (0: not checked)")
      ->capture_default_str();

  GalleryOptions gopt;
  CommonFlags gf;
  auto* gallery = app.add_subcommand(
      "gallery", "Render scenes into an HTML page with videos, contact sheets and run summaries");
  gallery->add_option("scenes", gopt.scenes, "Scene files (default: every scenes/*.toml)");
  gallery->add_option("-o,--output", gopt.outDir, "Output folder: <name>/ per scene and index.html")
      ->capture_default_str();
  gallery->add_option("--size", gf.size, "Frame size WxH for every scene (overrides [render])");
  gallery->add_option("--fps", gf.fps, "Frames per second for every scene");
  gallery->add_option("--duration", gf.duration, "Simulated seconds for every scene");
  gallery->add_flag("-q,--quiet", gopt.quiet, "No progress line on stderr");
  addGLOption(gallery, gf.gl);
  addThreadsOption(gallery, gf);

  StudyOptions stopt;
  auto* study = app.add_subcommand(
      "study",
      "Accuracy vs cost of every integrator on reference problems, or on SCENE.toml with a "
      "recommended [solver] (CSV, Markdown, plots)");
  study->add_option("scene", stopt.scene,
                    "Scene file (TOML) to study; without one, the reference problems");
  study->add_option("-o,--output", stopt.outDir,
                    "Output folder (default: output/study, or output/<name>-study for a scene)");
  study->add_flag("--quick", stopt.quick, "Fewer steps and shorter runs (for tests)");
  study->add_flag("-q,--quiet", stopt.quiet, "No progress on stderr");
  auto* stInt = study->add_option("--integrators", stopt.integrators,
                                  "Scene: comma list of integrators (default: all that apply)");
  auto* stDts = study->add_option("--dts", stopt.dts,
                                  "Scene: comma list of steps in s (default: its dt x 4 ... 1/8)");
  auto* stTol = study->add_option("--tolerance", stopt.tolerance,
                                  "Scene: RMS position error to meet, m (default 1e-3)");
  auto* stDur = study->add_option("--duration", stopt.duration,
                                  "Scene: simulated seconds (default: min(scene duration, 2 s))");

  CompareOptions copt;
  CommonFlags pf;
  auto* compare = app.add_subcommand(
      "compare", "One video with a tile per integrator: cost per frame, error and energy drift");
  compare->add_option("scene", copt.scene, "Scene file (TOML)")->required();
  compare->add_option("--integrators", copt.integrators,
                      "Comma-separated, e.g. euler,rk4,verlet,implicit-euler (default: euler, "
                      "midpoint, rk4, symplectic-euler, verlet, implicit-euler)");
  compare->add_option("--dt", pf.dt, "Time step in seconds for every tile (overrides [solver] dt)");
  compare->add_option("-o,--output", copt.outDir, "Output folder (default: output/<name>-compare)");
  compare->add_option("--size", pf.size, "Size WxH of the whole video (overrides [render])");
  compare->add_option("--fps", pf.fps, "Frames per second (overrides [scene] fps)");
  compare->add_option("--duration", pf.duration, "Simulated seconds (overrides [scene] duration)");
  compare->add_option("--reference", copt.reference,
                      "Integrator of the error reference (default: rk4; implicit-euler when the "
                      "scene's own integrator is implicit-euler)");
  compare
      ->add_option("--reference-substeps", copt.referenceSubsteps,
                   "Error reference: the tiles' step divided by this (0: no reference)")
      ->capture_default_str();
  compare->add_flag(
      "--no-png", [&](std::int64_t) { copt.png = false; }, "Do not write PNG frames");
  compare->add_flag("-q,--quiet", copt.quiet, "No progress line on stderr");
  addGLOption(compare, pf.gl);

  AssembleOptions aopt;
  auto* assemble = app.add_subcommand(
      "assemble", "Encode a folder of frame_*.png into the MP4 (as render does)");
  assemble->add_option("dir", aopt.dir, "Folder of frame_00000.png, frame_00001.png, ...")
      ->required();
  assemble->add_option("-o,--output", aopt.out,
                       "MP4 file (default: DIR/<scene or folder name>.mp4)");
  assemble->add_option("--scene", aopt.scene,
                       "Take fps, [video] settings, name and frame count from this scene");
  assemble->add_option("--fps", aopt.fps, "Frames per second (default: the scene's, else 30)")
      ->check(CLI::Range(1, 1000));
  assemble->add_option("--duration", aopt.duration,
                       "With --scene: the simulated seconds the frames cover (as given to render)");
  assemble->add_option("--crf", aopt.crf, "x264 CRF (default: the scene's, else 20)")
      ->check(CLI::Range(0, 51));
  assemble->add_option("--preset", aopt.preset,
                       "x264 preset (default: the scene's, else veryfast)");
  assemble->add_flag("-q,--quiet", aopt.quiet, "No progress line on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }

  try {
    if (*render) {
      configureSimThreads(rf.threads);
      ro.render = true;
      ro.png = !noPng;
      ro.video = !noVideo;
      ro.command = "render";
      if (!frameRange.empty()) {
        parseFrameRange(frameRange, ro);
        ro.video = false;  // a range is part of a video: `partsim assemble` makes the MP4
      }
      return runPipeline(loadScene(rf.scene, toOverrides(render, rf)), ro);
    }
    if (*simulate) {
      configureSimThreads(sf.threads);
      so.render = false;
      so.command = "simulate";
      return runPipeline(loadScene(sf.scene, toOverrides(simulate, sf)), so);
    }
    if (*check) return cmdCheck(cf.scene, toOverrides(check, cf));
    if (*diff) {
      std::string m = maxDiffering;
      if (!m.empty() && m.back() == '%') dopt.percent = true, m.pop_back();
      try {
        std::size_t used = 0;
        dopt.maxDiffering = std::stod(m, &used);
        if (used != m.size() || dopt.maxDiffering < 0) throw std::invalid_argument(m);
      } catch (const std::exception&) {
        throw InputError("--max-differing: expected a count or a percentage, got \"" +
                         maxDiffering + "\"");
      }
      sheet.rowsGiven = sheetRows->count() > 0;
      return cmdDiffPaths(dopt, sheet);
    }
    if (*gallery) {
      configureSimThreads(gf.threads);
      gopt.overrides = toOverrides(gallery, gf);
      return cmdGallery(gopt);
    }
    if (*study) {
      stopt.integratorsGiven = stInt->count() > 0;
      stopt.dtsGiven = stDts->count() > 0;
      stopt.toleranceGiven = stTol->count() > 0;
      stopt.durationGiven = stDur->count() > 0;
      return cmdStudy(stopt);
    }
    if (*compare) {
      copt.overrides = toOverrides(compare, pf);
      return cmdCompare(copt);
    }
    if (*assemble) return cmdAssemble(aopt);
  } catch (const Error& e) {
    std::fprintf(stderr, "partsim: error: %s\n", e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "partsim: error: out of memory\n");
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "partsim: error: %s\n", e.what());
    return kExitFailed;
  }
  return kExitBadInput;
}
