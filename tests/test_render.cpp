// render: the OSMesa renderer itself — colours, projection against glm, depth (spheres with
// each other and with the ground, via gl_FragDepth), radius, large spheres, determinism,
// odd sizes, changing particle counts, and the error paths of the GL helpers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/error.h"
#include "render/gl_context.h"
#include "render/gl_program.h"
#include "render/renderer.h"
#include "render/shader_sources.h"
#include "render_test_helpers.h"

namespace partsim {
namespace {

CameraSpec frontCamera() {  // looks at the origin along -z from 5 m
  CameraSpec cam;
  cam.eye = {0.0f, 0.0f, 5.0f};
  cam.target = {0.0f, 0.0f, 0.0f};
  return cam;
}

bool isGrey(const std::uint8_t* p) {  // the default ground colours, lit
  return std::abs(p[0] - p[1]) < 20 && std::abs(p[1] - p[2]) < 25 && p[0] > 30;
}

int bg(float channel) { return static_cast<int>(std::lround(channel * 255.0f)); }

// Anything but the default background colour (exactly, give or take rounding).
bool notBackground(const std::uint8_t* p) {
  const RenderSpec defaults;
  for (int c = 0; c < 3; ++c)
    if (std::abs(p[c] - bg(defaults.background[static_cast<std::size_t>(c)])) > 2) return true;
  return false;
}

int count(const Image& img, bool (*pred)(const std::uint8_t*)) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += pred(img.pixel(x, y));
  return n;
}

// Ray-traces what should be visible through each pixel centre: the nearest of some spheres
// and (optionally) the ground plane, as an independent reference for the depth tests.
struct Ball {
  glm::vec3 center;
  float radius;
  int id;
};
enum Seen : int { kBackground = -1, kGround = -2 };

int traceReference(const CameraSpec& c, int w, int h, int x, int y, const std::vector<Ball>& balls,
                   std::optional<float> groundY) {
  const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
  const glm::vec3 eye(c.eye[0], c.eye[1], c.eye[2]);
  const glm::mat4 view = glm::lookAt(eye, glm::vec3(c.target[0], c.target[1], c.target[2]),
                                     glm::vec3(c.up[0], c.up[1], c.up[2]));
  const glm::mat4 proj =
      glm::perspective(glm::radians(c.fovDeg), float(w) / float(h), c.nearPlane, c.farPlane);
  const glm::mat4 inv = glm::inverse(proj * view);
  const glm::vec2 ndc(px / float(w) * 2.0f - 1.0f, 1.0f - py / float(h) * 2.0f);
  const glm::vec4 far = inv * glm::vec4(ndc, 1.0f, 1.0f);
  const glm::vec3 dir = glm::normalize(glm::vec3(far) / far.w - eye);
  float best = 1e30f;
  int seen = kBackground;
  for (const Ball& b : balls) {
    const glm::vec3 oc = eye - b.center;
    const float half = glm::dot(oc, dir);
    const float disc = half * half - (glm::dot(oc, oc) - b.radius * b.radius);
    if (disc < 0.0f) continue;
    const float t = -half - std::sqrt(disc);
    if (t > 0.0f && t < best) best = t, seen = b.id;
  }
  if (groundY && dir.y < 0.0f) {
    const float t = (*groundY - eye.y) / dir.y;
    if (t > 0.0f && t < best) best = t, seen = kGround;
  }
  return seen;
}

// Compares every pixel whose 3x3 neighbourhood sees one thing in the reference (so edges,
// antialiased or not, are skipped) against `matches(seen, pixel)`.
struct Comparison {
  int checked = 0, wrong = 0;
  std::vector<int> perSeen = std::vector<int>(8, 0);  // index seen + 2
};
Comparison compareWithReference(const Image& img, const CameraSpec& cam,
                                const std::vector<Ball>& balls, std::optional<float> groundY,
                                bool (*matches)(int seen, const std::uint8_t* pixel),
                                float groundFromRow = 0.0f) {
  Comparison out;
  for (int y = 1; y < img.height - 1; ++y)
    for (int x = 1; x < img.width - 1; ++x) {
      const int seen = traceReference(cam, img.width, img.height, x, y, balls, groundY);
      bool edge = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          edge |=
              traceReference(cam, img.width, img.height, x + dx, y + dy, balls, groundY) != seen;
      if (edge || seen == kBackground) continue;
      if (seen == kGround && static_cast<float>(y) < groundFromRow) continue;
      ++out.checked;
      ++out.perSeen[static_cast<std::size_t>(seen + 2)];
      out.wrong += !matches(seen, img.pixel(x, y));
    }
  return out;
}

// ---------------------------------------------------------------------------------------

TEST(Render, ParticleAtTargetShowsItsColourAtTheCentre) {
  Frame f;
  addParticle(f, {0, 0, 0}, kRed, 0.5f);
  RenderSpec spec = smallSpec();
  spec.groundHeight = -1.0f;
  const Image img = renderOnce(spec, frontCamera(), f);
  ASSERT_EQ(img.width, 160);
  ASSERT_EQ(img.height, 120);
  ASSERT_EQ(img.rgba.size(), 160u * 120u * 4u);
  const std::uint8_t* c = img.pixel(80, 60);
  EXPECT_GT(c[0], 120) << "the lit red ball should be bright red at the centre";
  EXPECT_GT(c[0], 3 * c[1]);
  EXPECT_GT(c[0], 3 * c[2]);
  EXPECT_EQ(c[3], 255);
  // Top corners: background exactly; bottom corners: ground (grey), neither one red.
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{159, 0}}) {
    const std::uint8_t* p = img.pixel(x, y);
    EXPECT_NEAR(p[0], bg(spec.background[0]), 1) << x << "," << y;
    EXPECT_NEAR(p[1], bg(spec.background[1]), 1) << x << "," << y;
    EXPECT_NEAR(p[2], bg(spec.background[2]), 1) << x << "," << y;
  }
  for (const auto& [x, y] : {std::pair{0, 119}, std::pair{159, 119}}) {
    EXPECT_TRUE(isGrey(img.pixel(x, y))) << x << "," << y;
    EXPECT_FALSE(isRed(img.pixel(x, y))) << x << "," << y;
  }
  // Every pixel has alpha 255, also on the antialiased sphere edge.
  for (std::size_t i = 3; i < img.rgba.size(); i += 4) ASSERT_EQ(img.rgba[i], 255) << i;
}

TEST(Render, ParticlesProjectWhereGlmSays) {
  CameraSpec cam;  // the default camera, looking slightly down at (0, 1, 0)
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const std::vector<glm::vec3> points = {
      {0.7f, 1.3f, -0.4f}, {-1.6f, 0.4f, 0.5f}, {1.5f, 1.9f, 1.0f}, {0.0f, 1.0f, 0.0f}};
  Renderer r(spec, cam);
  for (const glm::vec3& p : points) {
    Frame f;
    addParticle(f, p, kGreen, 0.06f);
    r.render(f);
    Image img;
    r.readback(img);
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        if (isGreen(img.pixel(x, y))) sx += x + 0.5, sy += y + 0.5, n += 1;
    ASSERT_GT(n, 4) << "particle at " << p.x << "," << p.y << "," << p.z << " not visible";
    const glm::vec2 expected = projectToImage(cam, spec.width, spec.height, p);
    EXPECT_NEAR(sx / n, expected.x, 2.0) << "point " << p.x << "," << p.y << "," << p.z;
    EXPECT_NEAR(sy / n, expected.y, 2.0) << "point " << p.x << "," << p.y << "," << p.z;
  }
}

TEST(Render, NearerSphereWinsWhateverTheDrawOrder) {
  const CameraSpec cam = frontCamera();
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const glm::vec3 farC(-0.25f, 0.0f, 0.0f), nearC(0.25f, 0.0f, 1.0f);
  Frame nearLast, nearFirst;
  addParticle(nearLast, farC, kRed, 0.5f);
  addParticle(nearLast, nearC, kBlue, 0.5f);
  addParticle(nearFirst, nearC, kBlue, 0.5f);
  addParticle(nearFirst, farC, kRed, 0.5f);
  Renderer r(spec, cam);
  Image a, b;
  r.render(nearLast);
  r.readback(a);
  r.render(nearFirst);
  r.readback(b);
  const glm::vec2 nearPx = projectToImage(cam, spec.width, spec.height, nearC);
  const glm::vec2 farPx = projectToImage(cam, spec.width, spec.height, farC);
  for (const Image* img : {&a, &b}) {
    EXPECT_TRUE(isBlue(img->pixel(int(nearPx.x), int(nearPx.y))));
    // Half way between the centres both spheres cover the pixel: the nearer one must show.
    const glm::vec2 mid = 0.5f * (nearPx + farPx);
    EXPECT_TRUE(isBlue(img->pixel(int(mid.x), int(mid.y))));
    EXPECT_TRUE(isRed(img->pixel(int(farPx.x) - 8, int(farPx.y))));
  }
  EXPECT_EQ(a.rgba, b.rgba) << "draw order changed the picture";
}

// Two equal spheres at the same depth, overlapping: where their surfaces cross, each pixel
// must show the surface that is nearer there. With flat sprites (no gl_FragDepth), one
// sphere would simply cover the other.
TEST(Render, IntersectingSpheresMatchARayTracedReference) {
  const CameraSpec cam = frontCamera();
  RenderSpec spec = smallSpec();
  spec.ground = false;
  const std::vector<Ball> balls = {{{-0.3f, 0.0f, 0.0f}, 0.6f, 0}, {{0.3f, 0.0f, 0.0f}, 0.6f, 1}};
  Frame f;
  addParticle(f, balls[0].center, kRed, balls[0].radius);
  addParticle(f, balls[1].center, kBlue, balls[1].radius);
  const Image img = renderOnce(spec, cam, f);
  const Comparison c = compareWithReference(
      img, cam, balls, std::nullopt,
      [](int seen, const std::uint8_t* p) { return seen == 0 ? isRed(p) : isBlue(p); });
  EXPECT_GT(c.checked, 1000);
  EXPECT_GT(c.perSeen[2], 300);  // red
  EXPECT_GT(c.perSeen[3], 300);  // blue
  EXPECT_LE(c.wrong, 3) << "of " << c.checked << " pixels";
}

// A ball half sunk into the ground: the ground must hide its lower half along the exact
// intersection curve (which projects below the ball's centre when seen from above).
TEST(Render, GroundCutsASunkenSphere) {
  CameraSpec cam;
  cam.eye = {0.0f, 1.2f, 3.5f};
  cam.target = {0.0f, 0.0f, 0.0f};
  RenderSpec spec = smallSpec();
  spec.groundHeight = 0.0f;
  spec.shadows = false;  // the ray-traced reference knows no contact shadows
  const std::vector<Ball> balls = {{{0.0f, 0.0f, 0.0f}, 0.8f, 0}};
  Frame f;
  addParticle(f, balls[0].center, kRed, balls[0].radius);
  const Image img = renderOnce(spec, cam, f);

  // Just below the centre line the ball is still visible (its front surface is above the
  // ground there), and further down the ground must show, where flat sprites would not.
  const glm::vec2 centre = projectToImage(cam, 160, 120, balls[0].center);
  const glm::vec2 frontOfCut = projectToImage(cam, 160, 120, {0.0f, 0.0f, 0.8f});
  ASSERT_GT(frontOfCut.y, centre.y + 6.0f);
  EXPECT_TRUE(isRed(img.pixel(int(centre.x), int(centre.y) + 2)));
  EXPECT_TRUE(isGrey(img.pixel(int(frontOfCut.x), int(frontOfCut.y) + 2)));
  EXPECT_TRUE(isGrey(img.pixel(int(centre.x) + 45, int(centre.y) + 2)))
      << "ground beside the ball, below its centre line";

  // Far ground fades into the background: compare only the ground nearer than 5 m behind.
  const float farRow = projectToImage(cam, 160, 120, {0.0f, 0.0f, -5.0f}).y;
  const Comparison c = compareWithReference(
      img, cam, balls, 0.0f,
      [](int seen, const std::uint8_t* p) { return seen == 0 ? isRed(p) : isGrey(p); }, farRow);
  EXPECT_GT(c.checked, 3000);
  EXPECT_GT(c.perSeen[0], 1000);  // ground
  EXPECT_GT(c.perSeen[2], 500);   // ball
  EXPECT_LE(c.wrong, 3) << "of " << c.checked << " pixels";
}

// Without MSAA a pixel is the sphere's exactly when the ray through its centre hits it, so
// pixel counts can be compared with the projected disc's area.
TEST(Render, DoubleRadiusCoversFourTimesThePixels) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  spec.msaa = 1;
  Frame small, big;
  addParticle(small, {0, 0, 0}, kGreen, 0.2f);
  addParticle(big, {0, 0, 0}, kGreen, 0.4f);
  Renderer r(spec, frontCamera());
  Image a, b;
  r.render(small);
  r.readback(a);
  r.render(big);
  r.readback(b);
  const int na = count(a, notBackground), nb = count(b, notBackground);
  ASSERT_GT(na, 50);
  EXPECT_NEAR(double(nb) / na, 4.0, 0.3) << na << " vs " << nb << " pixels";
  // And the absolute size matches the projection: radius r/sqrt(d^2 - r^2) * P11 * h/2.
  const double p11 = 1.0 / std::tan(glm::radians(45.0) / 2.0);
  const double rPx = 0.4 / std::sqrt(25.0 - 0.16) * p11 * 60.0;
  EXPECT_NEAR(nb, std::numbers::pi * rPx * rPx, 0.04 * std::numbers::pi * rPx * rPx);
}

// Spheres larger than GL_POINT_SIZE_RANGE allows (255 px on llvmpipe) are drawn by the quad
// path; a sphere whose centre is off-screen still shows its visible part.
TEST(Render, LargeAndPartlyOffscreenSpheresAreWhole) {
  RenderSpec spec = smallSpec(640, 480);
  spec.ground = false;
  spec.msaa = 1;
  const CameraSpec cam = frontCamera();
  Frame f;
  addParticle(f, {0, 0, 2.0f}, kGreen, 1.0f);  // 3 m away: about 410 px across
  const Image img = renderOnce(spec, cam, f);
  const double p11 = 1.0 / std::tan(glm::radians(45.0) / 2.0);
  const double rPx = 1.0 / std::sqrt(9.0 - 1.0) * p11 * 240.0;
  ASSERT_GT(2 * rPx, 300.0);
  const int n = count(img, notBackground);
  EXPECT_NEAR(n, std::numbers::pi * rPx * rPx, 0.02 * std::numbers::pi * rPx * rPx);
  int left = 640, right = -1;
  for (int x = 0; x < 640; ++x)
    if (notBackground(img.pixel(x, 240))) left = std::min(left, x), right = std::max(right, x);
  EXPECT_NEAR((left + right + 1) / 2.0, 320.0, 2.0);
  EXPECT_NEAR(right + 1 - left, 2 * rPx, 4.0);

  // Centre 0.3 m beyond the left edge of the view, radius 0.6: the right part must show.
  RenderSpec small = smallSpec();
  small.ground = false;
  const double halfWidth = 5.0 * std::tan(glm::radians(45.0) / 2.0) * 160.0 / 120.0;
  Frame g;
  addParticle(g, {float(-halfWidth - 0.3), 0.0f, 0.0f}, kGreen, 0.6f);
  const Image side = renderOnce(small, cam, g);
  EXPECT_TRUE(isGreen(side.pixel(0, 60)));
  EXPECT_TRUE(isGreen(side.pixel(5, 60)));
  EXPECT_FALSE(isGreen(side.pixel(40, 60)));
}

TEST(Render, SameFrameGivesIdenticalPixels) {
  Frame f;
  for (int i = 0; i < 200; ++i) {
    const float a = float(i) * 0.37f;
    addParticle(f, {std::cos(a) * 1.5f, 0.1f + 0.01f * float(i), std::sin(a) * 1.5f},
                {0.5f + 0.5f * std::sin(a), 0.5f, 0.5f + 0.5f * std::cos(a)},
                0.05f + 0.001f * static_cast<float>(i));
  }
  const RenderSpec spec = smallSpec();
  const CameraSpec cam;
  Renderer r(spec, cam);
  Image a, b;
  r.render(f);
  r.readback(a);
  r.render(f);
  r.readback(b);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(renderOnce(spec, cam, f).rgba, a.rgba) << "a second renderer differs";
}

// submit() + readback() is render() + readback() with the wait moved: the same pixels, frame
// after frame, and render() still works after it.
TEST(Render, SubmitThenReadbackGivesTheSamePixelsAsRender) {
  const RenderSpec spec = smallSpec();
  const CameraSpec cam;
  std::vector<Frame> frames(3);
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 100 * (k + 1); ++i) {
      const float a = float(i) * 0.29f + float(k);
      addParticle(frames[k], {std::sin(a) * 1.8f, 0.8f + std::cos(a * 1.7f), std::cos(a)},
                  {0.2f, 0.5f + 0.1f * float(k), 0.9f}, 0.04f);
    }
  Renderer r(spec, cam);
  for (int k = 0; k < 3; ++k) {
    Image img;
    r.submit(frames[k]);
    r.readback(img);
    EXPECT_EQ(img.rgba, renderOnce(spec, cam, frames[k]).rgba) << "frame " << k;
  }
  Image waited, plain;
  r.submit(frames[1]);
  r.waitSubmitted();
  r.waitSubmitted();  // nothing left to wait for
  r.readback(waited);
  r.render(frames[1]);
  r.readback(plain);
  EXPECT_EQ(waited.rgba, plain.rgba);
}

// GL_MESA_pack_invert (when the GL has it) and the flip copy give the same upright image, for
// an odd height too (a middle row that stays).
TEST(Render, PackInvertAndTheFlipCopyGiveTheSameImage) {
  RenderSpec spec = smallSpec(161, 121);
  Frame f;
  addParticle(f, {0, 1.2f, 0}, kBlue, 0.3f);
  addParticle(f, {-1.0f, 0.2f, 0}, kRed, 0.2f);
  const Image dflt = renderOnce(spec, frontCamera(), f);
  setenv("PARTSIM_GL_PACK_INVERT", "0", 1);
  const Image flipped = renderOnce(spec, frontCamera(), f);
  unsetenv("PARTSIM_GL_PACK_INVERT");
  ASSERT_FALSE(dflt.empty());
  EXPECT_EQ(dflt.rgba, flipped.rgba);
}

TEST(Render, NoParticlesShowsJustGroundAndBackground) {
  const RenderSpec spec = smallSpec();
  const Image img = renderOnce(spec, CameraSpec{}, Frame{});
  const std::uint8_t* top = img.pixel(80, 0);
  EXPECT_NEAR(top[0], bg(spec.background[0]), 1);
  EXPECT_NEAR(top[2], bg(spec.background[2]), 1);
  EXPECT_TRUE(isGrey(img.pixel(80, 110)));
  // The checker is there: the bottom rows hold two distinct ground shades.
  int light = 0, dark = 0;
  for (int x = 0; x < 160; ++x) {
    const int r = img.pixel(x, 115)[0];
    light += r > 0.5 * 255 * (spec.groundColorA[0] + spec.groundColorB[0]) * 0.9 + 2;
    dark += r < 0.5 * 255 * (spec.groundColorA[0] + spec.groundColorB[0]) * 0.9 - 2;
  }
  EXPECT_GT(light, 20);
  EXPECT_GT(dark, 20);

  RenderSpec noGround = spec;
  noGround.ground = false;
  const Image empty = renderOnce(noGround, CameraSpec{}, Frame{});
  for (std::size_t i = 0; i < empty.rgba.size(); i += 4) {
    ASSERT_EQ(empty.rgba[i], bg(spec.background[0])) << i;
    ASSERT_EQ(empty.rgba[i + 2], bg(spec.background[2])) << i;
  }
}

TEST(Render, ChangingParticleCountsMatchFreshRenders) {
  const RenderSpec spec = smallSpec();
  const CameraSpec cam;
  std::vector<Frame> frames(4);
  const int counts[4] = {300, 3, 0, 1000};
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < counts[k]; ++i) {
      const float a = float(i * (k + 1)) * 0.61f;
      addParticle(frames[k], {std::sin(a) * 2.0f, 1.0f + std::cos(a * 1.3f), std::cos(a)},
                  {0.9f, 0.6f, 0.1f}, 0.03f + 0.02f * float(k));
    }
  Renderer r(spec, cam);
  for (int k = 0; k < 4; ++k) {
    Image img;
    r.render(frames[k]);
    r.readback(img);
    EXPECT_EQ(img.rgba, renderOnce(spec, cam, frames[k]).rgba) << "frame with " << counts[k];
  }
}

// With a still camera each frame copies back only the rectangle the previous frame drew over
// (its particles' sprites and its shadows), and the read-back resolves only what changed since
// the last resolve (that rectangle and the frame's own). Frames that move particles everywhere the
// rectangle could be wrong: across the viewport's edges, nearer than the near plane, huge
// (the quad path), tiny and far (the minimum splat), high above the ground (drop shadows only),
// then none; each must equal a fresh renderer's picture of it (which draws its background),
// with and without MSAA.
TEST(Render, CopyingBackOnlyWhereTheLastFrameDrewMatchesFreshRenders) {
  const CameraSpec cam = camera({0.0f, 1.5f, 5.0f}, {0.0f, 0.5f, 0.0f});
  std::vector<Frame> frames(7);
  for (int i = 0; i < 40; ++i) {  // a ring wider than the view, low: shadows past its edges
    const float a = float(i) * 0.157f;
    addParticle(frames[0], {std::cos(a) * 4.0f, 0.05f, std::sin(a) * 4.0f}, kRed, 0.08f);
  }
  addParticle(frames[1], {0.0f, 1.5f, 4.95f}, kGreen, 0.2f);  // around the eye
  addParticle(frames[1], {1.0f, 0.3f, 0.5f}, kBlue, 0.05f);
  addParticle(frames[2], {0.0f, 0.8f, 2.0f}, kGreen, 1.2f);  // fills the view: quads
  for (int i = 0; i < 200; ++i)                              // far and tiny: minimum splat
    addParticle(frames[3], {float(i % 20) - 10.0f, 0.2f * float(i / 20), -40.0f}, kBlue, 0.001f);
  addParticle(frames[4], {-1.5f, 3.0f, 2.0f}, kRed, 0.05f);  // high: drop shadow only
  addParticle(frames[4], {2.6f, 0.4f, 0.0f}, kGreen, 0.3f);  // at the right edge
  // frames[5]: nothing; frames[6]: the ring again after nothing
  frames[6] = frames[0];
  for (int msaa : {4, 1}) {
    RenderSpec spec = smallSpec(160, 120);
    spec.msaa = msaa;
    Renderer r(spec, cam);
    for (int pass = 0; pass < 2; ++pass)  // the second time round every frame is restored
      for (std::size_t k = 0; k < frames.size(); ++k) {
        Image img;
        r.render(frames[k]);
        r.readback(img);
        EXPECT_EQ(img.rgba, renderOnce(spec, cam, frames[k]).rgba)
            << "msaa " << msaa << ", frame " << k << ", pass " << pass;
      }
    Image skipped;  // a frame drawn and never read back: the next read resolves its part too
    r.render(frames[0]);
    r.render(frames[5]);
    r.readback(skipped);
    EXPECT_EQ(skipped.rgba, renderOnce(spec, cam, frames[5]).rgba) << "msaa " << msaa;
  }
}

TEST(Render, OddSizeWithAndWithoutMultisampling) {
  for (int msaa : {4, 1}) {
    RenderSpec spec = smallSpec(161, 121);
    spec.msaa = msaa;
    spec.ground = false;
    Frame f;
    addParticle(f, {0, 0, 0}, kRed, 0.3f);
    const Image img = renderOnce(spec, frontCamera(), f);
    ASSERT_EQ(img.width, 161);
    ASSERT_EQ(img.height, 121);
    ASSERT_EQ(img.rgba.size(), 161u * 121u * 4u);
    EXPECT_TRUE(isRed(img.pixel(80, 60))) << "msaa " << msaa;
    // Symmetric about the centre pixel: the image is neither shifted nor flipped.
    int left = 0, right = 0, up = 0, down = 0;
    for (int y = 0; y < 121; ++y)
      for (int x = 0; x < 161; ++x) {
        if (!notBackground(img.pixel(x, y))) continue;
        left += x<80, right += x> 80, up += y<60, down += y> 60;
      }
    EXPECT_NEAR(left, right, 3) << "msaa " << msaa;
    EXPECT_NEAR(up, down, 3) << "msaa " << msaa;

    spec.ground = true;
    spec.groundHeight = -0.5f;
    const Image withGround = renderOnce(spec, frontCamera(), f);
    EXPECT_TRUE(isRed(withGround.pixel(80, 60))) << "msaa " << msaa;
    EXPECT_TRUE(isGrey(withGround.pixel(0, 120))) << "msaa " << msaa;
    EXPECT_TRUE(isGrey(withGround.pixel(160, 120))) << "msaa " << msaa;
  }
}

TEST(Render, ImageRowZeroIsTheTop) {
  RenderSpec spec = smallSpec();
  spec.ground = false;
  Frame f;
  addParticle(f, {0, 1.2f, 0}, kBlue, 0.3f);  // above the target: upper half of the image
  const Image img = renderOnce(spec, frontCamera(), f);
  int upper = 0, lower = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) (y < 60 ? upper : lower) += isBlue(img.pixel(x, y));
  EXPECT_GT(upper, 100);
  EXPECT_EQ(lower, 0);
}

// A renderer made on one thread can draw on another (it makes its context current there).
TEST(Render, WorksFromAnotherThread) {
  Frame f;
  addParticle(f, {0, 0, 0}, kRed, 0.4f);
  const RenderSpec spec = smallSpec();
  Renderer r(spec, frontCamera());
  Image here, there;
  r.render(f);
  r.readback(here);
  std::thread worker([&] {
    r.render(f);
    r.readback(there);
  });
  worker.join();
  EXPECT_EQ(here.rgba, there.rgba);
  Image again;
  r.render(f);
  r.readback(again);
  EXPECT_EQ(here.rgba, again.rgba);
}

TEST(Render, DescriptionNamesTheBackend) {
  Renderer r(smallSpec(), CameraSpec{});
  const std::string d = r.description();
  EXPECT_NE(d.find("OSMesa"), std::string::npos) << d;
  EXPECT_NE(d.find("GL "), std::string::npos) << d;
}

TEST(Render, MismatchedFrameArraysAreARunError) {
  Renderer r(smallSpec(), CameraSpec{});
  Frame f;
  addParticle(f, {0, 0, 0}, kRed, 0.3f);
  f.colors.pop_back();
  EXPECT_THROW(r.render(f), RunError);
}

TEST(Render, DegenerateCameraIsAnInputError) {
  CameraSpec cam;
  cam.target = cam.eye;
  EXPECT_THROW(Renderer(smallSpec(), cam), InputError);
  CameraSpec straightDown;
  straightDown.eye = {0, 5, 0};
  straightDown.target = {0, 0, 0};
  EXPECT_THROW(Renderer(smallSpec(), straightDown), InputError);  // up parallel to view
  EXPECT_THROW(Renderer(smallSpec(0, 120), CameraSpec{}), InputError);
}

TEST(GLProgram, BrokenShaderNamesTheFileAndQuotesTheDriver) {
  auto context = createGLContext();
  const ShaderStage vert{"fine.vert.glsl",
                         "#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n", ""};
  const ShaderStage frag{
      "broken.frag.glsl",
      "#version 330 core\nout vec4 o;\nvoid main() { o = vec4(undeclared_thing); }\n", ""};
  try {
    GLProgram p(vert, frag);
    FAIL() << "a broken shader compiled";
  } catch (const RunError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("broken.frag.glsl"), std::string::npos) << what;
    EXPECT_NE(what.find("undeclared_thing"), std::string::npos) << what;  // from the driver log
    EXPECT_NE(what.find("error"), std::string::npos) << what;
  }
  // With defines inserted after #version, the driver's line numbers still match the file.
  const ShaderStage withDefine{"broken.frag.glsl", frag.source, "SOME_FLAG 1"};
  try {
    GLProgram p(vert, withDefine);
    FAIL() << "a broken shader compiled";
  } catch (const RunError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("0:3("), std::string::npos) << what;
  }
}

TEST(GLProgram, GLErrorsAndMissingShadersAreRunErrors) {
  auto context = createGLContext();
  EXPECT_NO_THROW(checkGLError("nothing yet"));
  glEnable(0x7fff);  // not a capability: GL_INVALID_ENUM
  try {
    checkGLError("the test pass");
    FAIL() << "no error reported";
  } catch (const RunError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("the test pass"), std::string::npos) << what;
    EXPECT_NE(what.find("GL_INVALID_ENUM"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(checkGLError("after the error was reported"));

  try {
    shaderSource("no_such_shader.vert.glsl");
    FAIL();
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_shader.vert.glsl"), std::string::npos);
  }
  EXPECT_NO_THROW(shaderSource("sphere.frag.glsl"));
  GLProgram p = GLProgram::fromFiles("sphere.vert.glsl", "sphere.frag.glsl");
  EXPECT_THROW(p.uniform("u_no_such_uniform"), RunError);
}

}  // namespace
}  // namespace partsim
