// main.cpp — the partsim command line (CLI11): render, simulate, check, diff, gallery, study.
// Exit status (CONTRACT.md): 0 ok, 1 failed run or comparison, 2 bad input or usage,
// 3 unstable simulation.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "app/commands.h"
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
  int threads = 0;  // --threads; 0: not given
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
  addThreadsOption(render, rf);

  CommonFlags sf;
  RunOptions so;
  auto* simulate = app.add_subcommand("simulate", "Simulate without rendering (no GL context)");
  addSceneOverrides(simulate, sf, false);
  simulate->add_option("--trace", so.tracePath, "Write the trace CSV (t,id,x,y,z,vx,vy,vz)");
  simulate->add_flag("-q,--quiet", so.quiet, "No progress line on stderr");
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
  addThreadsOption(gallery, gf);

  StudyOptions stopt;
  auto* study = app.add_subcommand(
      "study", "Accuracy vs cost of every integrator on reference problems (CSV, Markdown, plots)");
  study->add_option("-o,--output", stopt.outDir, "Output folder")->capture_default_str();
  study->add_flag("--quick", stopt.quick, "Fewer steps and shorter runs (for tests)");
  study->add_flag("-q,--quiet", stopt.quiet, "No progress on stderr");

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
    if (*study) return cmdStudy(stopt);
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
