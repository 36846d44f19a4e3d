#include "sim/collider.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "sim/contact_kernels.h"
#include "sim/particle_system.h"

namespace partsim {
namespace {

constexpr std::size_t kGrain = parallel::kGrainParticles;

constexpr double kEpsilon = kSurfaceEpsilon;

// Records a resting contact of particle i with the surface of unit normal n. The first of the
// step (resting was 0) replaces what the last step left, and so does the same surface met
// again (a normal within about 0.8°, in another pass). Another surface goes to moreContacts
// (the first MoreContacts::kMax of them), where the scene has them; without them the latest
// surface is the one kept.
void addRestingContact(ParticleSystem& ps, std::size_t i, const double* n, double friction) {
  const auto same = [&](const float* m) {
    return m[0] * n[0] + m[1] * n[1] + m[2] * n[2] > 0.9999;
  };
  auto& first = ps.contact[i];
  ParticleState::MoreContacts* more = ps.moreContacts.empty() ? nullptr : &ps.moreContacts[i];
  if (more && ps.resting[i] && !same(first.normal)) {  // another surface in this step
    int slot = 0;
    while (slot < more->count && !same(more->normal[slot])) ++slot;
    if (slot == ParticleState::MoreContacts::kMax) return;  // more surfaces than kept
    if (slot == more->count) ++more->count;
    for (int k = 0; k < 3; ++k) more->normal[slot][k] = static_cast<float>(n[k]);
    more->friction[slot] = static_cast<float>(friction);
    return;
  }
  if (more && !ps.resting[i]) more->count = 0;
  ps.resting[i] = 1;
  for (int k = 0; k < 3; ++k) first.normal[k] = static_cast<float>(n[k]);
  first.friction = static_cast<float>(friction);
}

}  // namespace

// Response at a contact with unit normal n (pointing to the legal side): the lecture's
// v' = (1 - friction) v_T - k_r v_N when heading in. A contact whose outgoing normal speed
// would be below restSpeed comes to rest instead (normal velocity zeroed) and is marked
// resting, so derivEval applies the contact force and Coulomb friction from then on.
void respond(ParticleSystem& ps, std::size_t i, const double* n, const ContactParams& c,
             double restSpeed) {
  // Not an impact (v_N > -restSpeed): leaving, or touching with a normal speed no larger
  // than what the step's own rounding and gravity give. Resting contact: the normal velocity
  // is zeroed (if inward) and tangential motion is left to Coulomb friction in derivEval;
  // applying the per-impact friction loss here would brake a sliding particle every step.
  // An impact: v' = (1 - friction) v_T - k_r v_N (contact_kernels.h).
  double* v = &ps.v[3 * i];
  double vn, vt[3];
  if (!contact::responseVelocity(v, n, c, restSpeed, vn, vt)) return;
  addRestingContact(ps, i, n, c.friction);
  // Static friction held at the last force evaluation: the slow tangential drift left over
  // from the step is stopped too, so a particle at rest on a slope stays exactly put.
  contact::stopIfStuck(v, n, vn, vt, ps.sticking[i], ps.stickSpeed * ps.stickSpeed);
}

PlaneCollider::PlaneCollider(std::array<double, 3> point, std::array<double, 3> normal,
                             ContactParams c)
    : p_(point), c_(c) {
  const double len =
      std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  for (int k = 0; k < 3; ++k) n_[k] = normal[k] / len;
}

double PlaneCollider::distance(const double* q) const {
  return (q[0] - p_[0]) * n_[0] + (q[1] - p_[1]) * n_[1] + (q[2] - p_[2]) * n_[2];
}

int Collider::surfacesNear(const double* p, double within, SurfacePoint* out) const {
  out[0].distance = distance(p);
  if (!(out[0].distance <= within)) return 0;
  normalAt(p, out[0].normal);
  out[0].id = 0;
  return 1;
}

std::size_t Collider::collide(ParticleSystem& ps, const double* xPrev, double restSpeed) {
  // Each particle independently (parallel.h): only the counts are summed.
  const CollideCounts c = parallel::sumCounts<CollideCounts>(
      ps.count(), kGrain,
      [&](std::size_t b, std::size_t e) { return collideRange(ps, xPrev, restSpeed, b, e); });
  contacts += c.contacts;
  return c.moved;
}

CollideCounts PlaneCollider::collideRange(ParticleSystem& ps, const double*, double restSpeed,
                                          std::size_t begin, std::size_t end) const {
  CollideCounts c;
  constexpr std::size_t kGroup = 32;
  const double* xs = ps.x.data();
  const double p0 = p_[0], p1 = p_[1], p2 = p_[2], n0 = n_[0], n1 = n_[1], n2 = n_[2];
  double d[kGroup];
  for (std::size_t g = begin; g < end; g += kGroup) {
    // Most particles are clearly on the legal side: the group's distances (as distance()
    // computes them; this loop vectorises, a count folded into it does not), then a
    // branch-free test skips groups with none near the plane.
    const std::size_t m = std::min(end, g + kGroup) - g;
    const double* q = xs + 3 * g;
    for (std::size_t i = 0; i < m; ++i)
      d[i] = (q[3 * i] - p0) * n0 + (q[3 * i + 1] - p1) * n1 + (q[3 * i + 2] - p2) * n2;
    bool near = false;
    for (std::size_t i = 0; i < m; ++i) near |= !(d[i] >= kEpsilon);
    if (!near) continue;
    collideEach(ps, restSpeed, g, g + m, c);
  }
  return c;
}

void PlaneCollider::collideEach(ParticleSystem& ps, double restSpeed, std::size_t begin,
                                std::size_t end, CollideCounts& c) const {
  for (std::size_t i = begin; i < end; ++i) {
    double* x = &ps.x[3 * i];
    const double d = distance(x);
    if (d >= kEpsilon) continue;         // clearly on the legal side
    if (ps.invMass[i] == 0.0) continue;  // pinned particles are never moved
    if (d < 0.0) {
      for (int k = 0; k < 3; ++k) x[k] -= d * n_[k];  // crossed: back onto the surface
      c.moved += d < -kEpsilon;
    }
    respond(ps, i, n_.data(), c_, restSpeed);
    ++c.contacts;
  }
}

SphereCollider::SphereCollider(std::array<double, 3> center, double radius, ContactParams c)
    : c_(center), r_(radius), cp_(c) {}

double SphereCollider::distance(const double* q) const {
  const double d[3] = {q[0] - c_[0], q[1] - c_[1], q[2] - c_[2]};
  return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - r_;
}

void SphereCollider::normalAt(const double* p, double* n) const {
  const double r[3] = {p[0] - c_[0], p[1] - c_[1], p[2] - c_[2]};
  const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  for (int k = 0; k < 3; ++k) n[k] = len > 0.0 ? r[k] / len : (k == 1 ? 1.0 : 0.0);
}

CollideCounts SphereCollider::collideRange(ParticleSystem& ps, const double* xPrev,
                                           double restSpeed, std::size_t begin,
                                           std::size_t end) const {
  std::size_t moved = 0;
  long long hits = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (ps.invMass[i] == 0.0) continue;
    double* x = &ps.x[3 * i];
    bool hit = false;
    if (xPrev != nullptr) {
      // Swept test: did the segment xPrev -> x enter the sphere during the step? Then the
      // particle is put at the entry point, unless it ended inside close to it (within
      // about 25° seen from the centre): that one is projected radially below instead,
      // which keeps its motion along the surface. The entry point would lose it: a particle
      // sliding over the sphere, whose every other step dips in from just above the
      // surface, would stall there (and a cloth around it would stretch).
      const double* x0 = &xPrev[3 * i];
      const double s[3] = {x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]};
      const double m[3] = {x0[0] - c_[0], x0[1] - c_[1], x0[2] - c_[2]};
      const double a = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
      const double b = m[0] * s[0] + m[1] * s[1] + m[2] * s[2];
      const double cc = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - r_ * r_;
      const double disc = b * b - a * cc;
      if (a > 0.0 && cc > 0.0 && disc > 0.0) {
        const double u = (-b - std::sqrt(disc)) / a;  // first crossing of the surface
        double cosine = 0.0;  // (end - centre) · (entry - centre), over |end - centre| r
        for (int k = 0; k < 3; ++k) cosine += (x[k] - c_[k]) * (m[k] + u * s[k]);
        const double dEnd = distance(x);
        cosine /= std::max(1e-300, (dEnd + r_) * r_);
        const bool nearEntry = dEnd < 0.0 && cosine > 0.9;
        if (u >= 0.0 && u <= 1.0 && !nearEntry) {
          for (int k = 0; k < 3; ++k) x[k] = x0[k] + u * s[k];
          hit = true;
          ++moved;
        }
      } else if (a > 0.0 && cc <= 0.0 && cc > -2.0 * r_ * kEpsilon && b < 0.0) {
        // Started on the surface (where the last contact put it, within rounding) heading
        // in. A fast one passes right through in the step, so the test above (which needs a
        // start outside) must not skip it: unless the path stays near the start (within
        // ~25°, a slow particle sliding on, as above), it stops where it started.
        const double u2 = std::min(1.0, (-b + std::sqrt(std::max(0.0, disc))) / a);
        double cosine = 0.0;  // (leaving point - centre) · (start - centre) / (|..| r)
        double len2 = 0.0;
        for (int k = 0; k < 3; ++k) {
          const double q = m[k] + u2 * s[k];
          cosine += q * m[k];
          len2 += q * q;
        }
        cosine /= std::max(1e-300, std::sqrt(len2) * r_);
        if (cosine <= 0.9) {
          for (int k = 0; k < 3; ++k) x[k] = x0[k];
          hit = true;
          ++moved;
        }
      }
    }
    const double d = distance(x);
    if (!hit && d >= kEpsilon) continue;
    const double r[3] = {x[0] - c_[0], x[1] - c_[1], x[2] - c_[2]};
    const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double nrm[3] = {len > 0 ? r[0] / len : 0.0, len > 0 ? r[1] / len : 1.0,
                           len > 0 ? r[2] / len : 0.0};
    if (d < 0.0) {
      for (int k = 0; k < 3; ++k) x[k] = c_[k] + r_ * nrm[k];  // back onto the surface
      moved += d < -kEpsilon;
    }
    respond(ps, i, nrm, cp_, restSpeed);
    ++hits;
  }
  return {moved, hits};
}

}  // namespace partsim
