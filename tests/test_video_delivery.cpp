// Delivery of a render (issue "videos that teach", Delivery): `render --crf/--preset`,
// `--max-size` / `[video] max_size` (the MP4 fits the limit at the lowest CRF that fits),
// `--gif`, `[video] chroma = "444"`, and `assemble --max-size`. Every MP4 and GIF is decoded
// back with libav (probeVideo) to check what it holds.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "app/memory_estimate.h"
#include "core/byte_size.h"
#include "io/gif_sink.h"
#include "io/image_diff.h"
#include "io/png.h"
#include "io/video_sink.h"
#include "test_helpers.h"

namespace fs = std::filesystem;

namespace partsim {
namespace {

using testutil::freshDir;
using testutil::run;
using testutil::scenePath;

// A 2 s fountain at 320x180: 61 frames, quick to render and encode.
const std::string kSmall = " --size 320x180 --duration 2 -q";
constexpr int kSmallFrames = 61;

std::uint64_t sizeOf(const fs::path& p) { return fs::file_size(p); }

// The CRF the summary's "size" line reports ("... at CRF 27"), or -1.
int reportedCrf(const std::string& out) {
  const auto at = out.find(" at CRF ");
  return at == std::string::npos ? -1 : std::stoi(out.substr(at + 8));
}

TEST(ByteSize, ReadsDecimalUnitsAndRefusesTheRest) {
  EXPECT_EQ(parseByteSize("5MB"), 5000000u);
  EXPECT_EQ(parseByteSize("750 kB"), 750000u);
  EXPECT_EQ(parseByteSize("750KB"), 750000u);
  EXPECT_EQ(parseByteSize("1.5GB"), 1500000000u);
  EXPECT_EQ(parseByteSize("1000000"), 1000000u);
  EXPECT_EQ(parseByteSize("12B"), 12u);
  for (const char* bad : {"", "MB", "5XB", "-1MB", "0", "0.1B", "5  MB", "5MB ", "1e3MB", "2PB"})
    EXPECT_FALSE(parseByteSize(bad).has_value()) << bad;
}

TEST(GifShape, HalvesTheWidthToAtMost480AndCapsTheRate) {
  const GifShape a = gifShape(1280, 720, 30, {});
  EXPECT_EQ(a.width, 480);
  EXPECT_EQ(a.height, 270);
  EXPECT_EQ(a.step, 2);  // 15 fps
  EXPECT_EQ(gifShape(1280, 720, 60, {}).step, 4);
  EXPECT_EQ(gifShape(640, 360, 24, {}).step, 2);  // 12 fps
  EXPECT_EQ(gifShape(640, 360, 15, {}).step, 1);
  const GifShape small = gifShape(320, 180, 30, {});  // never wider than the frame
  EXPECT_EQ(small.width, 320);
  EXPECT_EQ(small.height, 180);
}

// The GIF keeps every 2nd frame of the 30 fps fountain (151 of 301) at 480x270, RGBA, until
// its palette is made: the estimate's encoder part grows by exactly that.
TEST(GifShape, TheMemoryEstimateCountsTheKeptFrames) {
  const SceneSpec spec = parseScene(scenePath("fountain"));
  const RunShape mp4{
      .render = true, .png = false, .video = true, .gif = false, .trace = false, .cache = false};
  RunShape both = mp4;
  both.gif = true;
  EXPECT_DOUBLE_EQ(estimateMemory(spec, both).encoder - estimateMemory(spec, mp4).encoder,
                   151.0 * 480 * 270 * 4);
}

// motion_blur = 4 keeps 3 sub-frames of the drawn particles (7 floats each) and a float sum of
// the pictures (4 floats per pixel) besides the render's own memory.
TEST(MotionBlurMemory, TheEstimateCountsTheSubFramesAndTheSum) {
  SceneSpec spec = parseScene(scenePath("fountain"));
  const RunShape shape{
      .render = true, .png = false, .video = true, .gif = false, .trace = false, .cache = false};
  const double sharp = estimateMemory(spec, shape).render;
  spec.render.motionBlur = 4;
  const double drawn = static_cast<double>(spec.maxParticleEstimate());
  const double pixels = static_cast<double>(spec.render.width) * spec.render.height;
  EXPECT_DOUBLE_EQ(estimateMemory(spec, shape).render - sharp,
                   3.0 * drawn * 7 * 4 + pixels * 4 * 4);
}

TEST(RenderDelivery, CrfAndPresetFlagsOverrideTheScene) {
  const fs::path d = freshDir("delivery_crf");
  const auto a = run("render " + scenePath("fountain") + kSmall + " --no-png -o " +
                     (d / "a").string() + " --crf 20");
  const auto b = run("render " + scenePath("fountain") + kSmall + " --no-png -o " +
                     (d / "b").string() + " --crf 34 --preset faster");
  ASSERT_EQ(a.status, 0) << a.out;
  ASSERT_EQ(b.status, 0) << b.out;
  EXPECT_NE(b.out.find("libx264 faster CRF 34"), std::string::npos) << b.out;
  EXPECT_LT(sizeOf(d / "b" / "fountain.mp4"), sizeOf(d / "a" / "fountain.mp4") / 2);
  EXPECT_EQ(run("render " + scenePath("fountain") + kSmall + " --crf 52 -o " + d.string()).status,
            2);
  EXPECT_EQ(
      run("render " + scenePath("fountain") + kSmall + " --preset quick -o " + d.string()).status,
      2);
}

// The limit is 70 % of the unlimited MP4's size: the MP4 must shrink to fit, at a higher CRF,
// decode with every frame, and still look like the frames (PSNR of the middle one above 28 dB:
// the fountain's jet, up from frame 0 since its preroll and with drop shadows under its
// droplets, is a hard picture for x264, and at 70 % it gives 29.6 dB).
TEST(RenderDelivery, MaxSizeFitsTheMp4AtTheLowestCrfThatFits) {
  const fs::path d = freshDir("delivery_fit");
  const auto free =
      run("render " + scenePath("fountain") + kSmall + " -o " + (d / "free").string());
  ASSERT_EQ(free.status, 0) << free.out;
  const std::uint64_t unlimited = sizeOf(d / "free" / "fountain.mp4");
  const std::uint64_t limit = unlimited * 7 / 10;
  const auto fit = run("render " + scenePath("fountain") + kSmall + " -o " + (d / "fit").string() +
                       " --max-size " + std::to_string(limit) + "B");
  ASSERT_EQ(fit.status, 0) << fit.out;
  const fs::path mp4 = d / "fit" / "fountain.mp4";
  EXPECT_LE(sizeOf(mp4), limit);
  const int crf = reportedCrf(fit.out);
  EXPECT_GT(crf, 20) << fit.out;
  Image middle;
  const VideoInfo info = probeVideo(mp4.string(), kSmallFrames / 2, &middle);
  EXPECT_EQ(info.frames, kSmallFrames);
  EXPECT_EQ(info.codec, "h264");
  const Image png = readPng((d / "fit" / "frame_00030.png").string());
  EXPECT_GT(compareImages(png, middle, 8).psnr, 28.0);
  // The lowest CRF: one step better does not fit (encoded again through assemble).
  const auto better =
      run("assemble " + (d / "fit").string() + " -o " + (d / "better.mp4").string() +
          " --fps 30 --crf " + std::to_string(crf - 1) + " -q");
  ASSERT_EQ(better.status, 0) << better.out;
  EXPECT_GT(sizeOf(d / "better.mp4"), limit);
  // No candidate files are left beside it.
  for (const auto& e : fs::directory_iterator(d / "fit"))
    EXPECT_EQ(e.path().string().find("partsim-fit"), std::string::npos) << e.path();
}

TEST(RenderDelivery, AGenerousLimitKeepsTheScenesCrfAndBytes) {
  const fs::path d = freshDir("delivery_generous");
  const auto a =
      run("render " + scenePath("fountain") + kSmall + " --no-png -o " + (d / "a").string());
  const auto b = run("render " + scenePath("fountain") + kSmall + " --no-png -o " +
                     (d / "b").string() + " --max-size 1GB");
  ASSERT_EQ(a.status, 0) << a.out;
  ASSERT_EQ(b.status, 0) << b.out;
  EXPECT_EQ(reportedCrf(b.out), 20) << b.out;
  EXPECT_EQ(testutil::readFile(d / "a" / "fountain.mp4"),
            testutil::readFile(d / "b" / "fountain.mp4"));
  // --no-png: the frames staged for a re-encode are not published.
  EXPECT_EQ(testutil::listDir(d / "b"), (std::set<std::string>{"fountain.mp4"}));
}

TEST(RenderDelivery, AMaxSizeThatCannotFitFailsAndWritesNothing) {
  const fs::path d = freshDir("delivery_nofit");
  const auto r = run("render " + scenePath("fountain") + kSmall + " --no-png -o " +
                     (d / "out").string() + " --max-size 2kB");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("does not fit in 2.0 kB"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
  EXPECT_EQ(
      run("render " + scenePath("fountain") + kSmall + " --max-size 5XB -o " + (d / "x").string())
          .status,
      2);
}

TEST(RenderDelivery, GifHasTheKeptFramesAtTheCappedRate) {
  const fs::path d = freshDir("delivery_gif");
  const auto r =
      run("render " + scenePath("fountain") + kSmall + " --no-png --gif -o " + d.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const VideoInfo info = probeVideo((d / "fountain.gif").string());
  EXPECT_EQ(info.codec, "gif");
  EXPECT_EQ(info.frames, (kSmallFrames + 1) / 2);  // every other frame of 30 fps
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 180);
  EXPECT_NEAR(info.fps, 15.0, 0.5);
  // A picture, not a blank: the last kept frame shows the fountain's spray over the ground,
  // close to the PNG of the same frame (a GIF has 256 colours: a loose bound).
  Image last;
  probeVideo((d / "fountain.gif").string(), info.frames - 1, &last);
  const auto png = run("render " + scenePath("fountain") + kSmall +
                       " --no-video --frames 60:60 -o " + (d / "png").string());
  ASSERT_EQ(png.status, 0) << png.out;
  EXPECT_GT(compareImages(readPng((d / "png" / "frame_00060.png").string()), last, 8).psnr, 24.0);
}

TEST(RenderDelivery, Chroma444IsEncodedAsYuv444p) {
  const fs::path d = freshDir("delivery_444");
  const std::string scene = testutil::writeFile(
      d / "s.toml", testutil::readFile(scenePath("springs")) + "\n[video]\nchroma = \"444\"\n");
  const auto r = run("render " + scene + " --size 160x90 --duration 0.5 -q --no-png -o " +
                     (d / "out").string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(probeVideo((d / "out" / "springs.mp4").string()).pixelFormat, "yuv444p");
  EXPECT_NE(r.out.find("yuv444p"), std::string::npos) << r.out;
}

TEST(SceneVideo, MaxSizeAndChromaAreValidatedWithFileLineColumn) {
  const std::string bad = testutil::errorOf(testutil::kHead + "[video]\nmax_size = \"5 XB\"\n");
  EXPECT_NE(bad.find(":4:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("max_size"), std::string::npos) << bad;
  const std::string number = testutil::errorOf(testutil::kHead + "[video]\nmax_size = 5\n");
  EXPECT_NE(number.find("max_size"), std::string::npos) << number;
  const std::string chroma = testutil::errorOf(testutil::kHead + "[video]\nchroma = \"422\"\n");
  EXPECT_NE(chroma.find("chroma"), std::string::npos) << chroma;
}

}  // namespace
}  // namespace partsim
