// frame.h — the plain data that flows from the simulation to the renderer.
// The world fills a Frame; the renderer draws one. No GL, no forces: just arrays.
// Positions/colours are float (drawing precision); the simulation keeps doubles.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

// A triangle mesh in world space (a cloth). The renderer computes smooth normals from the
// deformed positions each frame and lights both sides.
struct MeshDraw {
  std::vector<float> positions;        // xyz per vertex, metres
  std::vector<std::uint32_t> indices;  // 3 per triangle, counter-clockwise = front
  std::array<float, 3> frontColor{0.8f, 0.2f, 0.2f};
  std::array<float, 3> backColor{0.6f, 0.15f, 0.15f};
};

// Polylines through recent positions: trail k is points [offsets[k], offsets[k+1]) (offsets
// has one more entry than there are trails), oldest point first; rgb per point (the colour
// may fade along the trail; alpha fades from 0 at the oldest point to 1 at the newest).
struct TrailDraw {
  std::vector<float> points;           // xyz per point
  std::vector<float> colors;           // rgb per point
  std::vector<std::uint32_t> offsets;  // trails + 1 entries, offsets[0] = 0
  float width = 2.0f;                  // pixels at 720 rows (scaled with the image height)
  bool fade = true;                    // false: opaque along the whole line (rods, wires)
};

// A vector drawn as an arrow (a particle's velocity or force): a line from `tail` to `tip` and
// a head at the tip. The renderer builds the head facing the camera, so it reads from any view.
struct ArrowDraw {
  std::array<float, 3> tail{0, 0, 0}, tip{0, 0, 0};  // metres
  std::array<float, 3> color{1.0f, 0.85f, 0.2f};
  float width = 2.0f;  // pixels at 720 rows, as a trail's
};

struct SphereDraw {
  std::array<float, 3> center{0, 0, 0};
  float radius = 1.0f;
  std::array<float, 3> color{0.7f, 0.7f, 0.72f};
};

// An axis-aligned box collider the scene asks to show. Opaque (opacity 1): lit faces that
// hide what is behind them and cast a contact shadow (a solid block); translucent: faces
// blended over what is behind them with their edges drawn, no depth written (a container).
struct BoxDraw {
  std::array<float, 3> min{-1, 0, -1}, max{1, 2, 1};  // corners, metres
  std::array<float, 3> color{0.7f, 0.7f, 0.72f};
  float opacity = 1.0f;  // 0..1
};

// A finite patch of a plane collider: the parallelogram center + s u + t v, s, t in [-1, 1]
// (u, v: half the patch's edges), lit on both sides; opaque or translucent as a box.
struct PlaneDraw {
  std::array<float, 3> center{0, 0, 0};
  std::array<float, 3> u{1, 0, 0}, v{0, 0, 1};  // metres
  std::array<float, 3> color{0.7f, 0.7f, 0.72f};
  float opacity = 1.0f;
};

struct Frame {
  int index = 0;      // output frame number, 0-based
  double time = 0.0;  // simulated time of this frame, seconds

  std::vector<float> positions;  // xyz per particle, metres
  std::vector<float> colors;     // rgb per particle, linear 0..1
  std::vector<float> radii;      // one per particle, metres (drawing size)

  // Optional layers: empty unless the scene declares them (and then the renderer runs
  // their pass; an empty layer costs nothing).
  std::vector<MeshDraw> meshes;     // e.g. cloth
  std::vector<TrailDraw> trails;    // recent paths of particles (integral curves)
  std::vector<SphereDraw> spheres;  // sphere colliders the scene asks to show
  std::vector<BoxDraw> boxes;       // box colliders the scene asks to show
  std::vector<PlaneDraw> planes;    // plane colliders the scene asks to show (finite patches)
  std::vector<ArrowDraw> arrows;    // velocity or force arrows the scene asks for ([render] arrows)

  std::size_t particleCount() const { return radii.size(); }

  // Appends every layer of `src`, moved by `shift` (side-by-side lanes of one picture).
  void appendShifted(const Frame& src, const std::array<float, 3>& shift) {
    const std::size_t p0 = positions.size();
    positions.insert(positions.end(), src.positions.begin(), src.positions.end());
    for (std::size_t i = p0; i < positions.size(); ++i) positions[i] += shift[i % 3];
    colors.insert(colors.end(), src.colors.begin(), src.colors.end());
    radii.insert(radii.end(), src.radii.begin(), src.radii.end());
    for (MeshDraw m : src.meshes) {
      for (std::size_t i = 0; i < m.positions.size(); ++i) m.positions[i] += shift[i % 3];
      meshes.push_back(std::move(m));
    }
    for (TrailDraw t : src.trails) {
      for (std::size_t i = 0; i < t.points.size(); ++i) t.points[i] += shift[i % 3];
      trails.push_back(std::move(t));
    }
    for (SphereDraw s : src.spheres) {
      for (int k = 0; k < 3; ++k) s.center[k] += shift[k];
      spheres.push_back(s);
    }
    for (BoxDraw b : src.boxes) {
      for (int k = 0; k < 3; ++k) b.min[k] += shift[k], b.max[k] += shift[k];
      boxes.push_back(b);
    }
    for (PlaneDraw p : src.planes) {
      for (int k = 0; k < 3; ++k) p.center[k] += shift[k];
      planes.push_back(p);
    }
    for (ArrowDraw a : src.arrows) {
      for (int k = 0; k < 3; ++k) a.tail[k] += shift[k], a.tip[k] += shift[k];
      arrows.push_back(a);
    }
  }
  void clear() {
    positions.clear();
    colors.clear();
    radii.clear();
    meshes.clear();
    trails.clear();
    spheres.clear();
    boxes.clear();
    planes.clear();
    arrows.clear();
  }
};

}  // namespace partsim
