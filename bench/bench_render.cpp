// bench_render.cpp — partsim's Renderer: render + read-back of the particle cloud in
// render_workload.h (the same one osmesa_floor draws), 4x MSAA, particles only (no ground,
// no shadows: the floor draws only the sprites). One iteration = Renderer::render (upload,
// draw, glFinish) + Renderer::readback (resolve, glReadPixels, flip to top-first rows).
// Arguments: particles, width, height. Counters: render_ms and readback_ms per frame.
//
//   bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "core/frame.h"
#include "core/image.h"
#include "core/view.h"
#include "render/renderer.h"
#include "render_workload.h"

namespace {

using Clock = std::chrono::steady_clock;

partsim::CameraSpec fountainCamera() {
  using namespace benchwork;
  partsim::CameraSpec c;
  c.eye = {kEye[0], kEye[1], kEye[2]};
  c.target = {kTarget[0], kTarget[1], kTarget[2]};
  c.up = {kUp[0], kUp[1], kUp[2]};
  c.fovDeg = kFovDeg;
  c.nearPlane = kNear;
  c.farPlane = kFar;
  return c;
}

void BM_RenderReadback(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  partsim::RenderSpec spec;
  spec.width = static_cast<int>(state.range(1));
  spec.height = static_cast<int>(state.range(2));
  spec.msaa = 4;
  spec.ground = false;
  spec.shadows = false;
  spec.background = {benchwork::kBackground[0], benchwork::kBackground[1],
                     benchwork::kBackground[2]};
  spec.lightDir = {benchwork::kLightDir[0], benchwork::kLightDir[1], benchwork::kLightDir[2]};
  partsim::Renderer renderer(spec, fountainCamera());
  benchwork::Cloud cloud = benchwork::makeCloud(n);
  partsim::Frame frame;
  frame.positions = std::move(cloud.positions);
  frame.colors = std::move(cloud.colors);
  frame.radii = std::move(cloud.radii);
  partsim::Image image;
  for (int i = 0; i < 2; ++i) {  // warm-up: shader variants, buffer sizes
    renderer.render(frame);
    renderer.readback(image);
  }
  double renderS = 0, readS = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    renderer.render(frame);
    const auto t1 = Clock::now();
    renderer.readback(image);
    const auto t2 = Clock::now();
    renderS += std::chrono::duration<double>(t1 - t0).count();
    readS += std::chrono::duration<double>(t2 - t1).count();
    benchmark::DoNotOptimize(image.rgba.data());
  }
  const double frames = static_cast<double>(state.iterations());
  state.counters["render_ms"] = 1e3 * renderS / frames;
  state.counters["readback_ms"] = 1e3 * readS / frames;
  state.counters["particles"] = static_cast<double>(n);
}

// The goal row first, then the particle-count sweep at 1280x720, then the resolution sweep
// at 100k.
BENCHMARK(BM_RenderReadback)
    ->ArgNames({"particles", "w", "h"})
    ->Args({100000, 1280, 720})
    ->Args({10000, 1280, 720})
    ->Args({1000000, 1280, 720})
    ->Args({100000, 640, 360})
    ->Args({100000, 1920, 1080})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
