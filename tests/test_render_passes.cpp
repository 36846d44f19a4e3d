// render passes: the optional layers of a Frame — meshes (smooth normals, two-sided lighting,
// depth against spheres), trails (ribbons along the projected path, fading with age), sphere
// colliders (projected size), box and plane colliders (opaque: hiding what is behind, lit per
// face, shadowed; translucent: letting it show, outlined; pixels changed only within their
// outline), contact shadows (under low objects, not high ones) — and that a
// frame runs only the passes it needs (pass statistics), deterministically.
#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.h"
#include "render/mesh_pass.h"
#include "render/renderer.h"
#include "render_test_helpers.h"
#include "test_helpers.h"

namespace partsim {
namespace {

CameraSpec frontCamera() { return camera({0.0f, 0.0f, 5.0f}, {0.0f, 0.0f, 0.0f}); }

void addCollider(Frame& f, glm::vec3 c, glm::vec3 color, float radius) {
  SphereDraw s;
  s.center = {c.x, c.y, c.z};
  s.color = {color.x, color.y, color.z};
  s.radius = radius;
  f.spheres.push_back(s);
}

// A square of side 2 * half in the plane z = z0, counter-clockwise (front) seen from +z.
MeshDraw quad(float z0, float half, glm::vec3 front, glm::vec3 back) {
  MeshDraw m;
  m.positions = {-half, -half, z0, half, -half, z0, half, half, z0, -half, half, z0};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.frontColor = {front.x, front.y, front.z};
  m.backColor = {back.x, back.y, back.z};
  return m;
}

// A tent: a ridge along z at height 1, its two faces sloping down to x = -1 and x = +1.
MeshDraw tent(glm::vec3 color) {
  MeshDraw m;
  m.positions = {0,  1, -1, 0,  1, 1,   // ridge: 0, 1
                 -1, 0, -1, -1, 0, 1,   // left base: 2, 3
                 1,  0, -1, 1,  0, 1};  // right base: 4, 5
  m.indices = {0, 2, 3, 0, 3, 1,        // left face, normal (-1, 1, 0)
               0, 5, 4, 0, 1, 5};       // right face, normal (1, 1, 0)
  m.frontColor = m.backColor = {color.x, color.y, color.z};
  return m;
}

int brightness(const std::uint8_t* p) { return p[0] + p[1] + p[2]; }

int bg(float channel) { return static_cast<int>(std::lround(channel * 255.0f)); }
bool isBackground(const std::uint8_t* p) {
  const RenderSpec defaults;
  for (int c = 0; c < 3; ++c)
    if (std::abs(p[c] - bg(defaults.background[static_cast<std::size_t>(c)])) > 2) return false;
  return true;
}

const std::uint8_t* at(const Image& img, glm::vec2 p) {
  return img.pixel(static_cast<int>(p.x), static_cast<int>(p.y));
}

PassStats stat(const Renderer& r, const std::string& name) {
  for (const PassStats& s : r.passStats())
    if (s.name == name) return s;
  ADD_FAILURE() << "no pass named " << name;
  return {};
}

// ---- meshes -------------------------------------------------------------------------------

TEST(MeshPass, FacingQuadShowsItsFrontColourAndFromBehindItsBackColour) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  Frame f;
  f.meshes.push_back(quad(0.0f, 1.0f, kGreen, kBlue));
  const CameraSpec front = frontCamera();
  const CameraSpec behind = camera({0.0f, 0.0f, -5.0f}, {0.0f, 0.0f, 0.0f});

  spec.lightDir = {0.0f, 0.0f, 1.0f};  // lights the front face head-on
  const Image lit = renderOnce(spec, front, f);
  const Image backUnlit = renderOnce(spec, behind, f);
  spec.lightDir = {0.0f, 0.0f, -1.0f};
  const Image unlit = renderOnce(spec, front, f);
  const Image backLit = renderOnce(spec, behind, f);

  EXPECT_TRUE(isGreen(lit.pixel(80, 60)));
  EXPECT_TRUE(isGreen(unlit.pixel(80, 60)));
  EXPECT_TRUE(isBlue(backLit.pixel(80, 60)));
  EXPECT_TRUE(isBlue(backUnlit.pixel(80, 60)));
  // Lit head-on a face is far brighter than by ambient light alone, on either side: the back
  // face is lit with the flipped normal.
  EXPECT_GT(lit.pixel(80, 60)[1], unlit.pixel(80, 60)[1] + 100);
  EXPECT_GT(backLit.pixel(80, 60)[2], backUnlit.pixel(80, 60)[2] + 100);
  EXPECT_GT(lit.pixel(80, 60)[1], 200);  // green 1.0 x (ambient + diffuse) + highlight
  // Only the quad was drawn: 2 m wide at 5 m, about 2 / (2 * 5 * tan 22.5°) of the height.
  const float edge = projectToImage(front, 160, 120, {1.0f, 0.0f, 0.0f}).x;
  EXPECT_TRUE(isGreen(lit.pixel(static_cast<int>(edge) - 2, 60)));
  EXPECT_TRUE(isBackground(lit.pixel(static_cast<int>(edge) + 2, 60)));
}

TEST(MeshPass, SpheresAndMeshesHideEachOtherByDepth) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const CameraSpec cam = frontCamera();
  // Mesh behind a particle and behind a sphere collider.
  Frame behind;
  behind.meshes.push_back(quad(-1.0f, 1.5f, kGreen, kGreen));
  addParticle(behind, {-0.5f, 0.0f, 0.5f}, kRed, 0.3f);
  addCollider(behind, {0.6f, 0.0f, 0.5f}, kBlue, 0.3f);
  const Image a = renderOnce(spec, cam, behind);
  EXPECT_TRUE(isRed(at(a, projectToImage(cam, 160, 120, {-0.5f, 0.0f, 0.5f}))));
  EXPECT_TRUE(isBlue(at(a, projectToImage(cam, 160, 120, {0.6f, 0.0f, 0.5f}))));
  EXPECT_TRUE(isGreen(at(a, projectToImage(cam, 160, 120, {0.0f, 1.0f, -1.0f}))));

  // The same mesh in front of them hides them both.
  Frame inFront = behind;
  inFront.meshes[0] = quad(1.0f, 1.5f, kGreen, kGreen);
  const Image b = renderOnce(spec, cam, inFront);
  EXPECT_TRUE(isGreen(at(b, projectToImage(cam, 160, 120, {-0.5f, 0.0f, 1.0f}))));
  EXPECT_TRUE(isGreen(at(b, projectToImage(cam, 160, 120, {0.6f, 0.0f, 1.0f}))));

  // A mesh cutting through a sphere: the sphere's front cap shows, the mesh around it.
  Frame through;
  through.meshes.push_back(quad(0.0f, 1.5f, kGreen, kGreen));
  addParticle(through, {0.0f, 0.0f, 0.0f}, kRed, 0.5f);
  const Image c = renderOnce(spec, cam, through);
  EXPECT_TRUE(isRed(c.pixel(80, 60)));
  EXPECT_TRUE(isGreen(at(c, projectToImage(cam, 160, 120, {0.9f, 0.0f, 0.0f}))));
}

TEST(MeshPass, NormalsAreAreaWeightedSumsOfFaceNormals) {
  const MeshDraw m = tent(kGreen);
  std::vector<float> n;
  accumulateNormals(m, n);
  ASSERT_EQ(n.size(), 18u);
  // Each face triangle contributes (b - a) x (c - a) = (±2, 2, 0); the ridge averages them.
  // Vertex 0 is in all four triangles, vertex 1 in two; vertex 2 in one left triangle,
  // vertex 3 in two; vertex 4 in one right triangle, vertex 5 in two.
  const float expected[18] = {0, 8, 0, 0, 4, 0, -2, 2, 0, -4, 4, 0, 2, 2, 0, 4, 4, 0};
  for (int i = 0; i < 18; ++i) {
    EXPECT_FLOAT_EQ(n[static_cast<std::size_t>(i)], expected[i]) << "component " << i;
  }
  // A vertex in no triangle (or only degenerate ones) gets zero.
  MeshDraw flat = m;
  flat.positions.insert(flat.positions.end(), {5, 5, 5});
  accumulateNormals(flat, n);
  EXPECT_EQ(n[18], 0.0f);
  EXPECT_EQ(n[19], 0.0f);
  EXPECT_EQ(n[20], 0.0f);
}

TEST(MeshPass, BentMeshShowsTwoShadesJoinedSmoothlyAtTheRidge) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  spec.lightDir = {-0.8f, 1.0f, 0.3f};  // from the left: the left face is brighter
  const CameraSpec cam = camera({0.0f, 2.0f, 5.0f}, {0.0f, 0.5f, 0.0f});
  Frame f;
  f.meshes.push_back(tent({0.8f, 0.8f, 0.8f}));
  const Image img = renderOnce(spec, cam, f);
  const int leftBase = brightness(at(img, projectToImage(cam, 160, 120, {-0.85f, 0.15f, 0.3f})));
  const int rightBase = brightness(at(img, projectToImage(cam, 160, 120, {0.85f, 0.15f, 0.3f})));
  const int leftRidge = brightness(at(img, projectToImage(cam, 160, 120, {-0.1f, 0.9f, 0.3f})));
  const int rightRidge = brightness(at(img, projectToImage(cam, 160, 120, {0.1f, 0.9f, 0.3f})));
  EXPECT_GT(leftBase, rightBase + 90) << "two faces, two shades";
  // Smooth normals: both faces approach the ridge's shared normal, so near the ridge their
  // shades nearly agree (flat face normals would keep the full difference up to the ridge).
  EXPECT_LT(std::abs(leftRidge - rightRidge), (leftBase - rightBase) / 3)
      << leftRidge << " vs " << rightRidge;
  EXPECT_GT(leftBase, leftRidge) << "the shade varies across a face";
}

TEST(MeshPass, MalformedMeshesAreRunErrorsBeforeAnythingIsDrawn) {
  Renderer r(smallSpec(), CameraSpec{});
  Frame f;
  f.meshes.push_back(quad(0.0f, 1.0f, kGreen, kBlue));
  f.meshes[0].indices[4] = 4;  // only 4 vertices
  EXPECT_THROW(r.render(f), RunError);
  f.meshes[0] = quad(0.0f, 1.0f, kGreen, kBlue);
  f.meshes[0].indices.pop_back();
  EXPECT_THROW(r.render(f), RunError);
  f.meshes[0] = quad(0.0f, 1.0f, kGreen, kBlue);
  f.meshes[0].positions.pop_back();
  EXPECT_THROW(r.render(f), RunError);
  EXPECT_EQ(stat(r, "meshes").frames, 0);
  EXPECT_EQ(stat(r, "ground").frames, 0);
}

// ---- trails -------------------------------------------------------------------------------

// One trail of `n` points from a to b, oldest first, in one colour.
TrailDraw straightTrail(glm::vec3 a, glm::vec3 b, int n, glm::vec3 color, float width) {
  TrailDraw t;
  t.width = width;
  t.offsets = {0, static_cast<std::uint32_t>(n)};
  for (int i = 0; i < n; ++i) {
    const glm::vec3 p = a + (b - a) * (float(i) / float(n - 1));
    t.points.insert(t.points.end(), {p.x, p.y, p.z});
    t.colors.insert(t.colors.end(), {color.x, color.y, color.z});
  }
  return t;
}

TEST(TrailPass, RibbonLiesAlongTheProjectedLineAndFadesTowardsItsOldestEnd) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const CameraSpec cam = camera({0.0f, 1.0f, 5.0f}, {0.0f, 0.0f, 0.0f});
  // From the left-back to the right-front, so the line is slanted on screen.
  const glm::vec3 a(-1.6f, -0.5f, -1.0f), b(1.6f, 0.6f, 1.0f);
  Frame f;
  f.trails.push_back(straightTrail(a, b, 24, kGreen, 24.0f));  // 4 px at 120 rows
  const Image img = renderOnce(spec, cam, f);

  const glm::vec2 pa = projectToImage(cam, 160, 120, a), pb = projectToImage(cam, 160, 120, b);
  int onLine = 0, covered = 0, offLine = 0, drawnOff = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
      const glm::vec2 d = pb - pa;
      const float s = glm::dot(p - pa, d) / glm::dot(d, d);
      const float dist = glm::length(p - (pa + s * d));
      const bool drawn = !isBackground(img.pixel(x, y));
      if (s > 0.3f && s < 0.97f && dist < 1.0f) onLine += 1, covered += isGreen(img.pixel(x, y));
      if (dist > 6.0f) offLine += 1, drawnOff += drawn;
    }
  ASSERT_GT(onLine, 60);
  EXPECT_EQ(covered, onLine) << "pixels on the line are the trail's colour";
  EXPECT_GT(offLine, 10000);
  EXPECT_EQ(drawnOff, 0) << "pixels far from the line are untouched";

  // Opacity grows along the trail: over a dark background, the green channel shows it.
  auto greenAt = [&](float s) { return int(at(img, pa + s * (pb - pa))[1]); };
  EXPECT_GT(greenAt(0.9f), greenAt(0.5f) + 40);
  EXPECT_GT(greenAt(0.5f), greenAt(0.1f) + 40);
  EXPECT_LT(greenAt(0.02f), 30) << "nearly transparent at the oldest point";
}

// `width` is pixels at 720 rows: 24 is 4 px at 120 rows and 8 px at 240. Across the ribbon the
// coverage (how far each pixel's green has moved from the background to the trail's green)
// adds up to width x alpha.
TEST(TrailPass, WidthScalesWithTheImageHeight) {
  for (const int h : {120, 240}) {
    RenderSpec spec = smallSpec(h * 4 / 3, h);
    spec.ground = false;
    const CameraSpec cam = frontCamera();
    Frame f;
    f.trails.push_back(straightTrail({-1.5f, 0.0f, 0.0f}, {1.5f, 0.0f, 0.0f}, 11, kGreen, 24.0f));
    const Image img = renderOnce(spec, cam, f);
    const float s = 0.9f;  // alpha 0.9 there
    const glm::vec2 p = projectToImage(cam, spec.width, spec.height, {-1.5f + 3.0f * s, 0, 0});
    const double background = bg(spec.background[1]), full = 255.0;
    double coverage = 0.0;
    for (int y = 0; y < h; ++y) {
      coverage += (img.pixel(static_cast<int>(p.x), y)[1] - background) / (full - background);
    }
    EXPECT_NEAR(coverage, 24.0 * h / 720.0 * s, 0.5) << h << " rows";
  }
}

TEST(TrailPass, TrailsAreHiddenByNearerSpheresAndBlendOverFartherOnes) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const CameraSpec cam = frontCamera();
  Frame spheres;
  addParticle(spheres, {-0.6f, 0.0f, 0.5f}, kRed, 0.3f);  // in front of the trail
  addParticle(spheres, {0.6f, 0.0f, -0.5f}, kRed, 0.3f);  // behind it
  Frame both = spheres;
  both.trails.push_back(
      straightTrail({-1.5f, 0.0f, 0.0f}, {1.5f, 0.0f, 0.0f}, 10, {0.1f, 0.1f, 1.0f}, 36.0f));
  const Image without = renderOnce(spec, cam, spheres);
  const Image with = renderOnce(spec, cam, both);
  const glm::vec2 nearC = projectToImage(cam, 160, 120, {-0.6f, 0.0f, 0.5f});
  const glm::vec2 farC = projectToImage(cam, 160, 120, {0.6f, 0.0f, -0.5f});
  const std::uint8_t* n0 = at(without, nearC);
  const std::uint8_t* n1 = at(with, nearC);
  EXPECT_TRUE(std::equal(n0, n0 + 4, n1)) << "the nearer sphere hides the trail";
  EXPECT_TRUE(isRed(at(without, farC)));
  EXPECT_GT(at(with, farC)[2], at(without, farC)[2] + 60) << "blended over the farther one";
}

TEST(TrailPass, TrailThroughTheNearPlaneIsCutNotLost) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const CameraSpec cam = frontCamera();
  Frame f;  // from behind the camera to far in front, below the line of sight
  f.trails.push_back(straightTrail({0.0f, -0.5f, 8.0f}, {0.0f, -0.5f, -10.0f}, 19, kGreen, 24.0f));
  Renderer r(spec, cam);
  r.render(f);
  Image img;
  r.readback(img);
  int drawn = 0, wrong = 0;
  const float x = 80.0f;  // the trail stays in the plane x = 0: the centre column
  for (int y = 0; y < 120; ++y)
    for (int i = 0; i < 160; ++i) {
      const bool d = !isBackground(img.pixel(i, y));
      drawn += d;
      wrong += d && std::abs(float(i) + 0.5f - x) > 25.0f;
    }
  EXPECT_GT(drawn, 50);
  EXPECT_EQ(wrong, 0);
}

TEST(TrailPass, FramesWithoutSegmentsNeverRunTheTrailPass) {
  Renderer r(smallSpec(), CameraSpec{});
  Frame f;
  addParticle(f, {0.0f, 1.0f, 0.0f}, kRed, 0.2f);
  r.render(f);
  f.trails.emplace_back();  // an empty set
  r.render(f);
  TrailDraw single;  // one trail of one point: nothing to draw
  single.points = {0, 1, 0};
  single.colors = {1, 1, 1};
  single.offsets = {0, 1};
  f.trails.push_back(single);
  r.render(f);
  EXPECT_EQ(stat(r, "trails").frames, 0);
  EXPECT_FALSE(stat(r, "trails").created);
  f.trails.push_back(straightTrail({-1, 1, 0}, {1, 1, 0}, 3, kGreen, 2.0f));
  r.render(f);
  EXPECT_EQ(stat(r, "trails").frames, 1);
  EXPECT_TRUE(stat(r, "trails").created);
}

TEST(TrailPass, MalformedTrailsAreRunErrors) {
  Renderer r(smallSpec(), CameraSpec{});
  const TrailDraw good = straightTrail({-1, 1, 0}, {1, 1, 0}, 5, kGreen, 2.0f);
  Frame f;
  f.trails = {good};
  f.trails[0].offsets = {0, 4};  // does not end at the point count
  EXPECT_THROW(r.render(f), RunError);
  f.trails = {good};
  f.trails[0].offsets = {0, 3, 2, 5};  // decreasing
  EXPECT_THROW(r.render(f), RunError);
  f.trails = {good};
  f.trails[0].colors.pop_back();
  EXPECT_THROW(r.render(f), RunError);
  f.trails = {good};
  f.trails[0].offsets.clear();
  EXPECT_THROW(r.render(f), RunError);
  f.trails = {good};
  EXPECT_NO_THROW(r.render(f));
}

// ---- sphere colliders ---------------------------------------------------------------------

TEST(SphereColliders, DiscAtTheProjectedCentreWithTheProjectedRadius) {
  RenderSpec spec = smallSpec(320, 240);
  spec.ground = false;
  spec.msaa = 1;  // a pixel is the sphere's exactly when the ray through its centre hits it
  const CameraSpec cam = frontCamera();
  for (const glm::vec3 c : {glm::vec3(0.0f), glm::vec3(0.8f, -0.5f, 0.5f)}) {
    Frame f;
    const float radius = 0.6f;
    addCollider(f, c, kBlue, radius);
    Renderer r(spec, cam);
    r.render(f);
    Image img;
    r.readback(img);
    // The sphere's projected outline (nearly a circle here): its radius from the distance to
    // the eye, as for the particles: r / sqrt(d^2 - r^2) * P11 * height / 2.
    const double d = glm::length(glm::vec3(0.0f, 0.0f, 5.0f) - c);
    const double p11 = 1.0 / std::tan(glm::radians(45.0) / 2.0);
    const double rPx = radius / std::sqrt(d * d - radius * radius) * p11 * 120.0;
    const glm::vec2 centre = projectToImage(cam, 320, 240, c);
    int left = INT_MAX, right = INT_MIN, top = INT_MAX, bottom = INT_MIN, pixels = 0;
    double sx = 0, sy = 0;
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        if (!isBlue(img.pixel(x, y))) continue;
        left = std::min(left, x), right = std::max(right, x);
        top = std::min(top, y), bottom = std::max(bottom, y);
        sx += x + 0.5, sy += y + 0.5, ++pixels;
      }
    ASSERT_GT(pixels, 100);
    EXPECT_NEAR(0.5 * (right + 1 - left), rPx, 2.0) << "horizontal radius";
    EXPECT_NEAR(0.5 * (bottom + 1 - top), rPx, 2.0) << "vertical radius";
    // Off-axis the outline is a slightly stretched ellipse: its centre lies within a pixel
    // or two of the projected centre.
    EXPECT_NEAR(sx / pixels, centre.x, 2.0);
    EXPECT_NEAR(sy / pixels, centre.y, 2.0);
    EXPECT_EQ(stat(r, "spheres").frames, 1);
    EXPECT_EQ(stat(r, "particles").frames, 0);
  }
}

// ---- contact shadows ----------------------------------------------------------------------

// Contact shadows alone: drop shadows (which keep a faint disc at any height) are tested in
// test_look.cpp.
RenderSpec contactShadowsOnly() {
  RenderSpec spec = smallSpec();
  spec.dropShadows = false;
  return spec;
}

struct ShadowScene {
  CameraSpec cam = camera({0.0f, 2.0f, 4.0f}, {0.0f, 0.0f, 0.0f});
  RenderSpec spec = contactShadowsOnly();
};

// Sum over the image of how much darker `shadowed` is than `plain`, and the farthest pixel
// that differs from `centre` (pixels).
struct Darkening {
  long long sum = 0;
  float farthest = 0.0f;
  int brighter = 0;  // pixels the shadow made brighter (must be none)
};
Darkening compare(const Image& plain, const Image& shadowed, glm::vec2 centre) {
  Darkening d;
  for (int y = 0; y < plain.height; ++y)
    for (int x = 0; x < plain.width; ++x) {
      const std::uint8_t* a = plain.pixel(x, y);
      const std::uint8_t* b = shadowed.pixel(x, y);
      const int diff = brightness(a) - brightness(b);
      if (diff != 0 || !std::equal(a, a + 3, b))
        d.farthest =
            std::max(d.farthest, glm::length(glm::vec2(float(x) + 0.5f, float(y) + 0.5f) - centre));
      d.sum += std::max(diff, 0);
      d.brighter += diff < 0;
    }
  return d;
}

TEST(Shadows, LowObjectsDarkenTheGroundBelowThemHighOnesLessOrNotAtAll) {
  ShadowScene s;
  s.cam = camera({0.0f, 3.0f, 2.5f}, {0.0f, 0.0f, 0.0f});
  RenderSpec off = s.spec;
  off.shadows = false;
  const float r = 0.15f;  // about 5.6 px on screen
  struct Result {
    Darkening all;
    double beside = 0.0;  // fraction of brightness lost on the ground just beside the contact
  };
  auto shadow = [&](float gap) {
    Frame f;
    addParticle(f, {0.0f, r + gap, 0.0f}, kRed, r);
    const Image plain = renderOnce(off, s.cam, f);
    const Image shadowed = renderOnce(s.spec, s.cam, f);
    Result res;
    res.all = compare(plain, shadowed, projectToImage(s.cam, 160, 120, {0.0f, 0.0f, 0.0f}));
    // Left and right of the point under the particle, past its silhouette: ground in both.
    for (const float x : {-1.4f * r, 1.4f * r}) {
      const glm::vec2 p = projectToImage(s.cam, 160, 120, {x, 0.0f, 0.0f});
      EXPECT_FALSE(isRed(at(plain, p)));
      res.beside += 0.5 * (1.0 - double(brightness(at(shadowed, p))) / brightness(at(plain, p)));
    }
    return res;
  };
  const Result touching = shadow(0.01f), middle = shadow(6.0f * r), high = shadow(12.0f * r);
  EXPECT_GT(touching.beside, 0.12);
  EXPECT_LT(middle.beside, 0.7 * touching.beside);
  EXPECT_GT(middle.beside, 0.02);
  EXPECT_GT(touching.all.sum, 1000);
  EXPECT_GT(middle.all.sum, 0);
  EXPECT_EQ(high.all.sum, 0) << "beyond 10 radii the shadow has faded completely";
  EXPECT_EQ(high.all.farthest, 0.0f) << "not a pixel changed";
  // The shadow is on the ground under the particle: within a few radii of that point.
  EXPECT_LT(touching.all.farthest, 4.0f * 5.6f);
  EXPECT_EQ(touching.all.brighter + middle.all.brighter, 0);
}

TEST(Shadows, CollidersAndMeshesCastThemToo) {
  ShadowScene s;
  RenderSpec off = s.spec;
  off.shadows = false;
  Frame collider;
  addCollider(collider, {0.8f, 0.5f, 0.0f}, kBlue, 0.5f);
  const glm::vec2 below = projectToImage(s.cam, 160, 120, {0.8f, 0.0f, 0.0f});
  EXPECT_GT(
      compare(renderOnce(off, s.cam, collider), renderOnce(s.spec, s.cam, collider), below).sum,
      3000);
  Frame cloth;  // a flat sheet 2 cm above the ground
  MeshDraw m = quad(0.0f, 0.5f, kGreen, kGreen);
  for (std::size_t i = 0; i < m.positions.size(); i += 3) {
    m.positions[i + 2] = m.positions[i + 1];  // y -> z: lying flat
    m.positions[i + 1] = 0.02f;
  }
  cloth.meshes.push_back(m);
  const Darkening d = compare(renderOnce(off, s.cam, cloth), renderOnce(s.spec, s.cam, cloth),
                              projectToImage(s.cam, 160, 120, {0.0f, 0.0f, 0.0f}));
  EXPECT_GT(d.sum, 300) << "a soft edge around the sheet";
  EXPECT_EQ(d.brighter, 0);
}

TEST(Shadows, OffOrWithoutGroundTheShadowPassNeverRuns) {
  ShadowScene s;
  Frame f;
  addParticle(f, {0.0f, 0.11f, 0.0f}, kRed, 0.1f);
  addCollider(f, {1.0f, 0.3f, 0.0f}, kBlue, 0.3f);
  RenderSpec off = s.spec;
  off.shadows = false;
  Renderer a(off, s.cam);
  a.render(f);
  EXPECT_EQ(stat(a, "shadows").frames, 0);
  EXPECT_FALSE(stat(a, "shadows").created);
  EXPECT_EQ(stat(a, "ground").frames, 1);

  RenderSpec noGround = s.spec;
  noGround.ground = false;
  Renderer b(noGround, s.cam);
  b.render(f);
  EXPECT_EQ(stat(b, "shadows").frames, 0);
  EXPECT_EQ(stat(b, "ground").frames, 0);
  RenderSpec noGroundNoShadows = noGround;
  noGroundNoShadows.shadows = false;
  Image withFlag, withoutFlag;
  b.readback(withFlag);
  withoutFlag = renderOnce(noGroundNoShadows, s.cam, f);
  EXPECT_EQ(withFlag.rgba, withoutFlag.rgba);

  // Shadows on, but every object too high to cast one: the same pixels as shadows off.
  Frame high;
  addParticle(high, {0.0f, 2.0f, 0.0f}, kRed, 0.1f);
  Renderer c(s.spec, s.cam);
  c.render(high);
  Image img;
  c.readback(img);
  EXPECT_EQ(img.rgba, renderOnce(off, s.cam, high).rgba);
}

// ---- box and plane colliders ---------------------------------------------------------------

BoxDraw box(glm::vec3 lo, glm::vec3 hi, glm::vec3 color, float opacity) {
  BoxDraw b;
  b.min = {lo.x, lo.y, lo.z};
  b.max = {hi.x, hi.y, hi.z};
  b.color = {color.x, color.y, color.z};
  b.opacity = opacity;
  return b;
}

// The pixels where a and b differ, and the bounding box of the points' projections (pixels).
struct Footprint {
  float left = 1e9f, right = -1e9f, top = 1e9f, bottom = -1e9f;
  bool contains(int x, int y, float margin) const {
    return float(x) + 0.5f >= left - margin && float(x) + 0.5f <= right + margin &&
           float(y) + 0.5f >= top - margin && float(y) + 0.5f <= bottom + margin;
  }
};
Footprint footprint(const CameraSpec& cam, const std::vector<glm::vec3>& points) {
  Footprint f;
  for (const glm::vec3& p : points) {
    const glm::vec2 q = projectToImage(cam, 160, 120, p);
    f.left = std::min(f.left, q.x), f.right = std::max(f.right, q.x);
    f.top = std::min(f.top, q.y), f.bottom = std::max(f.bottom, q.y);
  }
  return f;
}
std::vector<glm::vec3> corners(glm::vec3 lo, glm::vec3 hi) {
  std::vector<glm::vec3> c;
  for (int i = 0; i < 8; ++i)
    c.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  return c;
}
// Pixels that differ between a and b, and those of them outside the footprint (+ margin).
std::pair<int, int> changed(const Image& a, const Image& b, const Footprint& f, float margin) {
  int all = 0, outside = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t *p = a.pixel(x, y), *q = b.pixel(x, y);
      if (std::equal(p, p + 3, q)) continue;
      ++all;
      outside += !f.contains(x, y, margin);
    }
  return {all, outside};
}

TEST(SurfacePass, AnOpaqueBoxHidesWhatIsBehindItAndIsLitFaceByFace) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  spec.lightDir = {0.0f, 1.0f, 0.3f};  // from above: the top face is the brightest
  const CameraSpec cam = camera({1.5f, 2.5f, 4.0f}, {0.0f, 0.0f, 0.0f});
  const glm::vec3 lo(-0.6f, -0.4f, -0.6f), hi(0.6f, 0.4f, 0.6f);
  Frame behind;
  addParticle(behind, {0.0f, -0.2f, -1.0f}, kRed, 0.3f);  // hidden by the box from this eye
  Frame with = behind;
  with.boxes.push_back(box(lo, hi, kGreen, 1.0f));
  const Image a = renderOnce(spec, cam, behind), b = renderOnce(spec, cam, with);
  const glm::vec2 red = projectToImage(cam, 160, 120, {0.0f, -0.2f, -1.0f});
  EXPECT_TRUE(isRed(at(a, red)));
  EXPECT_TRUE(isGreen(at(b, red))) << "the particle behind the box shows through it";
  // Top face (normal +y) brighter than the front face (+z), lit from above.
  const int top = brightness(at(b, projectToImage(cam, 160, 120, {0.0f, 0.4f, 0.0f})));
  const int front = brightness(at(b, projectToImage(cam, 160, 120, {0.0f, 0.0f, 0.6f})));
  EXPECT_GT(top, front + 60);
  // Only pixels within the box's outline (or the hidden particle's) change.
  const auto [all, outside] = changed(a, b, footprint(cam, corners(lo, hi)), 1.5f);
  EXPECT_GT(all, 1500);
  EXPECT_EQ(outside, 0);
}

TEST(SurfacePass, ATranslucentContainerLetsTheParticleInsideShowAndOutlinesItsEdges) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const CameraSpec cam = camera({0.8f, 1.2f, 4.0f}, {0.0f, 0.0f, 0.0f});
  const glm::vec3 lo(-1.0f, -0.7f, -1.0f), hi(1.0f, 0.7f, 1.0f);
  Frame inside;
  addParticle(inside, {0.0f, 0.0f, 0.0f}, kRed, 0.3f);
  Frame glass = inside;
  glass.boxes.push_back(box(lo, hi, {0.6f, 0.8f, 1.0f}, 0.15f));
  const Image a = renderOnce(spec, cam, inside), b = renderOnce(spec, cam, glass);
  const glm::vec2 centre = projectToImage(cam, 160, 120, {0.0f, 0.0f, 0.0f});
  EXPECT_TRUE(isRed(at(b, centre))) << "the walls hide the particle inside";
  EXPECT_NE(brightness(at(a, centre)), brightness(at(b, centre))) << "seen through no glass";
  // Through two walls (front and back) the background is tinted, by little: opacity 0.15.
  const glm::vec2 wall = projectToImage(cam, 160, 120, {-0.6f, 0.4f, 1.0f});
  ASSERT_TRUE(isBackground(at(a, wall)));
  EXPECT_GT(brightness(at(b, wall)), brightness(at(a, wall)) + 10);
  EXPECT_LT(brightness(at(b, wall)), brightness(at(a, wall)) + 200);
  // An edge is outlined: brighter than the wall beside it.
  const glm::vec2 edge = projectToImage(cam, 160, 120, {-1.0f, 0.0f, 1.0f});
  const glm::vec2 beside = projectToImage(cam, 160, 120, {-0.8f, 0.0f, 1.0f});
  EXPECT_GT(brightness(at(b, edge)), brightness(at(b, beside)) + 60);
  const auto [all, outside] = changed(a, b, footprint(cam, corners(lo, hi)), 1.5f);
  EXPECT_GT(all, 3000);
  EXPECT_EQ(outside, 0);
}

TEST(SurfacePass, APlanePatchCoversItsParallelogramAndWinsOverTheGround) {
  RenderSpec spec = smallSpec();
  const CameraSpec cam = camera({0.0f, 2.5f, 4.0f}, {0.0f, 0.0f, 0.0f});
  Frame none;
  Frame patch;
  PlaneDraw p;  // 2 m x 1 m, lying on the ground itself
  p.center = {0.0f, 0.0f, 0.0f};
  p.u = {1.0f, 0.0f, 0.0f};
  p.v = {0.0f, 0.0f, 0.5f};
  p.color = {kBlue.x, kBlue.y, kBlue.z};
  patch.planes.push_back(p);
  const Image a = renderOnce(spec, cam, none), b = renderOnce(spec, cam, patch);
  for (const glm::vec3 q :
       {glm::vec3(0.0f, 0.0f, 0.0f), glm::vec3(0.9f, 0.0f, 0.4f), glm::vec3(-0.9f, 0.0f, -0.4f)})
    EXPECT_TRUE(isBlue(at(b, projectToImage(cam, 160, 120, q)))) << q.x << " " << q.z;
  const Footprint f = footprint(cam, {{-1, 0, -0.5f}, {1, 0, -0.5f}, {-1, 0, 0.5f}, {1, 0, 0.5f}});
  const auto [all, outside] = changed(a, b, f, 1.5f);
  EXPECT_GT(all, 1000);
  EXPECT_EQ(outside, 0);
  EXPECT_FALSE(isBlue(at(b, projectToImage(cam, 160, 120, {1.3f, 0.0f, 0.0f}))));
}

TEST(SurfacePass, OnlyAnOpaqueBoxCastsAContactShadow) {
  ShadowScene s;
  RenderSpec off = s.spec;
  off.shadows = false;
  const glm::vec3 lo(-0.3f, 0.0f, -0.3f), hi(0.3f, 0.5f, 0.3f);
  const glm::vec2 below = projectToImage(s.cam, 160, 120, {0.0f, 0.0f, 0.0f});
  Frame solid;
  solid.boxes.push_back(box(lo, hi, kGreen, 1.0f));
  const Darkening d =
      compare(renderOnce(off, s.cam, solid), renderOnce(s.spec, s.cam, solid), below);
  EXPECT_GT(d.sum, 300) << "a dark rim round its base";
  EXPECT_EQ(d.brighter, 0);
  Frame glass;
  glass.boxes.push_back(box(lo, hi, kGreen, 0.2f));
  Renderer r(s.spec, s.cam);
  r.render(glass);
  Image img;
  r.readback(img);
  EXPECT_EQ(img.rgba, renderOnce(off, s.cam, glass).rgba);
  EXPECT_EQ(stat(r, "shadows").frames, 0);
  EXPECT_EQ(stat(r, "translucent").frames, 1);
  EXPECT_EQ(stat(r, "surfaces").frames, 0);
}

// ---- which passes run ---------------------------------------------------------------------

Frame everyLayer() {
  Frame f;
  for (int i = 0; i < 50; ++i) {
    const float a = float(i) * 0.5f;
    addParticle(f, {1.5f * std::cos(a), 0.05f + 0.04f * float(i), 1.5f * std::sin(a)},
                {0.5f + 0.5f * std::sin(a), 0.4f, 0.5f + 0.5f * std::cos(a)}, 0.06f);
  }
  addCollider(f, {0.0f, 0.5f, 0.0f}, {0.7f, 0.7f, 0.72f}, 0.5f);
  MeshDraw cloth;
  const int n = 12;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float x = float(i) / float(n - 1) * 2.0f - 1.0f,
                  z = float(j) / float(n - 1) * 2.0f - 1.0f;
      cloth.positions.insert(cloth.positions.end(), {x, 1.05f - 0.4f * (x * x + z * z), z});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const auto v = static_cast<std::uint32_t>(j * n + i);
      const auto nn = static_cast<std::uint32_t>(n);
      cloth.indices.insert(cloth.indices.end(), {v, v + nn, v + 1, v + 1, v + nn, v + nn + 1});
    }
  f.meshes.push_back(cloth);
  TrailDraw t;
  t.offsets.push_back(0);
  for (int k = 0; k < 20; ++k) {
    for (int p = 0; p < 15; ++p) {
      const float a = float(k) * 0.31f + float(p) * 0.12f;
      t.points.insert(t.points.end(),
                      {1.8f * std::cos(a), 0.2f + 0.05f * float(k), 1.8f * std::sin(a)});
      t.colors.insert(t.colors.end(), {1.0f, 0.8f - 0.03f * float(k), 0.2f});
    }
    t.offsets.push_back(static_cast<std::uint32_t>(t.points.size() / 3));
  }
  f.trails.push_back(t);
  f.boxes.push_back(box({1.2f, 0.0f, -1.4f}, {1.8f, 0.4f, -0.8f}, {0.8f, 0.6f, 0.3f}, 1.0f));
  f.boxes.push_back(box({-2.0f, 0.0f, -2.0f}, {2.0f, 1.5f, 2.0f}, {0.6f, 0.8f, 1.0f}, 0.15f));
  PlaneDraw wall;
  wall.center = {0.0f, 0.8f, -2.5f};
  wall.u = {1.5f, 0.0f, 0.0f};
  wall.v = {0.0f, 0.8f, 0.0f};
  f.planes.push_back(wall);
  ArrowDraw arrow;
  arrow.tail = {-0.5f, 1.2f, 0.5f};
  arrow.tip = {0.5f, 1.6f, 0.5f};
  arrow.width = 3.0f;
  f.arrows.push_back(arrow);
  return f;
}

// The background (the clear and the ground) is kept from the second frame with a still camera
// on and copied in after that; a frame drawn on the copy has the bits of the same frame drawn
// by a fresh renderer, and a moved camera draws the ground again. Without a ground nothing is
// kept (the clear is cheaper than the copy).
TEST(PassStats, AKeptBackgroundGivesTheBitsOfADrawnOneAndAMovedCameraDrawsItAgain) {
  Frame a, b;
  addParticle(a, {0.0f, 0.3f, 0.0f}, kRed, 0.2f);
  addParticle(b, {0.4f, 0.05f, 0.2f}, kGreen, 0.1f);
  addParticle(b, {-0.5f, 1.5f, 0.1f}, kBlue, 0.15f);  // high: a drop shadow
  const CameraSpec still = camera({0.5f, 2.0f, 4.0f}, {0.0f, 0.2f, 0.0f});
  Renderer fresh(smallSpec(), still), kept(smallSpec(), still);
  Image want, got;
  fresh.render(b);
  fresh.readback(want);
  for (const Frame* f : {&a, &a, &b}) kept.render(*f);
  kept.readback(got);
  EXPECT_EQ(stat(kept, "ground").frames, 2);
  EXPECT_EQ(stat(kept, "background").frames, 1);
  ASSERT_EQ(got.rgba.size(), want.rgba.size());
  EXPECT_TRUE(got.rgba == want.rgba) << "a frame on the kept background differs";
  const std::vector<std::uint8_t> stillPixels = got.rgba;

  const CameraSpec moved = camera({-0.5f, 2.0f, 4.0f}, {0.0f, 0.2f, 0.0f});
  kept.setCamera(moved);
  kept.render(b);
  kept.readback(got);
  EXPECT_EQ(stat(kept, "ground").frames, 3);
  EXPECT_EQ(stat(kept, "background").frames, 1);
  Renderer movedFresh(smallSpec(), moved);
  movedFresh.render(b);
  movedFresh.readback(want);
  EXPECT_TRUE(got.rgba == want.rgba) << "after the camera moved the old ground was kept";
  EXPECT_FALSE(got.rgba == stillPixels) << "the two cameras see the same: the test proves nothing";

  RenderSpec bare = smallSpec();  // without the ground only the clear is left: nothing is kept
  bare.ground = false;
  Renderer noGround(bare, still);
  for (const Frame* f : {&a, &a, &b}) noGround.render(*f);
  EXPECT_EQ(stat(noGround, "background").frames, 0);
}

TEST(PassStats, ParticlesOnlyFrameRunsOnlyGroundShadowsAndParticles) {
  Frame f;
  addParticle(f, {0.0f, 0.3f, 0.0f}, kRed, 0.2f);
  Renderer r(smallSpec(), CameraSpec{});
  for (const PassStats& s : r.passStats()) {
    if (s.name != "finish") {
      EXPECT_FALSE(s.created) << s.name << " made before it was needed";
    }
  }
  r.render(f);
  r.render(f);
  const std::vector<PassStats> stats = r.passStats();
  std::vector<std::string> names;
  for (const PassStats& s : stats) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"background", "ground", "shadows", "meshes",
                                             "surfaces", "spheres", "particles", "drop lines",
                                             "trails", "arrows", "translucent", "finish"}));
  for (const PassStats& s : stats) {
    const bool needed =
        s.name == "ground" || s.name == "shadows" || s.name == "particles" || s.name == "finish";
    EXPECT_EQ(s.frames, needed ? 2 : 0) << s.name;
    EXPECT_EQ(s.created, needed) << s.name;
    EXPECT_GE(s.seconds, 0.0) << s.name;
    if (!needed) {
      EXPECT_EQ(s.seconds, 0.0) << s.name;
    }
  }
  EXPECT_GT(stat(r, "particles").seconds, 0.0);

  // An empty frame needs just the ground: the camera stood still for the two frames above, so
  // the second kept it and the third copies it in. A frame of every layer runs every pass.
  r.render(Frame{});
  EXPECT_EQ(stat(r, "ground").frames, 2);
  EXPECT_EQ(stat(r, "background").frames, 1);
  EXPECT_EQ(stat(r, "shadows").frames, 2);
  EXPECT_EQ(stat(r, "particles").frames, 2);
  r.render(everyLayer());
  for (const PassStats& s : r.passStats())  // drop lines are off by default (test_look.cpp)
    if (s.name != "drop lines") {
      EXPECT_GE(s.frames, 1) << s.name;
    }
  EXPECT_EQ(stat(r, "meshes").frames, 1);
  EXPECT_EQ(stat(r, "spheres").frames, 1);
  EXPECT_EQ(stat(r, "trails").frames, 1);
  EXPECT_EQ(stat(r, "arrows").frames, 1);
  EXPECT_EQ(stat(r, "surfaces").frames, 1);
  EXPECT_EQ(stat(r, "translucent").frames, 1);
  EXPECT_EQ(stat(r, "finish").frames, 4);
}

TEST(PassStats, MeshesWithoutTrianglesAndNoCollidersRunNothingExtra) {
  Frame f;
  f.meshes.emplace_back();  // declared but empty
  f.meshes[0].positions = {0, 0, 0, 1, 0, 0};
  Renderer r(smallSpec(), CameraSpec{});
  r.render(f);
  EXPECT_EQ(stat(r, "meshes").frames, 0);
  EXPECT_EQ(stat(r, "spheres").frames, 0);
  EXPECT_EQ(stat(r, "particles").frames, 0);
  EXPECT_EQ(stat(r, "shadows").frames, 0) << "nothing casts a shadow";
}

// ---- determinism --------------------------------------------------------------------------

TEST(Determinism, EveryLayerGivesIdenticalPixelsOnReRender) {
  const RenderSpec spec = smallSpec();
  const CameraSpec cam = camera({0.5f, 2.5f, 5.0f}, {0.0f, 0.5f, 0.0f});
  const Frame f = everyLayer();
  Renderer r(spec, cam);
  Image a, b, c;
  r.render(f);
  r.readback(a);
  r.render(Frame{});  // something else in between
  r.render(f);
  r.readback(b);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(renderOnce(spec, cam, f).rgba, a.rgba) << "a second renderer differs";
  // Every layer shows: meshes, colliders (spheres, boxes, planes), particles, trails and
  // arrows all change the picture.
  for (int layer = 0; layer < 8; ++layer) {
    Frame g = f;
    if (layer == 0) g.meshes.clear();
    if (layer == 1) g.spheres.clear();
    if (layer == 2) g.positions.clear(), g.colors.clear(), g.radii.clear();
    if (layer == 3) g.trails.clear();
    if (layer == 4) g.boxes.erase(g.boxes.begin());  // the opaque one
    if (layer == 5) g.boxes.pop_back();              // the translucent one
    if (layer == 6) g.planes.clear();
    if (layer == 7) g.arrows.clear();
    r.render(g);
    r.readback(c);
    EXPECT_NE(c.rgba, a.rgba) << "layer " << layer << " made no difference";
  }
}

// The same frame rendered by child processes with 1 and 2 rasterizer threads (llvmpipe reads
// LP_NUM_THREADS once per process): identical to this process's pixels. The child is this
// test binary running just this test with PARTSIM_RENDER_DUMP set.
TEST(Determinism, SamePixelsWithOneOrTwoRasterizerThreads) {
  const RenderSpec spec = smallSpec();
  const CameraSpec cam = camera({0.5f, 2.5f, 5.0f}, {0.0f, 0.5f, 0.0f});
  const Image here = renderOnce(spec, cam, everyLayer());
  if (const char* dump = std::getenv("PARTSIM_RENDER_DUMP")) {
    std::ofstream(dump, std::ios::binary)
        .write(reinterpret_cast<const char*>(here.rgba.data()),
               static_cast<std::streamsize>(here.rgba.size()));
    return;
  }
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe");
  const std::filesystem::path dir = std::filesystem::path(PARTSIM_TEST_TMP) / "render_passes";
  std::filesystem::create_directories(dir);
  for (int threads : {1, 2}) {
    const std::filesystem::path out = dir / ("threads" + std::to_string(threads) + ".rgba");
    std::filesystem::remove(out);
    const std::string cmd = "LP_NUM_THREADS=" + std::to_string(threads) + " PARTSIM_RENDER_DUMP='" +
                            out.string() + "' '" + self.string() +
                            "' --gtest_filter=Determinism.SamePixelsWithOneOrTwoRasterizerThreads"
                            " > '" +
                            (out.string() + ".log") + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\nchild output:\n"
                                           << testutil::readFile(out.string() + ".log");
    std::ifstream in(out, std::ios::binary);
    const std::vector<std::uint8_t> there((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    EXPECT_TRUE(there == here.rgba) << "LP_NUM_THREADS=" << threads << " differs";
  }
}

}  // namespace
}  // namespace partsim
