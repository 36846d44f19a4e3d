// contact_scene_text.h — scene text for the particle contact tests (test_particle_contacts,
// test_stability_contacts): numbers with all their digits, [x, y, z], a [[particle]] ball,
// a plane [[collider]], a [collisions] table and gravity.
#pragma once

#include <array>
#include <cstdio>
#include <string>

namespace contacttext {

using V3 = std::array<double, 3>;

inline std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
inline std::string vec(const V3& v) {
  std::string s = "[";  // appended piece by piece (GCC 12 misreads a chain of + here: -Wrestrict)
  for (int k = 0; k < 3; ++k) s.append(num(v[k])).append(k < 2 ? ", " : "]");
  return s;
}
inline std::string ball(const V3& x, const V3& v, double m, double r) {
  return "[[particle]]\nposition = " + vec(x) + "\nvelocity = " + vec(v) + "\nmass = " + num(m) +
         "\nradius = " + num(r) + "\n";
}
// A plane through p with normal n (default: the ground, y = 0).
inline std::string plane(double e, double mu, const V3& p = {0, 0, 0}, const V3& n = {0, 1, 0}) {
  return "[[collider]]\ntype = \"plane\"\npoint = " + vec(p) + "\nnormal = " + vec(n) +
         "\nrestitution = " + num(e) + "\nfriction = " + num(mu) + "\n";
}
inline std::string collisions(double e, double mu, int iterations = 10) {
  return "[collisions]\nparticles = true\nrestitution = " + num(e) + "\nfriction = " + num(mu) +
         "\niterations = " + std::to_string(iterations) + "\n";
}
inline std::string solver(const std::string& integrator, double dt) {
  return "[solver]\nintegrator = \"" + integrator + "\"\ndt = " + num(dt) + "\n";
}
inline const std::string kGravity = "[[force]]\ntype = \"gravity\"\n";

}  // namespace contacttext
