// PNG writing/reading (png.h) and the threaded, ordered frame writer (png_sink.h).
#include <gtest/gtest.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "io/png.h"
#include "io/png_sink.h"
#include "test_helpers.h"

namespace fs = std::filesystem;

namespace partsim {
namespace {

using testutil::listDir;

std::string freshDir(const std::string& name) { return testutil::freshDir("png_" + name).string(); }

std::vector<unsigned char> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Deterministic noise-ish image with varying alpha (alpha must be dropped on write).
Image noiseImage(int w, int h, unsigned seed) {
  Image img(w, h);
  std::mt19937 rng(seed);
  for (auto& v : img.rgba) v = static_cast<std::uint8_t>(rng() & 0xff);
  return img;
}

// A rendered-looking frame: gradient sky, perspective checker ground, shaded discs.
Image renderedLooking(int w, int h, int discs) {
  std::vector<float> rgb(static_cast<std::size_t>(w) * h * 3);
  const int horizon = h * 55 / 100;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      if (y < horizon) {
        const float t = float(y) / float(horizon);
        p[0] = 0.25f + 0.5f * t;
        p[1] = 0.45f + 0.4f * t;
        p[2] = 0.85f + 0.1f * t;
      } else {
        const float z = float(h - horizon) / float(y - horizon + 1);
        const int c =
            (int(std::floor(float(x - w / 2) * z / 200.f)) + int(std::floor(z * 4.f))) & 1;
        const float fog = std::exp(-z * 0.05f);
        const float v = (c ? 0.8f : 0.3f) * fog + 0.6f * (1 - fog);
        p[0] = v * 0.9f;
        p[1] = v;
        p[2] = v * 0.85f;
      }
    }
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < discs; ++i) {
    const float cx = u(rng) * float(w), cy = u(rng) * float(h) * 0.9f;
    const float r = 2 + u(rng) * u(rng) * 40;
    const float col[3] = {0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng), 0.3f + 0.7f * u(rng)};
    for (int y = int(cy - r - 1); y <= int(cy + r + 1); ++y)
      for (int x = int(cx - r - 1); x <= int(cx + r + 1); ++x) {
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        const float dx = (float(x) + 0.5f - cx) / r, dy = (float(y) + 0.5f - cy) / r;
        const float d2 = dx * dx + dy * dy;
        const float cov = std::fmin(1.f, std::fmax(0.f, (1.f - std::sqrt(d2)) * r));
        if (cov <= 0) continue;
        const float nz = std::sqrt(std::fmax(0.f, 1 - d2));
        const float diff = std::fmax(0.f, -0.4f * dx - 0.5f * dy + 0.77f * nz);
        const float spec = std::pow(std::fmax(0.f, nz * 0.9f + diff * 0.1f), 40.f) * 0.5f;
        float* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
        for (int k = 0; k < 3; ++k)
          p[k] = p[k] * (1 - cov) + (col[k] * (0.15f + 0.85f * diff) + spec) * cov;
      }
  }
  Image img(w, h);
  for (std::size_t i = 0; i < rgb.size() / 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float v = std::fmin(1.f, std::fmax(0.f, rgb[i * 3 + k]));
      img.rgba[i * 4 + k] = static_cast<std::uint8_t>(std::lround(std::pow(v, 1 / 2.2f) * 255));
    }
    img.rgba[i * 4 + 3] = 255;
  }
  return img;
}

void expectSameRgbOpaque(const Image& written, const Image& read) {
  ASSERT_EQ(read.width, written.width);
  ASSERT_EQ(read.height, written.height);
  ASSERT_EQ(read.rgba.size(), written.rgba.size());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < written.rgba.size(); i += 4) {
    for (int c = 0; c < 3; ++c) mismatches += written.rgba[i + c] != read.rgba[i + c];
    mismatches += read.rgba[i + 3] != 255;
  }
  EXPECT_EQ(mismatches, 0u);
}

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

// ---------------------------------------------------------------------------------------

TEST(Png, RoundTripIsLosslessForRgbAndDropsAlpha) {
  const std::string dir = freshDir("roundtrip");
  for (auto [w, h] : {std::pair{1, 1}, {7, 3}, {160, 120}, {333, 17}}) {
    const Image img = noiseImage(w, h, static_cast<unsigned>(w * 31 + h));
    const std::string path = dir + "/noise.png";
    writePng(path, img);  // overwrites the previous one
    expectSameRgbOpaque(img, readPng(path));
  }
  const Image frame = renderedLooking(320, 180, 60);
  writePng(dir + "/frame.png", frame);
  expectSameRgbOpaque(frame, readPng(dir + "/frame.png"));
  EXPECT_EQ(listDir(dir), (std::set<std::string>{"noise.png", "frame.png"}));
}

TEST(Png, FileIsAValidRgbPngOfTheRightSize) {
  const std::string dir = freshDir("valid");
  const Image img = noiseImage(161, 93, 7);
  const std::string path = dir + "/a.png";
  writePng(path, img);
  const std::vector<unsigned char> f = readFile(path);
  ASSERT_GT(f.size(), 8u + 25u + 12u);
  const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  ASSERT_TRUE(std::equal(sig, sig + 8, f.begin()));
  // Walk the chunks: lengths, CRCs, IHDR fields, IDAT inflating to the filtered rows.
  std::size_t pos = 8;
  bool sawIhdr = false, sawIend = false;
  std::vector<unsigned char> idat;
  while (pos + 12 <= f.size()) {
    const std::uint32_t len = be32(&f[pos]);
    ASSERT_LE(pos + 12 + len, f.size());
    const std::string type(reinterpret_cast<const char*>(&f[pos + 4]), 4);
    const uLong crc = crc32(0, &f[pos + 4], len + 4);
    EXPECT_EQ(crc, be32(&f[pos + 8 + len])) << "chunk " << type;
    if (type == "IHDR") {
      ASSERT_EQ(len, 13u);
      EXPECT_EQ(be32(&f[pos + 8]), 161u);
      EXPECT_EQ(be32(&f[pos + 12]), 93u);
      EXPECT_EQ(f[pos + 16], 8);  // bit depth
      EXPECT_EQ(f[pos + 17], 2);  // colour type 2: RGB, no alpha
      sawIhdr = true;
    } else if (type == "IDAT") {
      idat.insert(idat.end(), &f[pos + 8], &f[pos + 8 + len]);
    } else if (type == "IEND") {
      sawIend = true;
      EXPECT_EQ(pos + 12 + len, f.size()) << "IEND must be last";
    }
    pos += 12 + len;
  }
  EXPECT_TRUE(sawIhdr);
  EXPECT_TRUE(sawIend);
  std::vector<unsigned char> raw((161 * 3 + 1) * 93 + 16);
  uLongf rawLen = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &rawLen, idat.data(), idat.size()), Z_OK);
  EXPECT_EQ(rawLen, static_cast<uLongf>((161 * 3 + 1) * 93));
  for (int y = 0; y < 93; ++y) EXPECT_LE(raw[static_cast<std::size_t>(y) * (161 * 3 + 1)], 4);
  EXPECT_EQ(listDir(dir), std::set<std::string>{"a.png"});  // no temporary left behind
}

// The filter bytes of every scanline, from an independent inflate (zlib) of the IDAT data.
std::vector<int> rowFilters(const std::vector<std::uint8_t>& f, int w, int h) {
  std::vector<unsigned char> idat;
  for (std::size_t pos = 8; pos + 12 <= f.size();) {
    const std::uint32_t len = be32(&f[pos]);
    if (std::string(reinterpret_cast<const char*>(&f[pos + 4]), 4) == "IDAT")
      idat.insert(idat.end(), &f[pos + 8], &f[pos + 8 + len]);
    pos += 12 + len;
  }
  const std::size_t stride = static_cast<std::size_t>(w) * 3 + 1;
  std::vector<unsigned char> raw(stride * h + 16);
  uLongf rawLen = raw.size();
  if (uncompress(raw.data(), &rawLen, idat.data(), idat.size()) != Z_OK || rawLen != stride * h)
    return {};
  std::vector<int> filters;
  for (int y = 0; y < h; ++y) filters.push_back(raw[y * stride]);
  return filters;
}

TEST(Png, EveryFilterAndLevelDecodesToTheSamePixels) {
  // stb_image (an independent decoder) must get the pixels back whatever the settings; the
  // rows carry the filter asked for (5: each row's own choice among 0..4).
  const std::string dir = freshDir("settings");
  const Image images[] = {noiseImage(37, 11, 3), renderedLooking(160, 90, 20), Image(1, 1)};
  for (const Image& img : images) {
    for (int filter = 0; filter <= 5; ++filter) {
      for (int level : {0, 1, 6, 12}) {
        SCOPED_TRACE("filter " + std::to_string(filter) + " level " + std::to_string(level) +
                     " size " + std::to_string(img.width));
        const std::vector<std::uint8_t> bytes = encodePng(img, PngEncoding{filter, level});
        const std::vector<int> filters = rowFilters(bytes, img.width, img.height);
        ASSERT_EQ(filters.size(), static_cast<std::size_t>(img.height));
        for (int f : filters) {
          if (filter < 5)
            EXPECT_EQ(f, filter);
          else
            EXPECT_LE(f, 4);
        }
        const std::string path = dir + "/x.png";
        {
          std::ofstream out(path, std::ios::binary);
          out.write(reinterpret_cast<const char*>(bytes.data()),
                    static_cast<std::streamsize>(bytes.size()));
        }
        expectSameRgbOpaque(img, readPng(path));
      }
    }
  }
}

TEST(Png, PerRowChoiceUsesSeveralFiltersOnMixedContent) {
  // Rows of noise, a horizontal ramp and a copy of the ramp: the heuristic must not pick
  // one filter for all of them (else filter 5 would be a fixed filter in disguise).
  Image img(64, 6);
  std::mt19937 rng(5);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) {
        std::uint8_t v = 0;
        if (y % 3 == 0) v = static_cast<std::uint8_t>(rng());
        if (y % 3 == 1) v = static_cast<std::uint8_t>(x * 4 + c);
        if (y % 3 == 2) v = img.pixel(x, y - 1)[c];  // same as the row above
        img.pixel(x, y)[c] = v;
      }
  const std::vector<int> filters = rowFilters(encodePng(img, PngEncoding{5, 1}), 64, 6);
  ASSERT_EQ(filters.size(), 6u);
  EXPECT_GT(std::set<int>(filters.begin(), filters.end()).size(), 1u);
}

TEST(Png, EncodingIsDeterministicAcrossThreads) {
  const Image frame = renderedLooking(320, 180, 60);
  const std::vector<std::uint8_t> ref = encodePng(frame);
  std::vector<std::uint8_t> a, b;
  std::thread ta([&] { a = encodePng(frame); });
  std::thread tb([&] { b = encodePng(frame); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, ref);
  EXPECT_EQ(b, ref);
}

TEST(Png, ConcurrentCallsWithOtherFiltersKeepTheirOwn) {
  // stb_image_write's filter setting is one global (io/png.cpp): a thread writing with the
  // default filter must never pick up the filter another thread asked for at the same time.
  const Image frame = renderedLooking(96, 54, 30);
  std::vector<std::vector<int>> seen[2];
  std::thread defaults([&] {
    for (int i = 0; i < 200; ++i) seen[0].push_back(rowFilters(encodePng(frame), 96, 54));
  });
  std::thread others([&] {
    for (int i = 0; i < 200; ++i)
      seen[1].push_back(rowFilters(encodePng(frame, PngEncoding{2 + i % 3, 1}), 96, 54));
  });
  defaults.join();
  others.join();
  for (const auto& filters : seen[0]) EXPECT_EQ(filters, std::vector<int>(54, 0));
  for (std::size_t i = 0; i < seen[1].size(); ++i)
    EXPECT_EQ(seen[1][i], std::vector<int>(54, static_cast<int>(2 + i % 3)));
}

TEST(Png, SettingsOutOfRangeAreRunErrors) {
  const Image img = noiseImage(4, 4, 1);
  EXPECT_THROW(encodePng(img, PngEncoding{6, 1}), RunError);
  EXPECT_THROW(encodePng(img, PngEncoding{-1, 1}), RunError);
  EXPECT_THROW(encodePng(img, PngEncoding{1, 13}), RunError);
}

TEST(Png, WritingIntoAMissingFolderThrowsRunErrorAndLeavesNothing) {
  const std::string dir = freshDir("missing");
  const std::string path = dir + "/no/such/dir/f.png";
  try {
    writePng(path, noiseImage(8, 8, 1));
    FAIL() << "no throw";
  } catch (const RunError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;
    EXPECT_EQ(e.exitCode(), kExitFailed);
  }
  EXPECT_TRUE(listDir(dir).empty());
}

TEST(Png, FailedRenameRemovesTheTemporary) {
  // The target name is an existing non-empty folder: the temporary gets written, the rename
  // fails, and the temporary must be gone afterwards.
  const std::string dir = freshDir("rename");
  fs::create_directories(dir + "/taken.png/inner");
  EXPECT_THROW(writePng(dir + "/taken.png", noiseImage(8, 8, 1)), RunError);
  EXPECT_EQ(listDir(dir), std::set<std::string>{"taken.png"});
  EXPECT_TRUE(fs::is_directory(dir + "/taken.png"));
}

TEST(Png, InvalidImageIsARunError) {
  const std::string dir = freshDir("invalid");
  Image bad(4, 4);
  bad.rgba.resize(10);
  EXPECT_THROW(writePng(dir + "/x.png", bad), RunError);
  EXPECT_THROW(writePng(dir + "/y.png", Image()), RunError);
  EXPECT_TRUE(listDir(dir).empty());
}

TEST(Png, ReadErrorsAreInputErrorsNamingThePath) {
  const std::string dir = freshDir("readerr");
  const std::string missing = dir + "/missing.png";
  try {
    readPng(missing);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string junk = dir + "/junk.png";
  std::ofstream(junk) << "this is not a PNG file at all";
  try {
    readPng(junk);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(junk), std::string::npos) << e.what();
  }
  // A truncated PNG.
  writePng(dir + "/ok.png", noiseImage(50, 50, 3));
  std::vector<unsigned char> bytes = readFile(dir + "/ok.png");
  bytes.resize(bytes.size() / 2);
  std::ofstream(dir + "/half.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  EXPECT_THROW(readPng(dir + "/half.png"), InputError);
}

TEST(Png, RenderedLooking720pFrameTiming) {
  // Informational (timings drift on shared machines); asserts only that it compresses.
  const Image frame = renderedLooking(1280, 720, 1000);
  double best = 1e9;
  std::size_t size = 0;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    size = encodePng(frame).size();
    best = std::min(
        best,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("[ info ] 1280x720 rendered-looking frame: %.1f ms, %zu KiB\n", best, size / 1024);
  EXPECT_LT(size, 1280u * 720u * 3u / 2u);
}

// ---------------------------------------------------------------------------------------

TEST(PngSink, FrameNames) {
  EXPECT_EQ(PngSink::frameName(0), "frame_00000.png");
  EXPECT_EQ(PngSink::frameName(42), "frame_00042.png");
  EXPECT_EQ(PngSink::frameName(123456), "frame_123456.png");
}

TEST(PngSink, MissingFolderIsAnInputError) {
  EXPECT_THROW(PngSink(freshDir("sinkmissing") + "/nope", 2, 2), InputError);
}

TEST(PngSink, TwoWorkersPublishTwentyFramesInFrameOrder) {
  const std::string dir = freshDir("order");
  std::vector<Image> frames;
  // Alternate slow (large noise) and fast (tiny) frames so workers finish out of order.
  for (int i = 0; i < 20; ++i) {
    frames.push_back(i % 2 == 0 ? noiseImage(640, 480, static_cast<unsigned>(i))
                                : noiseImage(8, 8, static_cast<unsigned>(i)));
  }
  std::vector<int> published;
  std::vector<std::string> problems;
  {
    PngSink sink(dir, 2, 4);
    sink.setPublishObserver([&](int index, const std::string& path) {
      // Runs serialised (publication is ordered); check the file system at this instant.
      published.push_back(index);
      if (path != dir + "/" + PngSink::frameName(index)) problems.push_back("path " + path);
      for (int k = 0; k < 20; ++k) {
        const bool exists = fs::exists(dir + "/" + PngSink::frameName(k));
        if (exists != (k <= index)) {
          problems.push_back("at publication of " + std::to_string(index) + ", frame " +
                             std::to_string(k) + (exists ? " exists" : " is missing"));
        }
      }
    });
    for (int i = 0; i < 20; ++i) sink.push(i, frames[static_cast<std::size_t>(i)]);
    sink.finish();
    EXPECT_GT(sink.encodeSeconds(), 0.0);
  }
  std::vector<int> expected(20);
  for (int i = 0; i < 20; ++i) expected[static_cast<std::size_t>(i)] = i;
  EXPECT_EQ(published, expected);
  EXPECT_TRUE(problems.empty()) << problems.front();
  std::set<std::string> names;
  for (int i = 0; i < 20; ++i) names.insert(PngSink::frameName(i));
  EXPECT_EQ(listDir(dir), names);  // all present, no temporaries
  for (int i : {0, 1, 10, 19}) {
    expectSameRgbOpaque(frames[static_cast<std::size_t>(i)],
                        readPng(dir + "/" + PngSink::frameName(i)));
  }
}

TEST(PngSink, PushBlocksWhileTheQueueIsFull) {
  const std::string dir = freshDir("bounded");
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::atomic<int> pushed{0};
  PngSink sink(dir, /*workers=*/1, /*maxQueued=*/2);
  sink.setPublishObserver([&](int index, const std::string&) {
    if (index != 0) return;
    std::unique_lock<std::mutex> lock(m);  // hold the only worker after frame 0
    cv.wait(lock, [&] { return release; });
  });
  std::thread producer([&] {
    for (int i = 0; i < 6; ++i) {
      sink.push(i, noiseImage(16, 16, static_cast<unsigned>(i)));
      ++pushed;
    }
  });
  // Frame 0 is held by the worker, frames 1 and 2 wait in the queue: push(3) must block.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (pushed < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(pushed.load(), 3);
  {
    std::lock_guard<std::mutex> lock(m);
    release = true;
  }
  cv.notify_all();
  producer.join();
  EXPECT_EQ(pushed.load(), 6);
  sink.finish();
  EXPECT_EQ(listDir(dir).size(), 6u);
}

TEST(PngSink, AnErrorSurfacesFromFinishAndLaterPushesThrowIt) {
  const std::string base = freshDir("error");
  const std::string dir = base + "/out";
  fs::create_directories(dir);
  PngSink sink(dir, 2, 2);
  sink.setPublishObserver([&](int index, const std::string&) {
    if (index != 2) return;  // the folder disappears mid-run
    std::error_code ec;      // retry: the other worker may be creating a file in it right now
    for (int i = 0; i < 100 && fs::exists(dir, ec); ++i) fs::remove_all(dir, ec);
  });
  int pushErrors = 0;
  for (int i = 0; i < 30; ++i) {
    try {
      sink.push(i, noiseImage(64, 64, static_cast<unsigned>(i)));
    } catch (const RunError&) {
      ++pushErrors;
    }
  }
  try {
    sink.finish();
    FAIL() << "finish() did not throw";
  } catch (const RunError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(dir + "/frame_"), std::string::npos) << msg;
  }
  // Once failed, it stays failed.
  EXPECT_THROW(sink.finish(), RunError);
  EXPECT_THROW(sink.push(99, noiseImage(4, 4, 1)), RunError);
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_TRUE(listDir(base).empty());
  std::printf("[ info ] %d of 30 pushes threw after the error\n", pushErrors);
}

TEST(PngSink, DestructionWithoutFinishRemovesTemporariesAndKeepsOrder) {
  const std::string dir = freshDir("abandon");
  // Frame 0 is slow, 1..11 tiny: the second worker finishes frames that must wait (as
  // temporaries) for frame 0, and the queue still holds frames when the sink is destroyed.
  // Frames 12..15 are slow again, so some are still queued at destruction.
  std::vector<Image> frames;
  for (int i = 0; i < 16; ++i) {
    const bool slow = i == 0 || i >= 12;
    frames.push_back(noiseImage(slow ? 1280 : 8, slow ? 720 : 8, static_cast<unsigned>(i)));
  }
  {
    PngSink sink(dir, 2, 16);
    for (int i = 0; i < 16; ++i) sink.push(i, std::move(frames[static_cast<std::size_t>(i)]));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }  // no finish(): queue dropped, temporaries removed
  const std::set<std::string> names = listDir(dir);
  // Whatever was published is a prefix frame_00000 .. frame_k-1, and nothing else remains.
  int k = 0;
  while (names.count(PngSink::frameName(k)) != 0) ++k;
  EXPECT_EQ(names.size(), static_cast<std::size_t>(k));
  for (const auto& n : names) EXPECT_EQ(n.find(".tmp"), std::string::npos) << n;
  EXPECT_LT(k, 16) << "the queue should have been discarded";
  std::printf("[ info ] %d of 16 frames were published before destruction\n", k);
}

}  // namespace
}  // namespace partsim
