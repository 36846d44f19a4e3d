// mesh_pass.h — draws a Frame's triangle meshes (cloth; shaders/mesh.*.glsl) with smooth
// normals recomputed from the deformed positions every frame (area-weighted face normals summed
// per vertex, on the CPU in triangle order, so the result is deterministic) and two-sided
// lighting: back faces use the flipped normal and the mesh's backColor. No culling; depth
// tested and written, so meshes, spheres and the ground hide each other correctly.
// Usage: MeshPass pass; pass.draw(frame, camera, spec);  // target already bound
#pragma once

#include <cstddef>
#include <vector>

#include "core/frame.h"
#include "core/view.h"
#include "render/camera.h"
#include "render/gl_api.h"
#include "render/gl_buffer.h"
#include "render/gl_program.h"

namespace partsim {

// Throws RunError naming the frame and the mesh if a mesh's arrays are malformed (positions
// not xyz triples, indices not triples, an index past the last vertex).
void validateMeshes(const Frame& frame);

// Per-vertex normals of one mesh: for each vertex, the sum over its triangles of
// (b - a) x (c - a) (twice the area times the unit face normal), in triangle order; not
// normalised (a vertex of only degenerate triangles gets zero, and the shader falls back to
// the face normal). `out` gets 3 floats per vertex.
void accumulateNormals(const MeshDraw& mesh, std::vector<float>& out);

class MeshPass {
 public:
  MeshPass();
  ~MeshPass();
  MeshPass(const MeshPass&) = delete;
  MeshPass& operator=(const MeshPass&) = delete;

  // Draws every mesh with at least one triangle (validateMeshes() first).
  void draw(const Frame& frame, const Camera& camera, const RenderSpec& spec);

 private:
  GLProgram program_;
  GLuint vao_ = 0;
  StreamBuffer vertices_;  // interleaved position, normal (6 floats per vertex)
  StreamBuffer indices_;
  std::vector<float> interleaved_;
  std::vector<float> normals_;
};

}  // namespace partsim
