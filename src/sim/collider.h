// collider.h — collisions as an add-on after the step (Witkin & Baraff): detect
// (legal side within ε, heading in: N·v < 0), respond (v' = (1 - friction) v_T - k_r v_N),
// and mark resting contact (on the surface with ~zero normal velocity) so derivEval
// cancels the inward normal force. The legal side of a plane is a half-space, so ending
// a step on the wrong side means the particle crossed: it is put back on the surface.
// Spheres use the path swept during the step, so a fast particle cannot pass through.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace partsim {

class ParticleSystem;

struct ContactParams {
  double restitution = 0.5;  // k_r in [0, 1]
  double friction = 0.0;     // tangential velocity loss in [0, 1]
};

class Collider {
 public:
  virtual ~Collider() = default;
  virtual std::string name() const = 0;
  // xPrev: positions at the start of the step (nullptr when not kept, see needsPrevious).
  // restSpeed: normal speeds below this end in resting contact instead of a bounce.
  // Returns how many particles it had to move back onto the surface.
  std::size_t collide(ParticleSystem& ps, const double* xPrev, double restSpeed);
  // The same for particles [begin, end) only (the World steps separable systems in blocks).
  virtual std::size_t collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                                   std::size_t begin, std::size_t end) = 0;
  virtual bool needsPrevious() const { return false; }
  // Signed distance of a point to the surface (>= 0 on the legal side).
  virtual double distance(const double* p) const = 0;

  double seconds = 0.0;
  long long contacts = 0;  // collision responses applied
};

class PlaneCollider final : public Collider {
 public:
  PlaneCollider(std::array<double, 3> point, std::array<double, 3> normal, ContactParams c);
  std::string name() const override { return "plane"; }
  std::size_t collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                           std::size_t begin, std::size_t end) override;
  double distance(const double* p) const override;

 private:
  std::size_t collideEach(ParticleSystem& ps, double restSpeed, std::size_t begin, std::size_t end);
  std::array<double, 3> p_, n_;  // n_ unit length
  ContactParams c_;
};

class SphereCollider final : public Collider {
 public:
  SphereCollider(std::array<double, 3> center, double radius, ContactParams c);
  std::string name() const override { return "sphere"; }
  std::size_t collideRange(ParticleSystem& ps, const double* xPrev, double restSpeed,
                           std::size_t begin, std::size_t end) override;
  bool needsPrevious() const override { return true; }
  double distance(const double* p) const override;

 private:
  std::array<double, 3> c_;
  double r_;
  ContactParams cp_;
};

}  // namespace partsim
