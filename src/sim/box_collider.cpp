#include "sim/box_collider.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/particle_system.h"

namespace partsim {

BoxCollider::BoxCollider(std::array<double, 3> min, std::array<double, 3> max, bool inside,
                         ContactParams c)
    : lo_(min), hi_(max), inside_(inside), c_(c) {}

double BoxCollider::boxDistance(const double* p) const {
  double outside2 = 0.0, inner = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double e = std::max(lo_[k] - p[k], p[k] - hi_[k]);  // > 0: outside this slab
    if (e > 0.0) outside2 += e * e;
    inner = std::max(inner, e);
  }
  return outside2 > 0.0 ? std::sqrt(outside2) : inner;
}

double BoxCollider::distance(const double* p) const {
  const double d = boxDistance(p);
  return inside_ ? -d : d;
}

void BoxCollider::nearestFace(const double* p, int& axis, int& side) const {
  double best = -std::numeric_limits<double>::infinity();
  axis = 1;
  side = 1;
  for (int k = 0; k < 3; ++k) {
    const double below = lo_[k] - p[k], above = p[k] - hi_[k];  // both <= 0 inside
    if (below > best) best = below, axis = k, side = -1;
    if (above > best) best = above, axis = k, side = 1;
  }
}

void BoxCollider::outwardNormal(const double* p, double* n) const {
  double e[3], len2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double below = lo_[k] - p[k], above = p[k] - hi_[k];
    e[k] = below > 0.0 ? -below : (above > 0.0 ? above : 0.0);  // signed gap outside the slab
    len2 += e[k] * e[k];
  }
  if (len2 > 0.0) {  // outside: the gradient of |max(e, 0)| points from the nearest box point
    const double len = std::sqrt(len2);
    for (int k = 0; k < 3; ++k) n[k] = e[k] / len;
    return;
  }
  int axis, side;
  nearestFace(p, axis, side);
  for (int k = 0; k < 3; ++k) n[k] = k == axis ? side : 0.0;
}

void BoxCollider::normalAt(const double* p, double* n) const {
  outwardNormal(p, n);
  if (inside_)
    for (int k = 0; k < 3; ++k) n[k] = -n[k];
}

int BoxCollider::surfacesNear(const double* p, double within, SurfacePoint* out) const {
  if (!inside_) return Collider::surfacesNear(p, within, out);
  int count = 0;
  for (int k = 0; k < 3; ++k) {
    const double below = p[k] - lo_[k], above = hi_[k] - p[k];  // distances to the two faces
    const bool minFace = below <= above;
    const double d = minFace ? below : above;
    if (!(d <= within)) continue;
    SurfacePoint& s = out[count++];
    s.distance = d;
    for (int a = 0; a < 3; ++a) s.normal[a] = a == k ? (minFace ? 1.0 : -1.0) : 0.0;
    s.id = 2 * k + (minFace ? 0 : 1);
  }
  return count;
}

CollideCounts BoxCollider::collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                                        std::size_t begin, std::size_t end) const {
  CollideCounts c;
  for (std::size_t i = begin; i < end; ++i) {
    if (ps.invMass[i] == 0.0) continue;  // pinned particles are never moved
    if (inside_)
      collideContainer(ps, restSpeed, i, c);
    else
      collideSolid(ps, xPrev, restSpeed, i, c);
  }
  return c;
}

void BoxCollider::collideContainer(ParticleSystem& ps, double restSpeed, std::size_t i,
                                   CollideCounts& out) const {
  // Six half-spaces at right angles: each face is a plane collider of its own, and clamping
  // one coordinate never moves the particle with respect to the other faces.
  double* x = &ps.x[3 * i];
  bool moved = false;
  for (int k = 0; k < 3; ++k) {
    for (const int side : {-1, 1}) {
      const double face = side < 0 ? lo_[k] : hi_[k];
      const double d = side < 0 ? x[k] - face : face - x[k];  // >= 0 inside
      if (d >= kSurfaceEpsilon) continue;
      if (d < 0.0) {
        x[k] = face;  // crossed: back onto the face
        moved = moved || d < -kSurfaceEpsilon;
      }
      double n[3] = {0.0, 0.0, 0.0};
      n[k] = -side;  // inwards
      respond(ps, i, n, c_, restSpeed);
      ++out.contacts;
    }
  }
  out.moved += moved;
}

int BoxCollider::sweep(const double* x0, double* x, int& side) const {
  // Slab test: the segment x0 + u s, u in [0, 1], is inside slab k for u in [t1_k, t2_k]; it
  // is in the box for u in [max t1, min t2] when that is not empty, and enters it through the
  // face of the slab whose t1 is largest.
  const double s[3] = {x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]};
  double enter = -std::numeric_limits<double>::infinity();
  double leave = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (s[k] == 0.0) {
      if (x0[k] < lo_[k] || x0[k] > hi_[k]) return -1;  // parallel to the slab, outside it
      continue;
    }
    double t1 = (lo_[k] - x0[k]) / s[k], t2 = (hi_[k] - x0[k]) / s[k];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > enter) enter = t1, axis = k;
    leave = std::min(leave, t2);
  }
  if (axis < 0 || !(enter >= 0.0 && enter <= 1.0 && enter <= leave)) return -1;
  // Only a path that goes into the box counts: one along a face or over an edge (a particle
  // resting on or sliding over the top) touches it without entering.
  const double mid = 0.5 * (enter + std::min(leave, 1.0));
  const double m[3] = {x0[0] + mid * s[0], x0[1] + mid * s[1], x0[2] + mid * s[2]};
  if (!(boxDistance(m) < -kSurfaceEpsilon)) return -1;
  side = s[axis] > 0.0 ? -1 : 1;  // moving up the axis it meets the min face
  const double face = side < 0 ? lo_[axis] : hi_[axis];
  if (boxDistance(x) >= 0.0)  // went through (over an edge, or a thin box): stop at the entry
    for (int k = 0; k < 3; ++k) x[k] = x0[k] + enter * s[k];
  x[axis] = face;  // ended inside: onto the entry face, keeping the motion along it
  return axis;
}

void BoxCollider::collideSolid(ParticleSystem& ps, const double* xPrev, double restSpeed,
                               std::size_t i, CollideCounts& out) const {
  double* x = &ps.x[3 * i];
  double n[3] = {0.0, 0.0, 0.0};
  int side = 0;
  const int axis = xPrev != nullptr ? sweep(&xPrev[3 * i], x, side) : -1;
  if (axis >= 0) {
    n[axis] = side;
    ++out.moved;
  } else {
    const double d = boxDistance(x);
    if (d >= kSurfaceEpsilon) return;  // clearly outside
    if (d < 0.0) {  // inside without a swept entry (no start position, or started inside)
      int face = 0;
      nearestFace(x, face, side);
      x[face] = side < 0 ? lo_[face] : hi_[face];
      out.moved += d < -kSurfaceEpsilon;
    }
    outwardNormal(x, n);
  }
  respond(ps, i, n, c_, restSpeed);
  ++out.contacts;
}

}  // namespace partsim
