// plane_distance.h — PlaneCollider::distance (sim/collider.cpp) inline, with the same
// expression in the same order (so the same bits), for the particle contacts' detection of
// colliders (ParticleContacts::findStatic), which asks every plane about every particle in
// every step: no virtual call for the common answer "too far".
#pragma once

#include "sim/collider.h"

namespace partsim::fast {

inline double planeDistance(const PlaneCollider& plane, const double* q) {
  const auto &p = plane.point(), &n = plane.normal();
  return (q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1] + (q[2] - p[2]) * n[2];
}

}  // namespace partsim::fast
