// test_cache.cpp — the frame cache of `simulate --cache` (io/frame_cache.h): frames and trace
// rows come back bit for bit (encoded in-process, and written by the CLI against an
// independent in-process simulation), a trace from the cache equals `simulate --trace`, every
// kind of damage (flipped byte, truncation, version, another scene or seed, a frame from
// another cache, a range outside it) is exit 2 naming the file and leaves the output as it
// was, and the cache is compact.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "io/frame_cache.h"
#include "io/png.h"
#include "io/png_sink.h"
#include "scene/overrides.h"
#include "scene/world_builder.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

template <class T>
::testing::AssertionResult sameBits(const std::vector<T>& a, const std::vector<T>& b,
                                    const char* what) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << what << ": " << a.size() << " vs " << b.size();
  if (!a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) != 0)
    return ::testing::AssertionFailure() << what << " differ";
  return ::testing::AssertionSuccess();
}

void expectSameFrame(const Frame& a, const Frame& b, const TraceRows& ra, const TraceRows& rb) {
  EXPECT_EQ(a.index, b.index);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.time), std::bit_cast<std::uint64_t>(b.time));
  EXPECT_TRUE(sameBits(a.positions, b.positions, "positions"));
  EXPECT_TRUE(sameBits(a.colors, b.colors, "colors"));
  EXPECT_TRUE(sameBits(a.radii, b.radii, "radii"));
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    EXPECT_TRUE(sameBits(a.meshes[i].positions, b.meshes[i].positions, "mesh positions"));
    EXPECT_TRUE(sameBits(a.meshes[i].indices, b.meshes[i].indices, "mesh indices"));
    EXPECT_EQ(a.meshes[i].frontColor, b.meshes[i].frontColor);
    EXPECT_EQ(a.meshes[i].backColor, b.meshes[i].backColor);
  }
  ASSERT_EQ(a.trails.size(), b.trails.size());
  for (std::size_t i = 0; i < a.trails.size(); ++i) {
    EXPECT_TRUE(sameBits(a.trails[i].points, b.trails[i].points, "trail points"));
    EXPECT_TRUE(sameBits(a.trails[i].colors, b.trails[i].colors, "trail colors"));
    EXPECT_TRUE(sameBits(a.trails[i].offsets, b.trails[i].offsets, "trail offsets"));
    EXPECT_EQ(a.trails[i].width, b.trails[i].width);
    EXPECT_EQ(a.trails[i].fade, b.trails[i].fade);
  }
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  for (std::size_t i = 0; i < a.spheres.size(); ++i) {
    EXPECT_EQ(a.spheres[i].center, b.spheres[i].center);
    EXPECT_EQ(a.spheres[i].radius, b.spheres[i].radius);
    EXPECT_EQ(a.spheres[i].color, b.spheres[i].color);
  }
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (std::size_t i = 0; i < a.boxes.size(); ++i) {
    EXPECT_EQ(a.boxes[i].min, b.boxes[i].min);
    EXPECT_EQ(a.boxes[i].max, b.boxes[i].max);
    EXPECT_EQ(a.boxes[i].color, b.boxes[i].color);
    EXPECT_EQ(a.boxes[i].opacity, b.boxes[i].opacity);
  }
  ASSERT_EQ(a.planes.size(), b.planes.size());
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    EXPECT_TRUE(sameBits(std::vector<float>(a.planes[i].center.begin(), a.planes[i].center.end()),
                         std::vector<float>(b.planes[i].center.begin(), b.planes[i].center.end()),
                         "plane centre"));
    EXPECT_EQ(a.planes[i].u, b.planes[i].u);
    EXPECT_EQ(a.planes[i].v, b.planes[i].v);
    EXPECT_EQ(a.planes[i].color, b.planes[i].color);
    EXPECT_EQ(a.planes[i].opacity, b.planes[i].opacity);
  }
  EXPECT_EQ(std::bit_cast<std::uint64_t>(ra.t), std::bit_cast<std::uint64_t>(rb.t));
  EXPECT_TRUE(sameBits(ra.ids, rb.ids, "ids"));
  EXPECT_TRUE(sameBits(ra.x, rb.x, "x"));
  EXPECT_TRUE(sameBits(ra.v, rb.v, "v"));
}

// A frame with every layer, values chosen to exercise all bytes (negative zero, denormals,
// huge and tiny magnitudes), positions NOT the float of x (so they are stored themselves).
void handMadeFrame(Frame& f, TraceRows& r) {
  f.index = 7;
  f.time = 0.23333333333333334;
  const float specials[] = {-0.0f, 1e-40f, 3.4e38f, -1.17549435e-38f, 0.1f, 12345.678f};
  for (int i = 0; i < 30; ++i) {
    f.positions.push_back(specials[i % 6] * (i % 2 ? 1.0f : -1.0f));
    f.colors.push_back(static_cast<float>(i) / 29.0f);
  }
  f.radii = {0.01f, 0.02f, 0.5f, 0.01f, 0.01f, 0.3f, 0.01f, 0.01f, 0.01f, 0.2f};
  MeshDraw m;
  m.positions = {0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f, 8.5f};
  m.indices = {0, 1, 2, 2, 1, 0};
  m.frontColor = {0.1f, 0.2f, 0.3f};
  m.backColor = {0.4f, 0.5f, 0.6f};
  f.meshes = {m, MeshDraw{}};
  TrailDraw t;
  t.points = {1.f, 2.f, 3.f, 4.f, 5.f, 6.f};
  t.colors = {0.f, 0.5f, 1.f, 1.f, 0.5f, 0.f};
  t.offsets = {0, 2};
  t.width = 3.5f;
  TrailDraw lines = t;
  lines.fade = false;  // constraint lines
  f.trails = {t, lines};
  f.spheres = {SphereDraw{{1.f, 2.f, 3.f}, 0.75f, {0.9f, 0.8f, 0.7f}}};
  f.boxes = {BoxDraw{{-1.f, 0.f, -2.f}, {1.f, 0.5f, 3.f}, {0.2f, 0.3f, 0.4f}, 0.25f}, BoxDraw{}};
  f.planes = {
      PlaneDraw{{0.f, 1e-40f, -0.f}, {2.f, 0.f, 0.f}, {0.f, 0.f, 1.5f}, {0.5f, 0.6f, 0.7f}, 1.0f}};
  r.t = f.time;
  for (std::uint64_t i = 0; i < 10; ++i) {
    r.ids.push_back(3 * i + 1000000007ull);
    for (int k = 0; k < 3; ++k) {
      r.x.push_back(
          std::ldexp(1.0 + 1e-3 * static_cast<double>(i), static_cast<int>(i) * 70 - 300));
      r.v.push_back(k == 0 ? -0.0 : 1.0 / 3.0 + static_cast<double>(i));
    }
  }
}

TEST(FrameCacheFormat, EncodeDecodeIsBitExactForEveryLayer) {
  Frame f;
  TraceRows r;
  handMadeFrame(f, r);
  const std::string bytes = encodeFrame(f, r, 0x1234);
  Frame g;
  TraceRows q;
  decodeFrame(bytes, "hand-made", g, q, 7, 0x1234);
  expectSameFrame(f, g, r, q);

  // Positions that are the float of x are derived on reading (not stored): still exact, and
  // the file is smaller by at least most of their 12 bytes per particle.
  Frame d = f;
  d.positions.clear();
  for (double x : r.x) d.positions.push_back(static_cast<float>(x));
  const std::string derived = encodeFrame(d, r, 0x1234);
  decodeFrame(derived, "derived", g, q);
  expectSameFrame(d, g, r, q);
  EXPECT_LT(derived.size(), encodeFrame(f, r, 0x1234).size());

  // An empty frame (no particles yet) round-trips too.
  const std::string empty = encodeFrame(Frame{}, TraceRows{}, 9);
  decodeFrame(empty, "empty", g, q, 0, 9);
  expectSameFrame(Frame{}, g, TraceRows{}, q);
}

TEST(FrameCacheFormat, ManifestRoundTripsAndRejectsEdits) {
  CacheManifest m;
  m.partsimVersion = "0.1.0";
  m.scene = "s";
  m.sceneFile = "/a b/s.toml";
  m.sceneHash = "00000000deadbeef";
  m.fps = 24;
  m.duration = 0.1 + 0.2;  // not a short decimal: must come back exactly
  m.dt = 1.0 / 3.0;
  m.integrator = "rk4";
  m.seed = 18446744073709551615ull;
  m.frames = 9;
  m.width = 161;
  m.height = 91;
  m.camera = "eye=0,2,6 target=0,1,0 up=0,1,0 fov=45";
  m.look = "drop_shadows=1 drop_lines=1 drop_line_min_height=0.5 min_splat=0 motion_blur=4";
  m.videoCrf = 23;
  m.videoPreset = "medium";
  m.key = 0xfedcba9876543210ull;
  const std::string text = manifestText(m);
  const CacheManifest back = parseManifest(text, "manifest");
  EXPECT_EQ(back.sceneFile, m.sceneFile);
  EXPECT_EQ(back.duration, m.duration);
  EXPECT_EQ(back.dt, m.dt);
  EXPECT_EQ(back.seed, m.seed);
  EXPECT_EQ(back.key, m.key);
  EXPECT_EQ(back.width, 161);
  EXPECT_EQ(back.frames, 9);
  EXPECT_EQ(back.camera, m.camera);
  EXPECT_EQ(back.look, m.look);
  EXPECT_EQ(back.videoCrf, 23);
  EXPECT_EQ(back.videoPreset, "medium");
  std::string edited = text;
  edited.replace(edited.find("fps 24"), 6, "fps 25");
  try {
    parseManifest(edited, "c/manifest");
    ADD_FAILURE() << "an edited manifest was accepted";
  } catch (const InputError& e) {
    EXPECT_CONTAINS(std::string(e.what()), "c/manifest: checksum mismatch");
  }
}

// The cache `partsim simulate --cache` writes holds, frame by frame, exactly what an
// independent in-process simulation of the same scene fills (trails: springs; meshes with
// hidden particles: cloth; an emitter: fountain).
TEST(FrameCacheCli, CacheHoldsTheSimulatedFramesBitForBit) {
  const fs::path dir = freshDir("cache_bits");
  for (const char* name : {"fountain", "springs", "cloth"}) {
    SCOPED_TRACE(name);
    const std::string cache = (dir / name).string();
    const CliResult r =
        run("simulate " + scenePath(name) + " --duration 0.3 --cache " + cache + " --quiet");
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_CONTAINS(r.out, "frame cache: 10 frames");

    Overrides o;
    o.duration = 0.3;
    const SceneSpec spec = loadScene(scenePath(name), o);
    auto lanes = buildLanes(spec);
    ASSERT_EQ(lanes.size(), 1u);
    const FrameCacheReader reader(cache);
    ASSERT_EQ(reader.manifest().frames, spec.frameCount());
    EXPECT_EQ(reader.manifest().scene, spec.name);
    Frame want, scratch, got;
    TraceRows wantRows, gotRows;
    // From the first frame of a [scene] preroll (the fountain's), simulated but not cached.
    const int first = -spec.prerollFrames();
    for (int k = first; k < spec.frameCount(); ++k) {
      if (k > first) lanes.front()->advanceTo(spec.frameTime(k));
      fillLanesFrame(spec, lanes, want, scratch);
      if (k < 0) continue;
      want.index = k;
      const ParticleSystem& ps = lanes.front()->particles;
      wantRows.t = ps.t;
      wantRows.ids = ps.id;
      wantRows.x = ps.x;
      wantRows.v = ps.v;
      reader.read(k, got, gotRows);
      SCOPED_TRACE("frame " + std::to_string(k));
      expectSameFrame(want, got, wantRows, gotRows);
    }
    if (std::string(name) == "springs") {
      EXPECT_FALSE(got.trails.empty());
    }
    if (std::string(name) == "cloth") {
      EXPECT_FALSE(got.meshes.empty());
    }
  }
}

// `render --from-cache --trace` (no simulation) writes the same bytes as `simulate --trace`,
// for one world and for a [compare] scene (lanes merged by id).
TEST(FrameCacheCli, TraceFromTheCacheEqualsSimulateTrace) {
  const fs::path dir = freshDir("cache_trace");
  for (const char* name : {"fountain", "orbit-compare"}) {
    SCOPED_TRACE(name);
    const std::string s = scenePath(name), c = (dir / name).string();
    const std::string flags = " --duration 0.5 --quiet";
    const std::string a = (dir / (std::string(name) + "_sim.csv")).string();
    const std::string b = (dir / (std::string(name) + "_cache.csv")).string();
    ASSERT_EQ(run("simulate " + s + flags + " --trace " + a).status, 0);
    ASSERT_EQ(run("simulate " + s + flags + " --cache " + c).status, 0);
    const CliResult r =
        run("render " + s + flags + " --from-cache " + c + " --no-png --no-video --trace " + b);
    ASSERT_EQ(r.status, 0) << r.out;
    const std::string ta = readFile(a), tb = readFile(b);
    EXPECT_GT(std::count(ta.begin(), ta.end(), '\n'), 16);
    EXPECT_TRUE(ta == tb) << "traces differ";
  }
}

// ---- damage: exit 2, the message names the file and what is wrong, nothing is written ----

class CacheDamage : public ::testing::Test {
 protected:
  // A folder per test: CTest runs the tests of this file in parallel processes.
  void SetUp() override {
    base_ = freshDir(std::string("cache_damage_") +
                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const CliResult r =
        run("simulate " + scenePath("fountain") + kFlags + " --cache " + (base_ / "good").string());
    ASSERT_EQ(r.status, 0) << r.out;
  }
  // A fresh copy of the good cache, and an output folder holding an earlier frame.
  fs::path copyCache(const std::string& name) {
    const fs::path c = base_ / name;
    fs::remove_all(c);
    fs::copy(base_ / "good", c, fs::copy_options::recursive);
    out_ = base_ / (name + "_out");
    fs::remove_all(out_);
    fs::create_directories(out_);
    writeFile(out_ / "frame_00000.png", "earlier");
    return c;
  }
  // Renders from `cache`; expects exit 2 naming `needle` and the output folder untouched.
  void expectRejected(const fs::path& cache, const std::string& needle,
                      const std::string& extra = "", const std::string& scene = "") {
    const CliResult r = run("render " + (scene.empty() ? scenePath("fountain") : scene) + kFlags +
                            " --from-cache " + cache.string() + " -o " + out_.string() + extra);
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_CONTAINS(r.out, needle);
    EXPECT_EQ(listDir(out_), std::set<std::string>{"frame_00000.png"});
    EXPECT_EQ(readFile(out_ / "frame_00000.png"), "earlier");
  }
  static void poke(const fs::path& file, std::size_t at, char value) {
    std::string b = readFile(file);
    ASSERT_LT(at, b.size());
    b[at] = value;
    std::ofstream(file, std::ios::binary | std::ios::trunc) << b;
  }
  static constexpr const char* kFlags = " --size 64x36 --duration 0.5 --quiet";
  fs::path base_, out_;
};

TEST_F(CacheDamage, FlippedPayloadByteIsAChecksumMismatchNamingTheFile) {
  const fs::path c = copyCache("flip");
  const fs::path f = c / "frame_00005.state";
  const std::string b = readFile(f);
  poke(f, b.size() / 2, static_cast<char>(b[b.size() / 2] ^ 0x10));
  expectRejected(c, f.string() + ": payload checksum mismatch");
}

TEST_F(CacheDamage, FlippedHeaderByteIsAHeaderChecksumMismatch) {
  const fs::path c = copyCache("header");
  const fs::path f = c / "frame_00002.state";
  poke(f, 30, static_cast<char>(readFile(f)[30] ^ 0x01));
  expectRejected(c, f.string() + ": header checksum mismatch");
}

TEST_F(CacheDamage, TruncatedAndMissingFramesAreNamed) {
  const fs::path c = copyCache("truncated");
  const fs::path f = c / "frame_00007.state";
  const std::string b = readFile(f);
  std::ofstream(f, std::ios::binary | std::ios::trunc) << b.substr(0, b.size() / 2);
  expectRejected(c, f.string() + ": truncated");
  std::ofstream(f, std::ios::binary | std::ios::trunc) << b.substr(0, 20);
  expectRejected(c, f.string() + ": truncated");
  fs::remove(f);
  expectRejected(c, f.string() + ": cannot open");
}

TEST_F(CacheDamage, OtherFormatVersionsAreRejectedByVersion) {
  const fs::path c = copyCache("version");
  // A frame file of version 5 with a consistent header checksum.
  const fs::path f = c / "frame_00003.state";
  std::string b = readFile(f);
  b[8] = 5;
  const auto sum =
      static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(b.data()), 56));
  std::memcpy(&b[56], &sum, 4);
  std::ofstream(f, std::ios::binary | std::ios::trunc) << b;
  expectRejected(c, f.string() + ": frame-cache format version 5, this partsim reads version 4");
  // A manifest of version 5.
  const fs::path c2 = copyCache("version_manifest");
  std::string m = readFile(c2 / "manifest");
  m.replace(0, std::string("partsim-frame-cache 4").size(), "partsim-frame-cache 5");
  writeFile(c2 / "manifest", m);
  expectRejected(c2, (c2 / "manifest").string() + ": frame-cache format version 5");
}

TEST_F(CacheDamage, AnotherSceneOrSettingOrCacheIsAMismatch) {
  const fs::path c = copyCache("mismatch");
  // The same scene file with one more comment line is another scene file.
  const std::string edited =
      writeFile(base_ / "fountain_edited.toml", readFile(scenePath("fountain")) + "# edited\n");
  expectRejected(c, (c / "manifest").string() + ": the cache was made from a different scene file",
                 "", edited);
  // A flag that contradicts the cache names both values.
  const std::string cache = " contradicts the frame cache " + c.string() + ", made with ";
  expectRejected(c, "--seed 99" + cache + "--seed 7", " --seed 99");
  expectRejected(c, "--dt 0.001" + cache + "--dt 0.002", " --dt 0.001");
  expectRejected(c, "--fps 24" + cache + "--fps 30", " --fps 24");
  expectRejected(c, "--integrator rk4" + cache + "--integrator symplectic-euler",
                 " --integrator rk4");
  // A frame file of another cache (another seed) copied in.
  const fs::path other = base_ / "other_seed";
  ASSERT_EQ(
      run("simulate " + scenePath("fountain") + kFlags + " --seed 99 --cache " + other.string())
          .status,
      0);
  fs::copy_file(other / "frame_00004.state", c / "frame_00004.state",
                fs::copy_options::overwrite_existing);
  expectRejected(c, (c / "frame_00004.state").string() + ": belongs to another cache");
}

TEST_F(CacheDamage, EditedManifestAndRangesOutsideTheCacheAreRejected) {
  const fs::path c = copyCache("manifest");
  std::string m = readFile(c / "manifest");
  m.replace(m.find("frames 16"), 9, "frames 17");
  writeFile(c / "manifest", m);
  expectRejected(c, (c / "manifest").string() + ": checksum mismatch");
  const fs::path c2 = copyCache("range");
  expectRejected(c2, "--frames 10:16: outside the cache " + c2.string() + "'s frames 0:15",
                 " --frames 10:16");
  expectRejected(c2, "--frames: expected A:B", " --frames 3-4");
  expectRejected(base_ / "no_such_cache", "no such folder");
}

// The cache is replaced as a whole: a folder that is not a cache is never overwritten, and a
// finished replacement leaves no staging folder behind.
TEST_F(CacheDamage, SimulateReplacesOnlyCachesAndLeavesNoStaging) {
  const fs::path notCache = base_ / "photos";
  fs::create_directories(notCache);
  writeFile(notCache / "holiday.jpg", "jpeg");
  const CliResult r =
      run("simulate " + scenePath("fountain") + kFlags + " --cache " + notCache.string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_CONTAINS(r.out, "is not a partsim frame cache");
  EXPECT_EQ(listDir(notCache), std::set<std::string>{"holiday.jpg"});

  const fs::path c = copyCache("replace");
  ASSERT_EQ(
      run("simulate " + scenePath("fountain") + kFlags + " --seed 3 --cache " + c.string()).status,
      0);
  EXPECT_CONTAINS(readFile(c / "manifest"), "\nseed 3\n");
  for (const auto& e : fs::directory_iterator(base_))
    EXPECT_EQ(e.path().filename().string().find("partsim-staging"), std::string::npos) << e.path();
}

// The manifest records what simulate was given (scene file, duration, size, ...): a render from
// the cache with no scene and no flags draws the frames of `render SCENE FLAGS`, assemble
// --cache encodes its MP4, and a flag or a frame that contradicts the cache is an error naming
// both values.
TEST(FrameCacheCli, RenderAndAssembleTakeTheSettingsFromTheCache) {
  const fs::path dir = freshDir("cache_settings");
  const std::string s = scenePath("springs"), flags = " --size 160x90 --duration 1 --quiet";
  const fs::path c = dir / "c", full = dir / "full", out = dir / "out";
  ASSERT_EQ(run("simulate " + s + flags + " --cache " + c.string()).status, 0);
  const CacheManifest m = FrameCacheReader(c.string()).manifest();
  EXPECT_EQ(m.sceneFile, fs::absolute(s).lexically_normal().string());
  EXPECT_EQ(m.width, 160);
  EXPECT_EQ(m.height, 90);
  EXPECT_EQ(m.duration, 1.0);
  EXPECT_EQ(m.frames, 31);
  EXPECT_EQ(m.camera, "eye=0,1.3,4.2 target=0,1,0 up=0,1,0 fov=45");  // springs.toml's [camera]
  EXPECT_EQ(m.videoCrf, 20);
  EXPECT_EQ(m.videoPreset, "veryfast");

  ASSERT_EQ(run("render " + s + flags + " -o " + full.string()).status, 0);
  const CliResult r = run("render --from-cache " + c.string() + " --quiet -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "at 160x90");
  for (int k : {0, 15, 30}) {
    const std::string n = PngSink::frameName(k);
    EXPECT_TRUE(readFile(full / n) == readFile(out / n)) << n;
  }
  fs::remove(out / "springs.mp4");
  const CliResult a = run("assemble " + out.string() + " --cache " + c.string() + " --quiet");
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_TRUE(readFile(out / "springs.mp4") == readFile(full / "springs.mp4"));

  const std::string cache = " contradicts the frame cache " + c.string() + ", made with ";
  CliResult bad = run("render --from-cache " + c.string() + " --size 320x180 -o " + out.string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_CONTAINS(bad.out, "--size 320x180" + cache + "--size 160x90");
  bad = run("assemble " + out.string() + " --cache " + c.string() + " --duration 2");
  EXPECT_EQ(bad.status, 2);
  EXPECT_CONTAINS(bad.out, "--duration 2" + cache + "--duration 1");
  bad = run("assemble " + out.string() + " --cache " + c.string() + " --scene " +
            scenePath("bounce"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_CONTAINS(bad.out, "--scene " + scenePath("bounce") + " (content hash");
  // Frames of another size than the cache's (a shard given the wrong --size).
  writePng((out / "frame_00000.png").string(), Image(320, 180));
  bad = run("assemble " + out.string() + " --cache " + c.string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_CONTAINS(bad.out, "frame_00000.png: 320x180, the frame cache " + c.string() +
                               " draws its frames at 160x90");

  // The scene file named by the manifest is gone: render asks for it.
  const std::string copy = writeFile(dir / "moved.toml", readFile(s));
  const fs::path c2 = dir / "c2";
  ASSERT_EQ(run("simulate " + copy + flags + " --cache " + c2.string()).status, 0);
  fs::remove(copy);
  bad = run("render --from-cache " + c2.string() + " -o " + out.string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_CONTAINS(bad.out, "the scene file " + fs::absolute(copy).string() +
                               " the cache was made from is not there");
}

// Compact: exact doubles (x, v: 48 bytes) plus the drawable floats (colour, radius: 16 bytes;
// positions are derived from x) and the id would be 72 bytes per particle stored plainly;
// byte planes + deflate keep the fountain at most 60 bytes per particle per frame (measured:
// 55.2 over its first second, 52.4 over 4 s).
TEST(FrameCacheCli, FountainCacheIsAtMost60BytesPerParticle) {
  const fs::path dir = freshDir("cache_size");
  const std::string c = (dir / "c").string();
  ASSERT_EQ(run("simulate " + scenePath("fountain") + " --duration 1 --quiet --cache " + c).status,
            0);
  const FrameCacheReader reader(c);
  std::uint64_t bytes = 0, particles = 0;
  Frame f;
  TraceRows rows;
  for (int k = 0; k < reader.manifest().frames; ++k) {
    bytes += fs::file_size(reader.framePath(k));
    reader.read(k, f, rows);
    particles += rows.count();
  }
  ASSERT_GT(particles, 10000u);
  const double perParticle = static_cast<double>(bytes) / static_cast<double>(particles);
  RecordProperty("bytes_per_particle", std::to_string(perParticle));
  EXPECT_LE(perParticle, 60.0);
  EXPECT_EQ(reader.manifest().bytes, bytes);
}

}  // namespace
