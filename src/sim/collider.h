// collider.h — collisions as an add-on after the step (Witkin & Baraff): detect
// (legal side within ε, heading in: N·v < 0), respond (v' = (1 - friction) v_T - k_r v_N),
// and mark resting contact (on the surface with ~zero normal velocity) so derivEval
// cancels the inward normal force. The legal side of a plane is a half-space, so ending
// a step on the wrong side means the particle crossed: it is put back on the surface.
// Spheres and solid boxes use the path swept during the step, so a fast particle cannot pass
// through. Box colliders (axis-aligned; a container or a solid block) are in box_collider.h.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sim/params.h"

namespace partsim {

class ParticleSystem;

// "On the surface" tolerance, metres: a particle closer than this to a collider is in contact.
inline constexpr double kSurfaceEpsilon = 1e-9;

// The response at a contact of particle i with unit normal n (pointing to the legal side), for
// every collider type: the lecture's v' = (1 - friction) v_T - k_r v_N when heading in, or
// resting contact (ParticleState::resting, contact) when the outgoing normal speed would be
// below restSpeed.
void respond(ParticleSystem& ps, std::size_t i, const double* n, const ContactParams& c,
             double restSpeed);

// What a range of particles did in a collision pass: moved back, responses applied. A
// particle counts as moved when it was more than kSurfaceEpsilon on the wrong side: one
// closer than that is on the surface (it is still put exactly on it), so the World's corner
// passes do not repeat for the rounding of a projection onto a curved surface.
struct CollideCounts {
  std::size_t moved = 0;
  long long contacts = 0;
  friend CollideCounts operator+(CollideCounts a, const CollideCounts& b) {
    return {a.moved + b.moved, a.contacts + b.contacts};
  }
};

// A surface of a collider near a point (Collider::surfacesNear): its signed distance (>= 0
// on the legal side), its unit normal towards the legal side, and which of the collider's
// surfaces it is.
struct SurfacePoint {
  double distance = 0.0;
  double normal[3] = {0, 0, 0};
  int id = 0;  // 0 .. kMaxSurfaceIds - 1
};

class Collider {
 public:
  static constexpr int kMaxSurfaces = 3;    // a point is near at most 3 surfaces (a corner)
  static constexpr int kMaxSurfaceIds = 8;  // ids of a collider's surfaces
  virtual ~Collider() = default;
  virtual std::string name() const = 0;
  // xPrev: positions at the start of the step (nullptr when not kept, see needsPrevious).
  // restSpeed: normal speeds below this end in resting contact instead of a bounce.
  // Returns how many particles it had to move back onto the surface (CollideCounts). Each particle
  // is independent: collideRange over parallel ranges (parallel.h), counts summed into contacts.
  std::size_t collide(ParticleSystem& ps, const double* xPrev, double restSpeed);
  // The same for particles [begin, end) only (the World steps separable systems in blocks,
  // possibly on several threads at once: it touches only those particles and no member).
  virtual CollideCounts collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                                     std::size_t begin, std::size_t end) const = 0;
  virtual bool needsPrevious() const { return false; }
  // Signed distance of a point to the surface (>= 0 on the legal side).
  virtual double distance(const double* p) const = 0;
  // Unit normal (towards the legal side) of the surface point nearest to p, into n.
  virtual void normalAt(const double* p, double* n) const = 0;
  // A plane: an implicit step can hold particles on it exactly with one linear constraint
  // each (ParticleSystem::constrainCrossings). A curved surface is left to the collision
  // pass: its tangent plane leaves a particle sliding along it above the surface, off
  // contact, and tried on the cloth-on-ball scene that made the sliding cloth's energy jump
  // by up to two thirds within ten steps (see README, "The physics").
  virtual bool planar() const { return false; }
  // Whether a particle touches at most one surface of it at a time (a plane, a sphere); a
  // box's faces meet at edges and corners, where a particle rests on several at once.
  virtual bool oneSurface() const { return true; }
  // The surfaces of the collider within `within` of p (distance <= within), at most
  // kMaxSurfaces, into out; returns how many. The default is the nearest surface
  // (distance, normalAt; id 0): right for a plane, a sphere and any convex solid, which a
  // sphere touches at one point. A container's faces meet at concave edges and corners,
  // where a ball touches two or three at once: it lists each (the particle contacts,
  // sim/particle_contacts.h, make one contact per surface).
  virtual int surfacesNear(const double* p, double within, SurfacePoint* out) const;

  double seconds = 0.0;
  long long contacts = 0;  // collision responses applied
};

class PlaneCollider final : public Collider {
 public:
  PlaneCollider(std::array<double, 3> point, std::array<double, 3> normal, ContactParams c);
  std::string name() const override { return "plane"; }
  CollideCounts collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                             std::size_t begin, std::size_t end) const override;
  double distance(const double* p) const override;
  void normalAt(const double*, double* n) const override {
    for (int k = 0; k < 3; ++k) n[k] = n_[k];
  }
  bool planar() const override { return true; }
  // The plane's point, unit normal and contact settings (for the fast layer's pass,
  // sim/fast/resting_contact.h).
  const std::array<double, 3>& point() const { return p_; }
  const std::array<double, 3>& normal() const { return n_; }
  const ContactParams& contactParams() const { return c_; }

 private:
  void collideEach(ParticleSystem& ps, double restSpeed, std::size_t begin, std::size_t end,
                   CollideCounts& out) const;
  std::array<double, 3> p_, n_;  // n_ unit length
  ContactParams c_;
};

class SphereCollider final : public Collider {
 public:
  SphereCollider(std::array<double, 3> center, double radius, ContactParams c);
  std::string name() const override { return "sphere"; }
  CollideCounts collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                             std::size_t begin, std::size_t end) const override;
  bool needsPrevious() const override { return true; }
  double distance(const double* p) const override;
  void normalAt(const double* p, double* n) const override;

 private:
  std::array<double, 3> c_;
  double r_;
  ContactParams cp_;
};

}  // namespace partsim
