// test_particle_shapes.cpp — [[particles]] shape = box | sphere | disc | ring and
// angular_velocity: positions lie in the shape and are uniform in it (the fraction inside
// half the radius against the closed form, 1/8 for a ball, 1/4 for a disc, within 5 sigma),
// velocities are the rigid rotation w x (x - c) exactly, a box without the new keys places
// the same particles as before, and each bad key is an error naming file:line:column, the
// table and the key.
#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

using namespace partsim;
using namespace testutil;

namespace {

constexpr int kCount = 20000;

std::unique_ptr<World> blockWorld(const std::string& keys, int count = kCount) {
  return worldOf(kHead + "[[particles]]\ncount = " + std::to_string(count) + "\n" + keys);
}

double distance(const double* x, const std::array<double, 3>& c) {
  return std::hypot(x[0] - c[0], x[1] - c[1], x[2] - c[2]);
}

// |fraction - p| within 5 binomial standard deviations of kCount draws.
void expectFraction(int inside, double p, const char* what) {
  const double sigma = std::sqrt(p * (1 - p) / kCount);
  EXPECT_NEAR(static_cast<double>(inside) / kCount, p, 5 * sigma) << what;
}

}  // namespace

TEST(ParticleShapes, SphereFillsTheBallUniformly) {
  const std::array<double, 3> c{1.0, 2.0, -0.5};
  const auto w = blockWorld("shape = \"sphere\"\ncenter = [1.0, 2.0, -0.5]\nouter_radius = 0.8\n");
  const ParticleSystem& ps = w->particles;
  ASSERT_EQ(ps.count(), static_cast<std::size_t>(kCount));
  int inner = 0;
  double mean[3] = {0, 0, 0};
  for (std::size_t i = 0; i < ps.count(); ++i) {
    const double d = distance(&ps.x[3 * i], c);
    ASSERT_LE(d, 0.8 * (1 + 1e-12));
    inner += d < 0.4;
    for (int k = 0; k < 3; ++k) mean[k] += ps.x[3 * i + k] / kCount;
  }
  expectFraction(inner, 1.0 / 8.0, "ball: (1/2)^3 of the volume");
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mean[k], c[k], 0.02) << k;
  // A shell: inner_radius = outer_radius puts every particle on the sphere.
  const auto shell = blockWorld(
      "shape = \"sphere\"\ncenter = [1.0, 2.0, -0.5]\nouter_radius = 0.8\ninner_radius = 0.8\n",
      500);
  for (std::size_t i = 0; i < shell->particles.count(); ++i)
    EXPECT_NEAR(distance(&shell->particles.x[3 * i], c), 0.8, 1e-12);
}

TEST(ParticleShapes, DiscLiesInItsPlaneUniformlyAndRingInItsAnnulus) {
  // A tilted disc: normal (1, 1, 0)/sqrt 2, thickness 0.1.
  const std::array<double, 3> c{0.0, 1.0, 0.0};
  const double n[3] = {1 / std::sqrt(2.0), 1 / std::sqrt(2.0), 0.0};
  const auto w = blockWorld(
      "shape = \"disc\"\ncenter = [0.0, 1.0, 0.0]\nouter_radius = 2.0\nnormal = [1.0, 1.0, 0.0]\n"
      "thickness = 0.1\n");
  const ParticleSystem& ps = w->particles;
  int inner = 0;
  double maxOff = 0;
  for (std::size_t i = 0; i < ps.count(); ++i) {
    const double* x = &ps.x[3 * i];
    const double along = (x[0] - c[0]) * n[0] + (x[1] - c[1]) * n[1] + (x[2] - c[2]) * n[2];
    ASSERT_LE(std::abs(along), 0.05 + 1e-12);
    maxOff = std::max(maxOff, std::abs(along));
    const double d = distance(x, c);
    const double inPlane = std::sqrt(std::max(0.0, d * d - along * along));
    ASSERT_LE(inPlane, 2.0 * (1 + 1e-12));
    inner += inPlane < 1.0;
  }
  EXPECT_GT(maxOff, 0.045);  // the thickness is used
  expectFraction(inner, 1.0 / 4.0, "disc: (1/2)^2 of the area");
  // A ring between 1.5 and 2: the fraction inside 1.75 is (1.75² - 1.5²) / (2² - 1.5²).
  const auto ring = blockWorld(
      "shape = \"ring\"\ncenter = [0.0, 1.0, 0.0]\nouter_radius = 2.0\ninner_radius = 1.5\n");
  int below = 0;
  for (std::size_t i = 0; i < ring->particles.count(); ++i) {
    const double* x = &ring->particles.x[3 * i];
    EXPECT_NEAR(x[1], 1.0, 1e-12);  // default normal (0, 1, 0), no thickness
    const double d = distance(x, c);
    ASSERT_GE(d, 1.5 * (1 - 1e-12));
    ASSERT_LE(d, 2.0 * (1 + 1e-12));
    below += d < 1.75;
  }
  expectFraction(below, (1.75 * 1.75 - 2.25) / (4.0 - 2.25), "ring annulus");
  // A ring without inner_radius is the circle of outer_radius.
  const auto circle = blockWorld("shape = \"ring\"\nouter_radius = 0.5\n", 200);
  for (std::size_t i = 0; i < circle->particles.count(); ++i)
    EXPECT_NEAR(distance(&circle->particles.x[3 * i], {0.0, 1.0, 0.0}), 0.5, 1e-12);
}

TEST(ParticleShapes, AngularVelocityIsARigidRotationAboutTheCentre) {
  const auto w = blockWorld(
      "shape = \"disc\"\ncenter = [0.5, 1.0, 0.0]\nouter_radius = 1.0\n"
      "angular_velocity = [0.0, 2.0, 0.0]\nvelocity = [0.0, 0.0, 0.3]\n",
      1000);
  const ParticleSystem& ps = w->particles;
  double lz = 0, i2 = 0;  // angular momentum about the axis and moment of inertia (per mass)
  for (std::size_t i = 0; i < ps.count(); ++i) {
    const double rx = ps.x[3 * i] - 0.5, rz = ps.x[3 * i + 2];
    // w x r with w = (0, 2, 0): (2 rz, 0, -2 rx), plus the common velocity.
    EXPECT_NEAR(ps.v[3 * i + 0], 2 * rz, 1e-12);
    EXPECT_NEAR(ps.v[3 * i + 1], 0.0, 1e-12);
    EXPECT_NEAR(ps.v[3 * i + 2], -2 * rx + 0.3, 1e-12);
    lz += rz * ps.v[3 * i] - rx * (ps.v[3 * i + 2] - 0.3);
    i2 += rx * rx + rz * rz;
  }
  EXPECT_NEAR(lz / i2, 2.0, 1e-12);  // L = I w for a rigid rotation
  // A box rotates about its centre.
  const auto box = blockWorld(
      "min = [0.0, 0.0, 0.0]\nmax = [2.0, 2.0, 2.0]\nangular_velocity = [0.0, 0.0, 1.0]\n", 100);
  for (std::size_t i = 0; i < box->particles.count(); ++i) {
    const double* x = &box->particles.x[3 * i];
    EXPECT_NEAR(box->particles.v[3 * i + 0], -(x[1] - 1.0), 1e-12);
    EXPECT_NEAR(box->particles.v[3 * i + 1], x[0] - 1.0, 1e-12);
  }
}

TEST(ParticleShapes, ABoxWithoutTheNewKeysPlacesTheSameParticles) {
  const std::string keys =
      "min = [-1.0, 0.0, -1.0]\nmax = [1.0, 2.0, 1.0]\nvelocity_jitter = 0.5\n";
  const auto plain = blockWorld(keys, 300);
  const auto named =
      blockWorld(keys + "shape = \"box\"\nangular_velocity = [0.0, 0.0, 0.0]\n", 300);
  EXPECT_EQ(plain->particles.x, named->particles.x);
  EXPECT_EQ(plain->particles.v, named->particles.v);
}

TEST(ParticleShapes, BadShapesAndKeysAreErrorsNamingTheKey) {
  const std::string head = kHead + "[[particles]]\ncount = 10\n";
  EXPECT_CONTAINS(errorOf(head + "shape = \"cube\"\n"), "bad.toml:5:9: [[particles]] shape");
  EXPECT_CONTAINS(errorOf(head + "shape = \"sphere\"\nmin = [0.0, 0.0, 0.0]\n"),
                  "[[particles]] min: does not apply to shape = \"sphere\"");
  EXPECT_CONTAINS(errorOf(head + "shape = \"sphere\"\nnormal = [0.0, 0.0, 1.0]\n"),
                  "[[particles]] normal: does not apply to shape = \"sphere\"");
  EXPECT_CONTAINS(errorOf(head + "outer_radius = 2.0\n"),
                  "[[particles]] outer_radius: does not apply to shape = \"box\"");
  EXPECT_CONTAINS(errorOf(head + "shape = \"disc\"\nouter_radius = 0.0\n"),
                  "[[particles]] outer_radius");
  EXPECT_CONTAINS(errorOf(head + "shape = \"ring\"\nouter_radius = 1.0\ninner_radius = 2.0\n"),
                  "'inner_radius' must not exceed 'outer_radius'");
  EXPECT_CONTAINS(errorOf(head + "shape = \"disc\"\nnormal = [0.0, 0.0, 0.0]\n"),
                  "[[particles]] normal: expected a non-zero direction");
  EXPECT_CONTAINS(errorOf(head + "shape = \"disc\"\nthickness = -1.0\n"),
                  "[[particles]] thickness");
  EXPECT_CONTAINS(errorOf(head + "angular_velocity = [1.0, 2.0]\n"),
                  "[[particles]] angular_velocity");
}
