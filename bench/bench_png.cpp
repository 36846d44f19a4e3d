// bench_png.cpp — PNG encoding of a rendered 1280x720 frame: scenes/fountain.toml at t = 5 s
// (the jet fully developed), rendered by partsim (ground, contact shadows, particles, 4x
// MSAA). Compares stb_image_write's defaults with partsim's encodePng (stb_image_write with
// libdeflate as its compressor, at the default settings), with the hand-written encoder it
// replaced (BM_Handwritten), and the settings it could have used: the filter (none, sub, up,
// average, Paeth, per-row choice) and the libdeflate level. Counter kib: the file's size.
// BENCH_PNG_SCENE (a scene file) and BENCH_PNG_T (seconds) pick another frame.
//
//   bench_png --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//             --benchmark_enable_random_interleaving=true
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/image.h"
#include "io/png.h"
#include "render/renderer.h"
#include "scene/overrides.h"
#include "scene/world_builder.h"
#include "sim/world.h"

std::vector<std::uint8_t> stbDefaultPng(const std::uint8_t* rgba, int w, int h);
namespace handwritten {
std::vector<std::uint8_t> handwrittenPng(const partsim::Image& img,
                                         const partsim::PngEncoding& how);
}

namespace {

#ifndef PARTSIM_SOURCE_DIR
#error "PARTSIM_SOURCE_DIR must name the source tree"
#endif

const partsim::Image& fountainFrame() {
  static const partsim::Image image = [] {
    using namespace partsim;
    const char* scene = std::getenv("BENCH_PNG_SCENE");
    const SceneSpec spec =
        loadScene(scene ? scene : std::string(PARTSIM_SOURCE_DIR) + "/scenes/fountain.toml", {});
    auto lanes = buildLanes(spec);
    const char* t = std::getenv("BENCH_PNG_T");
    for (auto& w : lanes) w->advanceTo(t ? std::atof(t) : 5.0);
    Frame frame, scratch;
    fillLanesFrame(spec, lanes, frame, scratch);
    Renderer renderer(spec.render, spec.camera);
    renderer.render(frame);
    Image img;
    renderer.readback(img);
    return img;
  }();
  return image;
}

void BM_StbDefaults(benchmark::State& state) {
  const partsim::Image& img = fountainFrame();
  std::size_t bytes = 0;
  for (auto _ : state) bytes = stbDefaultPng(img.rgba.data(), img.width, img.height).size();
  state.counters["kib"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_StbDefaults)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Partsim(benchmark::State& state) {  // encodePng as the pipeline calls it
  const partsim::Image& img = fountainFrame();
  std::size_t bytes = 0;
  for (auto _ : state) bytes = partsim::encodePng(img).size();
  state.counters["kib"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_Partsim)->Unit(benchmark::kMillisecond)->UseRealTime();

// The hand-written encoder encodePng was before it moved to stb_image_write (bench/
// png_handwritten.cpp), at the same default settings: the "before" of BM_Partsim.
void BM_Handwritten(benchmark::State& state) {
  const partsim::Image& img = fountainFrame();
  std::size_t bytes = 0;
  for (auto _ : state) bytes = handwritten::handwrittenPng(img, partsim::PngEncoding{}).size();
  state.counters["kib"] = static_cast<double>(bytes) / 1024.0;
  // 1 when the two encoders wrote the same file, byte for byte, at every setting BM_Settings
  // measures.
  bool same = true;
  for (int filter = 0; filter <= 5; ++filter)
    for (int level : {0, 1, 2, 3, 4, 6})
      same = same && handwritten::handwrittenPng(img, partsim::PngEncoding{filter, level}) ==
                         partsim::encodePng(img, partsim::PngEncoding{filter, level});
  state.counters["same_bytes"] = same ? 1.0 : 0.0;
}
BENCHMARK(BM_Handwritten)->Unit(benchmark::kMillisecond)->UseRealTime();

// The alternatives: filter type (5 = per row), libdeflate level.
void BM_Settings(benchmark::State& state) {
  const partsim::Image& img = fountainFrame();
  const partsim::PngEncoding how{static_cast<int>(state.range(0)),
                                 static_cast<int>(state.range(1))};
  std::size_t bytes = 0;
  for (auto _ : state) bytes = partsim::encodePng(img, how).size();
  state.counters["kib"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_Settings)
    ->ArgNames({"filter", "level"})
    ->ArgsProduct({{0, 1, 2, 4, 5}, {1}})
    ->ArgsProduct({{0}, {0, 2, 3, 4, 6}})
    ->ArgsProduct({{1}, {2, 3, 4, 6}})
    ->Args({5, 3})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
