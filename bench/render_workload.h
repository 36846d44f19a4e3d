// render_workload.h — the particle cloud both render benchmarks draw (bench_render through
// partsim's Renderer, osmesa_floor through raw GL), so they draw exactly the same thing.
// Header-only and free of partsim: osmesa_floor must not link it.
//
// The cloud: n particles, uniform in the box x in [-1.6, 1.6], y in [0.1, 3.0], z in [-1, 1]
// (fills the fountain camera's view), radius 0.013 +- 0.004 m (the fountain's), blue-ish
// colours; a fixed LCG, so every run and both programs get the same numbers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace benchwork {

struct Cloud {
  std::vector<float> positions, colors, radii;
};

inline Cloud makeCloud(std::size_t n) {
  Cloud c;
  c.positions.resize(3 * n);
  c.colors.resize(3 * n);
  c.radii.resize(n);
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  auto uniform = [&s] {  // [0, 1)
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(s >> 40) / static_cast<float>(1ull << 24);
  };
  for (std::size_t i = 0; i < n; ++i) {
    c.positions[3 * i + 0] = -1.6f + 3.2f * uniform();
    c.positions[3 * i + 1] = 0.1f + 2.9f * uniform();
    c.positions[3 * i + 2] = -1.0f + 2.0f * uniform();
    const float t = uniform();
    c.colors[3 * i + 0] = 0.05f + 0.7f * t;
    c.colors[3 * i + 1] = 0.2f + 0.72f * t;
    c.colors[3 * i + 2] = 0.75f + 0.25f * t;
    c.radii[i] = 0.009f + 0.008f * uniform();
  }
  return c;
}

// The fountain's camera (scenes/fountain.toml) and partsim's default clip range and light.
constexpr float kEye[3] = {0.0f, 1.6f, 6.2f};
constexpr float kTarget[3] = {0.0f, 1.3f, 0.0f};
constexpr float kUp[3] = {0.0f, 1.0f, 0.0f};
constexpr float kFovDeg = 45.0f;
constexpr float kNear = 0.05f;
constexpr float kFar = 200.0f;
constexpr float kLightDir[3] = {-0.4f, 1.0f, 0.6f};
constexpr float kBackground[3] = {0.05f, 0.06f, 0.10f};

}  // namespace benchwork
