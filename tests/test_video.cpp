// VideoSink (H.264/yuv420p MP4 via libav) checked by decoding its output with probeVideo.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "io/video_sink.h"
#include "test_helpers.h"

namespace fs = std::filesystem;

namespace partsim {
namespace {

using testutil::listDir;
using testutil::readFile;

using Rgb = std::array<int, 3>;

std::string freshDir(const std::string& name) {
  return testutil::freshDir("video_" + name).string();
}

void fillRect(Image& img, int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(c[static_cast<std::size_t>(k)]);
      p[3] = 255;
    }
}

// Saturated colours: a wrong matrix (BT.601 vs BT.709) or range shifts them by far more than
// the tolerance.
const std::vector<Rgb> kColours = {{230, 30, 30},   {30, 200, 40},   {40, 50, 220},
                                   {235, 225, 40},  {40, 210, 215},  {210, 40, 200},
                                   {240, 240, 240}, {128, 128, 128}, {250, 140, 20},
                                   {20, 20, 90},    {90, 60, 30},    {160, 200, 255}};

Rgb at(const Image& img, int x, int y) {
  const std::uint8_t* p = img.pixel(x, y);
  return {p[0], p[1], p[2]};
}

void expectNear(const Rgb& got, const Rgb& want, int tol, const std::string& what) {
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(got[k], want[k], tol)
        << what << " channel " << k << ": got (" << got[0] << "," << got[1] << "," << got[2]
        << ") want (" << want[0] << "," << want[1] << "," << want[2] << ")";
  }
}

// Frame k: left half colour k, right half colour k+2 (so a mirrored or shifted frame fails).
Image splitFrame(int w, int h, int k) {
  Image img(w, h);
  fillRect(img, 0, 0, w / 2, h, kColours[static_cast<std::size_t>(k) % kColours.size()]);
  fillRect(img, w / 2, 0, w, h, kColours[static_cast<std::size_t>(k + 2) % kColours.size()]);
  return img;
}

TEST(Video, EncodesTenFramesThatDecodeBackToTheirColours) {
  const std::string dir = freshDir("basic");
  const std::string path = dir + "/clip.mp4";
  {
    VideoSink sink(path, 160, 120, 25);
    for (int k = 0; k < 10; ++k) sink.push(splitFrame(160, 120, k));
    sink.finish();
    EXPECT_GT(sink.encodeSeconds(), 0.0);
  }
  EXPECT_EQ(listDir(dir), std::set<std::string>{"clip.mp4"});  // no temporary remains

  const VideoInfo info = probeVideo(path);
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(info.pixelFormat, "yuv420p");
  EXPECT_EQ(info.width, 160);
  EXPECT_EQ(info.height, 120);
  EXPECT_EQ(info.frames, 10);
  EXPECT_NEAR(info.fps, 25.0, 1e-6);
  EXPECT_TRUE(info.faststart);
  EXPECT_EQ(info.colorSpace, "bt709");
  EXPECT_EQ(info.colorRange, "tv");

  for (int k = 0; k < 10; ++k) {
    Image decoded;
    probeVideo(path, k, &decoded);
    ASSERT_EQ(decoded.width, 160);
    ASSERT_EQ(decoded.height, 120);
    expectNear(at(decoded, 40, 60), kColours[static_cast<std::size_t>(k)], 10,
               "frame " + std::to_string(k) + " left");
    expectNear(at(decoded, 120, 60), kColours[static_cast<std::size_t>(k + 2)], 10,
               "frame " + std::to_string(k) + " right");
    EXPECT_EQ(decoded.pixel(40, 60)[3], 255);
  }
}

TEST(Video, OtherFrameRateAndCrfAndPreset) {
  const std::string dir = freshDir("options");
  const std::string path = dir + "/c.mp4";
  VideoSink sink(path, 64, 48, 30, VideoOptions{30, "ultrafast"});
  for (int k = 0; k < 7; ++k) sink.push(splitFrame(64, 48, k));
  sink.finish();
  const VideoInfo info = probeVideo(path);
  EXPECT_EQ(info.frames, 7);
  EXPECT_NEAR(info.fps, 30.0, 1e-6);
  EXPECT_TRUE(info.faststart);
}

// push(Image&&) takes the frame without a copy and hands it back through takeSpare() once
// encoded; a frame written over such a spare (every pixel, as a read-back does) gives the MP4
// the bytes of pushing copies.
TEST(Video, PushByMoveAndSparesGiveTheBytesOfCopies) {
  const std::string dir = freshDir("move");
  constexpr int kFrames = 12;
  {
    VideoSink sink(dir + "/copied.mp4", 160, 120, 25);
    for (int k = 0; k < kFrames; ++k) {
      const Image frame = splitFrame(160, 120, k);
      sink.push(frame);  // a const lvalue: copied
    }
    sink.finish();
  }
  int spares = 0;
  {
    VideoSink sink(dir + "/moved.mp4", 160, 120, 25);
    Image image;
    for (int k = 0; k < kFrames; ++k) {
      const Image next = splitFrame(160, 120, k);
      // Wait (at most 10 s) for the previous frame to come back, so the spares are used.
      for (int tries = 0; k > 0 && tries < 1000 && !sink.takeSpare(image); ++tries)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (!image.empty()) {
        ++spares;
        ASSERT_EQ(image.width, 160);
        ASSERT_EQ(image.rgba.size(), next.rgba.size());
        EXPECT_NE(image.rgba, next.rgba) << "a spare holds an old frame";
        std::copy(next.rgba.begin(), next.rgba.end(), image.rgba.begin());
      } else {
        image = next;
      }
      sink.push(std::move(image));
      EXPECT_TRUE(image.empty()) << "the sink took the pixels";
    }
    sink.finish();
  }
  EXPECT_EQ(spares, kFrames - 1);
  EXPECT_TRUE(readFile(dir + "/moved.mp4") == readFile(dir + "/copied.mp4"));
  // A copied frame is never handed back: the caller still owns it.
  VideoSink sink(dir + "/c.mp4", 64, 48, 25);
  const Image frame = splitFrame(64, 48, 0);
  sink.push(frame);
  sink.finish();
  Image none;
  EXPECT_FALSE(sink.takeSpare(none));
}

TEST(Video, OddSizeIsPaddedByRepeatingTheEdge) {
  const std::string dir = freshDir("odd");
  const std::string path = dir + "/odd.mp4";
  const Rgb body = {40, 50, 220}, edge = {235, 225, 40};
  {
    VideoSink sink(path, 161, 121, 24);
    for (int k = 0; k < 5; ++k) {
      Image img(161, 121);
      fillRect(img, 0, 0, 161, 121, body);
      fillRect(img, 100, 80, 161, 121, edge);  // the bottom-right block touches both edges
      sink.push(img);
    }
    sink.finish();
  }
  EXPECT_EQ(listDir(dir), std::set<std::string>{"odd.mp4"});
  Image decoded;
  const VideoInfo info = probeVideo(path, 4, &decoded);
  EXPECT_EQ(info.width, 162);
  EXPECT_EQ(info.height, 122);
  EXPECT_EQ(info.frames, 5);
  ASSERT_EQ(decoded.width, 162);
  ASSERT_EQ(decoded.height, 122);
  expectNear(at(decoded, 50, 40), body, 10, "body");
  expectNear(at(decoded, 161, 121), edge, 10, "padded corner");  // repeated column and row
  expectNear(at(decoded, 161, 40), body, 10, "padded column");
  expectNear(at(decoded, 50, 121), body, 10, "padded row");
}

TEST(Video, DestructionWithoutFinishLeavesNothing) {
  const std::string dir = freshDir("abandon");
  {
    VideoSink sink(dir + "/never.mp4", 160, 120, 25);
    for (int k = 0; k < 6; ++k) sink.push(splitFrame(160, 120, k));
    bool sawTemp = false;
    for (const auto& n : listDir(dir)) sawTemp = sawTemp || n.find(".tmp") != std::string::npos;
    EXPECT_TRUE(sawTemp) << "the video is written under a temporary name while encoding";
    EXPECT_FALSE(fs::exists(dir + "/never.mp4"));
  }
  EXPECT_TRUE(listDir(dir).empty());
}

TEST(Video, ErrorsNameTheFile) {
  const std::string dir = freshDir("errors");
  const std::string missing = dir + "/no/such/dir/v.mp4";
  try {
    VideoSink sink(missing, 64, 48, 25);
    FAIL() << "no throw";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_THROW(VideoSink(dir + "/a.mp4", 0, 48, 25), InputError);
  EXPECT_THROW(VideoSink(dir + "/a.mp4", 64, 48, 0), InputError);
  EXPECT_THROW(VideoSink(dir + "/a.mp4", 64, 48, 25, VideoOptions{20, "no-such-preset"}), RunError);
  {
    VideoSink sink(dir + "/b.mp4", 64, 48, 25);
    EXPECT_THROW(sink.push(Image(64, 50)), RunError);
    sink.push(splitFrame(64, 48, 1));
    sink.finish();
    EXPECT_THROW(sink.push(splitFrame(64, 48, 1)), RunError);
  }
  {
    VideoSink empty(dir + "/empty.mp4", 64, 48, 25);
    EXPECT_THROW(empty.finish(), RunError);  // no frames: no (unplayable) file either
  }
  EXPECT_EQ(listDir(dir), std::set<std::string>{"b.mp4"});

  try {
    probeVideo(dir + "/nothing.mp4");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/nothing.mp4"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/junk.mp4") << "not a video";
  EXPECT_THROW(probeVideo(dir + "/junk.mp4"), InputError);
  Image decoded;
  EXPECT_THROW(probeVideo(dir + "/b.mp4", 1, &decoded), InputError);  // it has 1 frame
}

TEST(Video, Throughput720p) {
  // Informational: encode fps at the default options (veryfast, CRF 20).
  const std::string dir = freshDir("throughput");
  const int n = std::getenv("PARTSIM_BENCH") != nullptr ? 300 : 60;
  std::vector<Image> frames;
  for (int k = 0; k < 8; ++k) {
    Image img(1280, 720);
    for (int y = 0; y < 720; ++y)
      for (int x = 0; x < 1280; ++x) {
        std::uint8_t* p = img.pixel(x, y);
        p[0] = static_cast<std::uint8_t>(60 + y / 6);
        p[1] = static_cast<std::uint8_t>(90 + y / 8);
        p[2] = 200;
        p[3] = 255;
      }
    for (int i = 0; i < 200; ++i) {  // moving blocks
      const int x = (i * 97 + k * 11 * (1 + i % 5)) % 1240, y = (i * 53 + k * 7) % 680;
      fillRect(img, x, y, x + 6 + i % 30, y + 6 + i % 30,
               kColours[static_cast<std::size_t>(i) % 12]);
    }
    frames.push_back(std::move(img));
  }
  const auto t0 = std::chrono::steady_clock::now();
  VideoSink sink(dir + "/t.mp4", 1280, 720, 30);
  for (int i = 0; i < n; ++i) sink.push(frames[static_cast<std::size_t>(i) % frames.size()]);
  sink.finish();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ info ] 1280x720 veryfast CRF 20: %d frames in %.2f s = %.1f fps (encode %.2f s)\n",
              n, s, n / s, sink.encodeSeconds());
  EXPECT_EQ(probeVideo(dir + "/t.mp4").frames, n);
}

}  // namespace
}  // namespace partsim
