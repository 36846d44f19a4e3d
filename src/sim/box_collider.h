// box_collider.h — an axis-aligned box [min, max] as a collider (Witkin & Baraff's detect and
// respond, sim/collider.h), either a container (the legal side is the inside: particles in a
// tank) or a solid block (the legal side is the outside: a step, a table).
//
// Distance: the exact Euclidean signed distance to the box's surface (Quilez's box distance):
// with e_k = max(min_k - p_k, p_k - max_k), outside the box |max(e, 0)|, inside max_k e_k
// (minus the distance to the nearest face). A solid box takes it as is, a container its
// negative, so distance(p) >= 0 on the legal side everywhere and distance(p) - r is the gap of
// a sphere of radius r at p, edges and corners included; normalAt is its unit gradient.
//
// Point particles: a container is the intersection of six half-spaces meeting at right
// angles, so each axis is clamped on its own and every face a particle touches responds in
// the same call (corners and edges resolved at once, no repeated passes needed). A solid box
// tests the segment swept during the step (slab test, Kay & Kajiya 1986), so a fast particle
// cannot pass through a thin step; one that ends the step inside is put back on the face it
// entered through (keeping its motion along that face, as a plane does).
#pragma once

#include <array>
#include <string>

#include "sim/collider.h"

namespace partsim {

class BoxCollider final : public Collider {
 public:
  // min < max on every axis; inside: a container, otherwise a solid block.
  BoxCollider(std::array<double, 3> min, std::array<double, 3> max, bool inside, ContactParams c);
  std::string name() const override { return inside_ ? "box (container)" : "box (solid)"; }
  CollideCounts collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                             std::size_t begin, std::size_t end) const override;
  bool needsPrevious() const override { return !inside_; }
  bool oneSurface() const override { return false; }
  double distance(const double* p) const override;
  void normalAt(const double* p, double* n) const override;
  // A container: each face within `within` (the nearer of each axis' two; id 2·axis for the
  // min face, 2·axis + 1 for the max face). A solid box: the nearest surface point (default).
  int surfacesNear(const double* p, double within, SurfacePoint* out) const override;

 private:
  // The box's own signed distance: > 0 outside it, < 0 inside (whatever side is legal).
  double boxDistance(const double* p) const;
  // The unit outward gradient of boxDistance at p (on or inside the box: the outward
  // normal of the nearest face).
  void outwardNormal(const double* p, double* n) const;
  // The nearest face of a point on or inside the box: its axis and side (-1: min, +1: max).
  void nearestFace(const double* p, int& axis, int& side) const;
  void collideContainer(ParticleSystem& ps, double restSpeed, std::size_t i,
                        CollideCounts& out) const;
  void collideSolid(ParticleSystem& ps, const double* xPrev, double restSpeed, std::size_t i,
                    CollideCounts& out) const;
  // Swept test of a solid box: if the segment x0 -> x entered the box during the step, puts
  // x back on the face it entered through and returns that face's axis and side (else -1).
  int sweep(const double* x0, double* x, int& side) const;

  std::array<double, 3> lo_, hi_;
  bool inside_;
  ContactParams c_;
};

}  // namespace partsim
