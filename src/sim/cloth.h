// cloth.h — a mass-spring cloth: a rectangular grid of nu × nv particles at
// origin + s·u + t·v (s, t in [0, 1]) joined by three kinds of damped springs (Provot 1995,
// as in Baraff & Witkin 1998): structural (grid neighbours), shear (both diagonals of a
// cell), bend (two apart along a row or column). buildCloth() appends the particles and
// returns the springs and the triangles; the World keeps a ClothMesh to export each frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/forces/spring.h"
#include "sim/params.h"

namespace partsim {

class ParticleSystem;

struct ClothBuild {
  std::size_t first = 0, count = 0;  // the particles [first, first + count)
  std::vector<SpringDef> structural, shear, bend;
  // 3 per triangle, cloth-local vertex indices (j·nu + i), counter-clockwise seen from the
  // side u × v points to: the front of the cloth.
  std::vector<std::uint32_t> triangles;
};

// Appends the nu·nv particles (particle first + j·nu + i at grid (i, j)) with rest lengths
// equal to the initial distances. Springs of a kind whose ks and kd are both 0 are left out.
ClothBuild buildCloth(ParticleSystem& ps, const ClothParams& p);

// The named pin sets ("corners", "top-edge", ...), for the scene format and its messages.
const std::vector<std::string>& clothPinSetNames();
// Appends the grid coordinates of the named set; false if the name is unknown.
bool clothPinSet(const std::string& name, int nu, int nv, std::vector<GridCoord>& out);

// What the World keeps per cloth to export a MeshDraw each frame.
struct ClothMesh {
  std::size_t first = 0, count = 0;      // particle index range (permanent particles)
  std::vector<std::uint32_t> triangles;  // cloth-local indices
  std::array<float, 3> frontColor{0.8f, 0.2f, 0.2f}, backColor{0.6f, 0.15f, 0.15f};
  bool showParticles = false;  // also draw the particles as spheres
};

}  // namespace partsim
