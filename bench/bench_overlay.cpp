// bench_overlay.cpp — the cost of drawing the text overlay (app/overlay.h) on one finished
// frame: orbit-compare's lanes (three labels) with a title, time, integrator and a caption,
// and a speed colour bar, at 1280x720 and 1920x1080. The overlay runs on the main thread
// between the read-back and the sinks, once per frame.
#include <benchmark/benchmark.h>

#include "app/overlay.h"

using namespace partsim;

namespace {

SceneSpec overlayScene() {
  return parseSceneText(R"([scene]
name = "bench-overlay"
[compare]
integrators = ["euler", "rk4", "verlet"]
offset = [2.6, 0.0, 0.0]
[camera]
eye = [0.0, 4.2, 4.6]
target = [0.0, 0.5, 0.0]
[overlay]
title = "One orbit, three integrators"
captions = ["Euler spirals out; Verlet closes"]
[[particles]]
count = 10
color_by = "speed"
)",
                        "bench.toml");
}

void BM_Overlay(benchmark::State& state) {
  const SceneSpec spec = overlayScene();
  const auto overlay = FrameOverlay::make(spec);
  const int h = static_cast<int>(state.range(0)), w = h * 16 / 9;
  Image img(w, h);
  int k = 0;
  for (auto _ : state) {
    overlay->draw(img, k++ % 300);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}
BENCHMARK(BM_Overlay)->Arg(720)->Arg(1080)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
