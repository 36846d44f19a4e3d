// main.cpp — the partsim command line (CLI11): render, simulate, check, diff, gallery, study,
// compare, assemble.
// Exit status (CONTRACT.md): 0 ok, 1 failed run or comparison, 2 bad input or usage,
// 3 unstable simulation.
#include <CLI/CLI.hpp>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <string>
#include <system_error>
#include <vector>

#include "app/cache_commands.h"
#include "app/commands.h"
#include "app/compare.h"
#include "app/gl_option.h"
#include "app/pipeline.h"
#include "app/review_commands.h"
#include "app/shard.h"
#include "app/study.h"
#include "app/threads.h"
#include "core/byte_size.h"
#include "core/error.h"
#include "core/version.h"

using namespace partsim;

namespace {

struct CommonFlags {
  std::string scene, size, integrator;
  int fps = 0;
  double duration = 0, dt = 0;
  std::string seed;  // --seed, parsed by parseSeed (CLI11 would wrap -1 to 2^64 - 1)
  GLBackend gl = GLBackend::OSMesa;  // --gl (addGLOption)
  int threads = 0;                   // --threads; 0: not given
  int crf = -1;                      // render --crf
  std::string preset, maxSize;       // render --preset, --max-size
  // render, simulate: --title, --caption (repeatable), --overlay-corner, --overlay, --no-overlay
  std::string title, corner;
  std::vector<std::string> captions;
  bool overlay = false, noOverlay = false;
};

// The overlay flags of render and simulate (scene/overlay_spec.h; simulate records them in
// the frame cache for `render --from-cache`).
void addOverlayFlags(CLI::App* cmd, CommonFlags& f) {
  cmd->add_option("--title", f.title,
                  "Draw a title in the overlay's corner box, with the time and integrator "
                  "(overrides [overlay] title)");
  cmd->add_option("--caption", f.captions,
                  "A caption line under the title (repeat for more lines; replaces [overlay] "
                  "captions)")
      ->expected(1)
      ->allow_extra_args(false)  // one line per --caption: the scene after it stays positional
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--overlay-corner", f.corner,
                  "Where the corner box goes: top-left (default), top-right, bottom-left, "
                  "bottom-right");
  cmd->add_flag("--overlay", f.overlay,
                "Draw the corner box (time, integrator and dt) even without [overlay] or --title");
  cmd->add_flag("--no-overlay", f.noOverlay,
                "Draw no overlay at all: no corner box, lane labels or colour bar");
}

// render's encoder flags (as [video] crf, preset, max_size).
void addVideoFlags(CLI::App* cmd, CommonFlags& f) {
  cmd->add_option("--crf", f.crf, "x264 CRF, 0 (best) to 51 (overrides [video] crf)")
      ->check(CLI::Range(0, 51));
  cmd->add_option("--preset", f.preset, "x264 preset, ultrafast .. veryslow (overrides [video])")
      ->check(CLI::IsMember(kX264Presets));
  cmd->add_option("--max-size", f.maxSize,
                  "The MP4 at most this size, e.g. 5MB (B, kB, MB, GB; decimal), at the best "
                  "quality that fits (overrides [video] max_size)");
}

void addThreadsOption(CLI::App* cmd, CommonFlags& f) {
  cmd->add_option("--threads", f.threads,
                  "Simulation threads (default: $PARTSIM_THREADS, else min(2, cores)); the "
                  "result is bit-identical for every count")
      ->check(CLI::Range(1, 256));
}

void addSceneOverrides(CLI::App* cmd, CommonFlags& f, bool withRenderFlags,
                       const char* sceneHelp = nullptr) {
  // sceneHelp: the scene may be left out (render --from-cache: the manifest names it)
  cmd->add_option("scene", f.scene, sceneHelp ? sceneHelp : "Scene file (TOML)")
      ->required(sceneHelp == nullptr);
  if (withRenderFlags) {
    cmd->add_option("--size", f.size, "Frame size WxH, e.g. 1280x720 (overrides [render])");
    cmd->add_option("--fps", f.fps, "Frames per second (overrides [scene] fps)");
  }
  cmd->add_option("--duration", f.duration, "Simulated seconds (overrides [scene] duration)");
  cmd->add_option("--integrator", f.integrator,
                  "euler | midpoint | rk4 | symplectic-euler | verlet | implicit-euler | dopri5");
  cmd->add_option("--dt", f.dt, "Time step in seconds (overrides [solver] dt)");
  cmd->add_option("--seed", f.seed,
                  "Random seed, 0 to 18446744073709551615 (overrides [scene] seed)");
}

// "--seed N": N is digits only and at most 2^64 - 1 (a minus sign, a larger number, hex or an
// exponent is an InputError, exit 2, not a silently different seed).
std::uint64_t parseSeed(const std::string& text) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || !std::isdigit(static_cast<unsigned char>(text[0])) || ec != std::errc() ||
      ptr != end)
    throw InputError("--seed: expected an integer 0 to 18446744073709551615, got " +
                     quoteForMessage(text));
  return v;
}

// "--max-size 5MB": the bytes (core/byte_size.h), or an InputError (exit 2) naming the text.
std::uint64_t parseMaxSize(const std::string& text) {
  const auto bytes = parseByteSize(text);
  if (!bytes)
    throw InputError("--max-size: expected a size such as 5MB (units B, kB, MB, GB), got " +
                     quoteForMessage(text));
  return *bytes;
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
  if (given("--seed")) o.seed = parseSeed(f.seed);
  if (given("--gl")) o.gl = f.gl;
  if (given("--crf")) o.crf = f.crf;
  if (given("--preset")) o.preset = f.preset;
  if (given("--max-size")) o.maxBytes = parseMaxSize(f.maxSize);
  if (given("--title")) o.overlay.title = f.title;
  if (given("--caption")) o.overlay.captions = f.captions;
  if (given("--overlay-corner")) o.overlay.corner = f.corner;
  o.overlay.on = f.overlay;
  o.overlay.off = f.noOverlay;
  return o;
}

void addForceFlag(CLI::App* cmd, bool& force) {
  cmd->add_flag("--force", force,
                "Run even when the memory estimate exceeds the memory available (see check)");
}

const char* const kSubstepHelp =
    "When the blow-up guard fires, retry the frame from its start at dt/2, dt/4, ... (up to "
    "dt/256); the summary lists the retried frames";

// One struct per subcommand: add() declares its options (in the order --help lists them),
// run() turns the parsed values into the command's options and runs it.

struct RenderCommand {
  CLI::App* cmd = nullptr;
  CommonFlags flags;
  RunOptions opt;
  bool noPng = false, noVideo = false;
  std::string frameRange, shard;

  void add(CLI::App& app) {
    cmd = app.add_subcommand("render", "Simulate and render frames (PNG) and a video (MP4)");
    addSceneOverrides(cmd, flags, true,
                      "Scene file (TOML); with --from-cache, by default the one the cache "
                      "was made from");
    cmd->add_option("-o,--output", opt.outDir, "Output folder (default: output/<scene name>)");
    cmd->add_flag("--no-png", noPng, "Do not write PNG frames");
    cmd->add_flag("--no-video", noVideo, "Do not write the MP4");
    addVideoFlags(cmd, flags);
    addOverlayFlags(cmd, flags);
    cmd->add_flag("--gif", opt.gif,
                  "Also write DIR/<name>.gif: 480 px wide, at most 15 fps, one palette, dithered");
    cmd->add_option("--trace", opt.tracePath, "Also write the trace CSV");
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress line on stderr");
    addGLOption(cmd, flags.gl);
    cmd->add_option("--from-cache", opt.fromCache,
                    "Draw the frames stored by `simulate --cache DIR` (no simulation), with the "
                    "size, fps, duration, dt, integrator and seed it records");
    cmd->add_option("--frames", frameRange,
                    "Only frames A to B, inclusive (A:B); no MP4; other frames in the output "
                    "folder stay (shards)");
    cmd->add_option("--shard", shard,
                    "Only the frames of shard I of N (I/N, 0-based; slurm, slurm/N or k8s/N: I "
                    "and N from the job array); no MP4")
        ->excludes("--frames");
    cmd->add_flag("--substep-on-instability", opt.substepOnInstability, kSubstepHelp);
    addThreadsOption(cmd, flags);
    addForceFlag(cmd, opt.force);
  }

  int run() {
    configureSimThreads(flags.threads);
    opt.render = true;
    opt.png = !noPng;
    opt.video = !noVideo;
    opt.command = "render";
    if (!frameRange.empty()) parseFrameRange(frameRange, opt);
    if (!shard.empty()) parseShard(shard, opt);
    // a range is part of a video: `partsim assemble` makes the MP4
    if (!frameRange.empty() || !shard.empty()) opt.video = opt.gif = false;
    const Overrides given = toOverrides(cmd, flags);
    if (!opt.fromCache.empty())
      return runPipeline(loadCachedScene(opt.fromCache, flags.scene, given), opt);
    if (flags.scene.empty())
      throw InputError("render: give a scene file (or --from-cache DIR, whose manifest names it)");
    return runPipeline(loadScene(flags.scene, given), opt);
  }
};

struct SimulateCommand {
  CLI::App* cmd = nullptr;
  CommonFlags flags;
  RunOptions opt;

  void add(CLI::App& app) {
    cmd = app.add_subcommand("simulate", "Simulate without rendering (no GL context)");
    addSceneOverrides(cmd, flags, true);
    cmd->add_option("--trace", opt.tracePath, "Write the trace CSV (t,id,x,y,z,vx,vy,vz)");
    cmd->add_option("--cache", opt.cacheDir,
                    "Store every frame's state in this folder for `render --from-cache`");
    addOverlayFlags(cmd, flags);
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress line on stderr");
    cmd->add_flag("--substep-on-instability", opt.substepOnInstability, kSubstepHelp);
    addThreadsOption(cmd, flags);
    addForceFlag(cmd, opt.force);
  }

  int run() {
    configureSimThreads(flags.threads);
    opt.render = false;
    opt.command = "simulate";
    return runPipeline(loadScene(flags.scene, toOverrides(cmd, flags)), opt);
  }
};

struct CheckCommand {
  CLI::App* cmd = nullptr;
  CommonFlags flags;
  bool force = false;

  void add(CLI::App& app) {
    cmd = app.add_subcommand("check", "Validate a scene and print what it would simulate");
    addSceneOverrides(cmd, flags, true);
    addForceFlag(cmd, force);
  }

  int run() { return cmdCheck(flags.scene, toOverrides(cmd, flags), force); }
};

// "--max-differing": a count ("10") or a percentage ("0.5%") into o.maxDiffering, o.percent.
void parseMaxDiffering(const std::string& text, DiffOptions& o) {
  std::string m = text;
  if (!m.empty() && m.back() == '%') o.percent = true, m.pop_back();
  try {
    std::size_t used = 0;
    o.maxDiffering = std::stod(m, &used);
    if (used != m.size() || o.maxDiffering < 0) throw std::invalid_argument(m);
  } catch (const std::exception&) {
    throw InputError("--max-differing: expected a count or a percentage, got \"" + text + "\"");
  }
}

struct DiffCommand {
  CLI::App* cmd = nullptr;
  DiffOptions opt;
  DiffSheetOptions sheet;
  std::string maxDiffering = "0";
  CLI::Option *sheetRows = nullptr, *maxDifferingOpt = nullptr, *minSsim = nullptr;
  double minSsimValue = 0.0;

  void add(CLI::App& app) {
    cmd = app.add_subcommand("diff", "Compare two PNG images (or two folders of frames)");
    cmd->add_option("a", opt.a, "First image (or folder of frame_*.png)")->required();
    cmd->add_option("b", opt.b, "Second image (or folder of frame_*.png)")->required();
    cmd->add_option("--diff", opt.diffOut, "Write a picture of where they differ");
    cmd->add_option("--sheet", sheet.path,
                    "Two folders: write the contact sheet of the worst frames here (default: " +
                        std::string(kDefaultDiffSheet) + " in the current folder)");
    sheetRows = cmd->add_option("--sheet-rows", sheet.rows,
                                "Two folders: worst frames on the sheet (0: no sheet)")
                    ->capture_default_str()
                    ->check(CLI::Range(0, 1000));
    cmd->add_option("--threshold", opt.threshold,
                    "Channel difference (0-255) above which a pixel counts as differing")
        ->capture_default_str()
        ->check(CLI::Range(0, 255));
    maxDifferingOpt =
        cmd->add_option("--max-differing", maxDiffering,
                        "Differing pixels allowed: a count (e.g. 10) or a percentage (e.g. 0.5%); "
                        "with --min-ssim checked only when given")
            ->capture_default_str();
    cmd->add_option("--min-psnr", opt.minPsnr, "Fail below this PSNR in dB (0: not checked)")
        ->capture_default_str();
    cmd->add_flag("--aa", opt.aaTolerant,
                  "Anti-aliasing tolerant: a pixel differs only if the other image has no "
                  "match (or blend of colours) within one pixel");
    minSsim = cmd->add_option("--min-ssim", minSsimValue,
                              "Fail when the SSIM at --ssim-percentile is below this (-1 to 1)")
                  ->check(CLI::Range(-1.0, 1.0));
    cmd->add_option("--ssim-percentile", opt.ssimPercentile,
                    "Percentile of the SSIM map that --min-ssim checks (0: the minimum)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 100.0));
    cmd->add_flag("--json", opt.json,
                  "Print one JSON document (limits, one object per frame, summary) instead of "
                  "text; keys in docs/diff-output.md");
    cmd->add_flag("--failures-only", opt.failuresOnly,
                  "List failing frames only (table or JSON; the summary counts all)");
    cmd->add_option("--junit", opt.junit, "Also write JUnit XML here: one testcase per frame");
  }

  int run() {
    parseMaxDiffering(maxDiffering, opt);
    opt.maxDifferingGiven = maxDifferingOpt->count() > 0;
    if (minSsim->count() > 0) opt.minSsim = minSsimValue;
    sheet.rowsGiven = sheetRows->count() > 0;
    return cmdDiffPaths(opt, sheet);
  }
};

struct GalleryCommand {
  CLI::App* cmd = nullptr;
  GalleryOptions opt;
  CommonFlags flags;

  void add(CLI::App& app) {
    cmd = app.add_subcommand(
        "gallery", "Render scenes into an HTML page with videos, contact sheets and run summaries");
    cmd->add_option("scenes", opt.scenes, "Scene files (default: every scenes/*.toml)");
    cmd->add_option("-o,--output", opt.outDir, "Output folder: <name>/ per scene and index.html")
        ->capture_default_str();
    cmd->add_option("--size", flags.size, "Frame size WxH for every scene (overrides [render])");
    cmd->add_option("--fps", flags.fps, "Frames per second for every scene");
    cmd->add_option("--duration", flags.duration, "Simulated seconds for every scene");
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress line on stderr");
    addGLOption(cmd, flags.gl);
    addThreadsOption(cmd, flags);
  }

  int run() {
    configureSimThreads(flags.threads);
    opt.overrides = toOverrides(cmd, flags);
    return cmdGallery(opt);
  }
};

struct StudyCommand {
  CLI::App* cmd = nullptr;
  StudyOptions opt;
  CLI::Option *integrators = nullptr, *dts = nullptr, *tolerance = nullptr, *duration = nullptr;

  void add(CLI::App& app) {
    cmd = app.add_subcommand(
        "study",
        "Accuracy vs cost of every integrator on reference problems, or on SCENE.toml with a "
        "recommended [solver] (CSV, Markdown, plots)");
    cmd->add_option("scene", opt.scene,
                    "Scene file (TOML) to study; without one, the reference problems");
    cmd->add_option("-o,--output", opt.outDir,
                    "Output folder (default: output/study, or output/<name>-study for a scene)");
    cmd->add_flag("--quick", opt.quick, "Fewer steps and shorter runs (for tests)");
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress on stderr");
    integrators = cmd->add_option("--integrators", opt.integrators,
                                  "Scene: comma list of integrators (default: all that apply)");
    dts = cmd->add_option("--dts", opt.dts,
                          "Scene: comma list of steps in s (default: its dt x 4 ... 1/8)");
    tolerance = cmd->add_option("--tolerance", opt.tolerance,
                                "Scene: RMS position error to meet, m (default 1e-3)");
    duration = cmd->add_option("--duration", opt.duration,
                               "Scene: simulated seconds (default: min(scene duration, 2 s))");
  }

  int run() {
    opt.integratorsGiven = integrators->count() > 0;
    opt.dtsGiven = dts->count() > 0;
    opt.toleranceGiven = tolerance->count() > 0;
    opt.durationGiven = duration->count() > 0;
    return cmdStudy(opt);
  }
};

struct CompareCommand {
  CLI::App* cmd = nullptr;
  CompareOptions opt;
  CommonFlags flags;

  void add(CLI::App& app) {
    cmd = app.add_subcommand(
        "compare",
        "One video with a tile per integrator: cost per frame, error and energy balance");
    cmd->add_option("scene", opt.scene, "Scene file (TOML)")->required();
    cmd->add_option("--integrators", opt.integrators,
                    "Comma-separated, e.g. euler,rk4,verlet,implicit-euler (default: euler, "
                    "midpoint, rk4, symplectic-euler, verlet, implicit-euler)");
    cmd->add_option("--dt", flags.dt,
                    "Time step in seconds for every tile (overrides [solver] dt)");
    cmd->add_option("-o,--output", opt.outDir, "Output folder (default: output/<name>-compare)");
    cmd->add_option("--size", flags.size, "Size WxH of the whole video (overrides [render])");
    cmd->add_option("--fps", flags.fps, "Frames per second (overrides [scene] fps)");
    cmd->add_option("--duration", flags.duration, "Simulated seconds (overrides [scene] duration)");
    cmd->add_option("--reference", opt.reference,
                    "Integrator of the error reference (default: rk4; implicit-euler when the "
                    "scene's own integrator is implicit-euler)");
    cmd->add_option("--reference-substeps", opt.referenceSubsteps,
                    "Error reference: the tiles' step divided by this (0: no reference)")
        ->capture_default_str();
    cmd->add_option("--horizon-error", opt.horizonError,
                    "Predictability horizon: the time until a tile's RMS error passes this (m)")
        ->capture_default_str();
    cmd->add_flag(
        "--no-png", [this](std::int64_t) { opt.png = false; }, "Do not write PNG frames");
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress line on stderr");
    addGLOption(cmd, flags.gl);
  }

  int run() {
    opt.overrides = toOverrides(cmd, flags);
    return cmdCompare(opt);
  }
};

struct AssembleCommand {
  CLI::App* cmd = nullptr;
  AssembleOptions opt;
  std::string maxSize;

  void add(CLI::App& app) {
    cmd = app.add_subcommand("assemble",
                             "Encode a folder of frame_*.png into the MP4 (as render does)");
    cmd->add_option("dir", opt.dir, "Folder of frame_00000.png, frame_00001.png, ...")->required();
    cmd->add_option("-o,--output", opt.out, "MP4 file (default: DIR/<scene or folder name>.mp4)");
    cmd->add_option("--cache", opt.cache,
                    "Take fps, [video] settings, name, frame count and size from this frame "
                    "cache (simulate --cache DIR); flags must agree with it");
    cmd->add_option("--scene", opt.scene,
                    "Take fps, [video] settings, name and frame count from this scene");
    cmd->add_option("--fps", opt.fps, "Frames per second (default: the scene's, else 30)")
        ->check(CLI::Range(1, 1000));
    cmd->add_option("--duration", opt.duration,
                    "With --scene: the simulated seconds the frames cover (as given to render)");
    cmd->add_option("--crf", opt.crf, "x264 CRF (default: the scene's, else 20)")
        ->check(CLI::Range(0, 51));
    cmd->add_option("--preset", opt.preset, "x264 preset (default: the scene's, else veryfast)")
        ->check(CLI::IsMember(kX264Presets));
    cmd->add_option("--max-size", maxSize,
                    "The MP4 at most this size, e.g. 5MB, at the best quality that fits "
                    "(default: the scene's [video] max_size, else no limit)");
    cmd->add_option("--shards", opt.shards,
                    "Also name the shards (render --shard I/N) of N whose frames are missing")
        ->check(CLI::Range(1, 1000000));
    cmd->add_flag("--check", opt.check,
                  "Only check that every frame is there (exit 0) or name the missing ones "
                  "(exit 2); no MP4");
    cmd->add_flag("-q,--quiet", opt.quiet, "No progress line on stderr");
  }

  int run() {
    if (!maxSize.empty()) opt.maxBytes = parseMaxSize(maxSize);
    return cmdAssemble(opt);
  }
};

// Every subcommand, in the order of --help. Not copyable: CLI11 holds pointers into it.
struct Commands {
  RenderCommand render;
  SimulateCommand simulate;
  CheckCommand check;
  DiffCommand diff;
  GalleryCommand gallery;
  StudyCommand study;
  CompareCommand compare;
  AssembleCommand assemble;

  Commands() = default;
  Commands(const Commands&) = delete;
  Commands& operator=(const Commands&) = delete;

  void add(CLI::App& app) {
    render.add(app);
    simulate.add(app);
    check.add(app);
    diff.add(app);
    gallery.add(app);
    study.add(app);
    compare.add(app);
    assemble.add(app);
  }

  int run() {
    if (*render.cmd) return render.run();
    if (*simulate.cmd) return simulate.run();
    if (*check.cmd) return check.run();
    if (*diff.cmd) return diff.run();
    if (*gallery.cmd) return gallery.run();
    if (*study.cmd) return study.run();
    if (*compare.cmd) return compare.run();
    if (*assemble.cmd) return assemble.run();
    return kExitBadInput;
  }
};

// Runs the parsed subcommand; an error becomes "partsim: error: ..." on stderr and its exit
// status (Error::exitCode(); 1 for out of memory and other exceptions).
int runReportingErrors(Commands& commands) {
  try {
    return commands.run();
  } catch (const InterruptedError& e) {  // Ctrl-C while a world was built (or stepped)
    std::fprintf(stderr, "partsim: %s; partial output removed\n", e.what());
    return e.exitCode();
  } catch (const Error& e) {
    std::fprintf(stderr, "partsim: error: %s\n", e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {  // the run has unwound: its partial output is removed
    std::fprintf(stderr,
                 "partsim: error: out of memory (an allocation failed; `partsim check` gives the "
                 "run's memory estimate); partial output removed\n");
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "partsim: error: %s\n", e.what());
    return kExitFailed;
  }
}

// The exit statuses of CONTRACT.md, at the end of every --help (subcommands inherit it).
const char* const kExitStatusHelp =
    "\nExit status:\n"
    "  0      success (diff: every image or frame within the limits)\n"
    "  1      a run or comparison failed (diff: a frame over a limit, missing or of another "
    "size)\n"
    "  2      bad input or usage; the message, \"partsim: error: ...\", names what is wrong\n"
    "  3      the simulation became unstable (NaN/Inf or blow-up; the message names step, time,\n"
    "         particle and effect)\n"
    "  128+N  stopped by signal N (130: Ctrl-C, 143: SIGTERM); partial output removed\n";

// A command-line error from CLI11 (unknown flag, missing argument, bad number) in the same
// form as every other error: "partsim: error: ..." on stderr, exit 2. --help and --version
// (CLI11 reports them as "errors" with status 0) print as CLI11 does.
int reportParseError(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return app.exit(e);
  std::fprintf(stderr, "partsim: error: %s (see partsim --help, or partsim COMMAND --help)\n",
               e.what());
  return kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"partsim — physically based particle animations, rendered headlessly"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "partsim " PARTSIM_VERSION);
  app.footer(kExitStatusHelp);
  Commands commands;
  commands.add(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return reportParseError(app, e);
  }
  return runReportingErrors(commands);
}
