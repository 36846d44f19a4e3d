// test_diff_ci.cpp — `partsim diff` for CI pipelines: the JSON document (--json) parsed and
// checked key by key, the failure reasons, --failures-only, JUnit XML (--junit) checked for
// well-formedness and escaping, the contact sheet only when asked or failed, two sizes as a
// failure (exit 1); and the two tolerant metrics, proved by mutation: a frame drawn as another
// GL stack would (finer coverage, a fraction of a pixel off, +-2 noise) passes under --aa and
// --min-ssim while the same frame with one particle moved by 3 px still fails.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "app/diff_report.h"
#include "diff_test_frames.h"
#include "io/image_diff.h"
#include "io/image_ssim.h"
#include "io/png.h"
#include "json_xml_check.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
using namespace difftest;
namespace fs = std::filesystem;

namespace {

// ---- frames with particles, as a renderer would draw them -----------------------------

struct Disc {
  double cx, cy, r;
  std::array<int, 3> rgb;
};

const std::vector<Disc>& particles() {
  static const std::vector<Disc> d = {{30, 30, 6, {255, 160, 60}},   {80, 40, 5, {90, 200, 255}},
                                      {120, 80, 8, {240, 240, 240}}, {50, 90, 4, {255, 80, 80}},
                                      {100, 20, 3, {120, 255, 120}}, {140, 100, 6, {255, 220, 90}}};
  return d;
}

// A dark vertical gradient with antialiased discs: each pixel's coverage from ss x ss samples,
// the discs offset by (dx, dy) px, plus a deterministic noise of up to +-noise per channel.
Image drawParticles(const std::vector<Disc>& discs, int ss, double dx, double dy, int noise) {
  const int w = 160, h = 120;
  Image img(w, h);
  std::uint32_t rng = 12345;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::array<double, 3> c = {12.0, 12.0, 20.0 + 40.0 * y / h};
      for (const Disc& d : discs) {
        int inside = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const double px = x + (sx + 0.5) / ss - d.cx - dx - 0.5;
            const double py = y + (sy + 0.5) / ss - d.cy - dy - 0.5;
            inside += px * px + py * py <= d.r * d.r;
          }
        const double cover = static_cast<double>(inside) / (ss * ss);
        for (int k = 0; k < 3; ++k) c[k] = (1 - cover) * c[k] + cover * d.rgb[k];
      }
      std::uint8_t* p = img.pixel(x, y);
      for (int k = 0; k < 3; ++k) {
        rng = rng * 1664525u + 1013904223u;
        const int n = noise ? static_cast<int>(rng >> 16) % (2 * noise + 1) - noise : 0;
        p[k] =
            static_cast<std::uint8_t>(std::clamp(static_cast<int>(std::lround(c[k])) + n, 0, 255));
      }
      p[3] = 255;
    }
  return img;
}

Image reference() { return drawParticles(particles(), 4, 0, 0, 0); }
// Another GL stack: 8x8 coverage, 0.4 / 0.3 px off, +-2 noise.
Image otherStack(const std::vector<Disc>& d = particles()) {
  return drawParticles(d, 8, 0.4, 0.3, 2);
}
std::vector<Disc> oneMoved() {
  std::vector<Disc> d = particles();
  d[1].cx += 3.0;  // the particle at (80, 40) moved 3 px to the right
  return d;
}

// ---- folders of small frames -----------------------------------------------------------

constexpr int kFrames = 5;

// dir/a, dir/b with kFrames equal frames; frame 3 of B has a 10x5 white block (50 pixels).
void makeFolders(const fs::path& dir, bool changeFrame3) {
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  for (int k = 0; k < kFrames; ++k) {
    writePng((dir / "a" / frameName(k)).string(), frameImage(k));
    Image b = frameImage(k);
    if (changeFrame3 && k == 3)
      for (int y = 5; y < 10; ++y)
        for (int x = 5; x < 15; ++x) b.pixel(x, y)[0] = b.pixel(x, y)[1] = b.pixel(x, y)[2] = 255;
    writePng((dir / "b" / frameName(k)).string(), b);
  }
}

// stdout only (the JSON document), and the exit status.
CliResult runStdout(const std::string& args) {
  return run(args + " 2>/dev/null; exit $?");  // the helper's own 2>&1 then sees nothing more
}

const Json* frameNamed(const Json& doc, const std::string& name) {
  for (const Json& f : doc["frames"].items)
    if (f["name"].str == name) return &f;
  return nullptr;
}

std::string pair(const fs::path& dir, const std::string& a, const std::string& b) {
  return (dir / a).string() + " " + (dir / b).string();
}

}  // namespace

// ---- JSON -------------------------------------------------------------------------------

TEST(DiffJson, FoldersGiveOneObjectPerFrameWithStableKeysAndASummary) {
  const fs::path dir = freshDir("diffci_json");
  makeFolders(dir, true);
  const CliResult r = runStdout("diff " + pair(dir, "a", "b") + " --json --sheet-rows 0");
  ASSERT_EQ(r.status, 1) << r.out;
  const Json doc = parseJson(r.out);
  EXPECT_EQ(doc.order,
            (std::vector<std::string>{"schema", "mode", "a", "b", "limits", "frames", "summary"}));
  EXPECT_EQ(doc["schema"].str, "partsim-diff/1");
  EXPECT_EQ(doc["mode"].str, "folders");
  EXPECT_EQ(doc["limits"]["threshold"].num, 2);
  EXPECT_EQ(doc["limits"]["max_differing"].num, 0);
  EXPECT_EQ(doc["limits"]["min_psnr"].kind, Json::Null);
  ASSERT_EQ(doc["frames"].items.size(), 5u);
  const std::vector<std::string> keys = {"name", "result",   "compared",  "psnr",
                                         "rmse", "max",      "differing", "pixels",
                                         "ssim", "ssim_low", "failures"};
  for (const Json& f : doc["frames"].items) EXPECT_EQ(f.order, keys) << f["name"].str;
  const Json& same = *frameNamed(doc, frameName(0));
  EXPECT_EQ(same["result"].str, "pass");
  EXPECT_EQ(same["psnr"].kind, Json::Null);  // identical: PSNR is infinite
  EXPECT_EQ(same["differing"].num, 0);
  EXPECT_TRUE(same["failures"].items.empty());
  const Json& changed = *frameNamed(doc, frameName(3));
  EXPECT_EQ(changed["result"].str, "fail");
  EXPECT_EQ(changed["differing"].num, 50);
  EXPECT_EQ(changed["pixels"].num, 1200);
  EXPECT_GT(changed["psnr"].num, 0.0);
  ASSERT_EQ(changed["failures"].items.size(), 1u);
  EXPECT_EQ(changed["failures"][0]["limit"].str, "differing");
  EXPECT_EQ(changed["failures"][0]["message"].str, "differing 50 > 0");
  const Json& s = doc["summary"];
  EXPECT_EQ(s["frames"].num, 5);
  EXPECT_EQ(s["compared"].num, 5);
  EXPECT_EQ(s["failed"].num, 1);
  EXPECT_EQ(s["missing"].num, 0);
  EXPECT_EQ(s["worst"].str, frameName(3));
  EXPECT_EQ(s["result"].str, "fail");
  EXPECT_EQ(s["sheet"].kind, Json::Null);  // --sheet-rows 0
}

TEST(DiffJson, EachFailureNamesItsLimit) {
  const fs::path dir = freshDir("diffci_reasons");
  makeFolders(dir, true);
  fs::remove(dir / "b" / frameName(1));
  writePng((dir / "b" / frameName(2)).string(), Image(20, 10));
  writeFile(dir / "b" / frameName(4), "not a png");
  const CliResult r =
      runStdout("diff " + pair(dir, "a", "b") + " --json --sheet-rows 0 --min-psnr 40");
  ASSERT_EQ(r.status, 1) << r.out;
  const Json doc = parseJson(r.out);
  auto limits = [&](int k) {
    std::vector<std::string> l;
    for (const Json& f : (*frameNamed(doc, frameName(k)))["failures"].items)
      l.push_back(f["limit"].str);
    return l;
  };
  EXPECT_EQ(limits(0), std::vector<std::string>{});
  EXPECT_EQ(limits(1), std::vector<std::string>{"missing"});
  EXPECT_EQ(limits(2), std::vector<std::string>{"size"});
  EXPECT_EQ(limits(3), (std::vector<std::string>{"differing", "psnr"}));
  EXPECT_EQ(limits(4), std::vector<std::string>{"unreadable"});
  EXPECT_EQ((*frameNamed(doc, frameName(1)))["compared"].b, false);
  EXPECT_EQ((*frameNamed(doc, frameName(1)))["psnr"].kind, Json::Null);
  EXPECT_EQ(doc["summary"]["failed"].num, 4);
  EXPECT_EQ(doc["summary"]["missing"].num, 1);
  // The text table gives the same reasons after FAIL.
  const CliResult t = run("diff " + pair(dir, "a", "b") + " --sheet-rows 0 --min-psnr 40");
  EXPECT_NE(t.out.find("FAIL  differing 50 > 0; psnr "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("FAIL  sizes differ: A is 40x30, B is 20x10"), std::string::npos) << t.out;
}

TEST(DiffJson, FailuresOnlyListsFailingFramesAndTheSummaryStillCountsAll) {
  const fs::path dir = freshDir("diffci_failures_only");
  makeFolders(dir, true);
  const std::string args = "diff " + pair(dir, "a", "b") + " --sheet-rows 0 --failures-only";
  const Json doc = parseJson(runStdout(args + " --json").out);
  ASSERT_EQ(doc["frames"].items.size(), 1u);
  EXPECT_EQ(doc["frames"][0]["name"].str, frameName(3));
  EXPECT_EQ(doc["summary"]["frames"].num, 5);
  const CliResult t = run(args);
  EXPECT_EQ(t.status, 1);
  EXPECT_EQ(t.out.find(frameName(0) + "  "), std::string::npos) << t.out;  // no passing rows
  EXPECT_NE(t.out.find(frameName(3) + "  "), std::string::npos) << t.out;
  // Two images that pass: nothing printed at all; exit 0.
  const CliResult same =
      run("diff " + pair(dir, "a/" + frameName(0), "b/" + frameName(0)) + " --failures-only");
  EXPECT_EQ(same.status, 0);
  EXPECT_EQ(same.out, "");
}

TEST(DiffJson, TwoImagesOfDifferentSizesFailWithExit1AndReasonSize) {
  const fs::path dir = freshDir("diffci_sizes");
  writePng((dir / "a.png").string(), frameImage(0));
  writePng((dir / "small.png").string(), Image(20, 10));
  CliResult r = run("diff " + pair(dir, "a.png", "small.png"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_EQ(r.out,
            "psnr=nan rmse=nan max=nan differing=nan size_a=40x30 size_b=20x10 threshold=2 "
            "result=fail reason=size\n");
  r = runStdout("diff " + pair(dir, "a.png", "small.png") + " --json");
  EXPECT_EQ(r.status, 1);
  const Json doc = parseJson(r.out);
  EXPECT_EQ(doc["mode"].str, "images");
  EXPECT_EQ(doc["frames"][0]["failures"][0]["limit"].str, "size");
  EXPECT_EQ(doc["summary"]["worst"].kind, Json::Null);
  // An unreadable file is still bad input.
  EXPECT_EQ(run("diff " + pair(dir, "a.png", "nope.png")).status, 2);
}

TEST(DiffJson, StringsAreEscapedAndInvalidUtf8Replaced) {
  EXPECT_EQ(jsonString("a\"b\\c\nd\x01"), "\"a\\\"b\\\\c\\nd\\u0001\"");
  EXPECT_EQ(jsonString("caf\xC3\xA9"), "\"caf\xC3\xA9\"");  // valid UTF-8 kept
  EXPECT_EQ(jsonString("x\xFFy"), "\"x\xEF\xBF\xBDy\"");    // invalid byte -> U+FFFD
  EXPECT_EQ(parseJson(jsonString("q\"\\\t\r")).str, "q\"\\\t\r");
}

// ---- JUnit ------------------------------------------------------------------------------

TEST(DiffJunit, OneTestcasePerFrameAFailureWithItsLimitAndWellFormedXml) {
  const fs::path dir = freshDir("diffci_junit");
  makeFolders(dir, true);
  // A frame whose name needs escaping, in both folders and different.
  const std::string odd = "frame_a&b<\"'>.png";
  writePng((dir / "a" / odd).string(), frameImage(1));
  writePng((dir / "b" / odd).string(), frameImage(2));
  const fs::path xmlPath = dir / "junit.xml";
  const CliResult r = run("diff " + pair(dir, "a", "b") + " --sheet-rows 0 --failures-only " +
                          "--junit " + xmlPath.string());
  ASSERT_EQ(r.status, 1) << r.out;
  const std::string xml = readFile(xmlPath);
  EXPECT_EQ(xmlProblem(xml), "") << xml;
  EXPECT_NE(xml.find("<testsuites name=\"partsim diff\" tests=\"6\" failures=\"2\""),
            std::string::npos)
      << xml;
  std::size_t cases = 0, failures = 0;
  for (std::size_t p = xml.find("<testcase "); p != std::string::npos;
       p = xml.find("<testcase ", p + 1))
    ++cases;
  for (std::size_t p = xml.find("<failure "); p != std::string::npos;
       p = xml.find("<failure ", p + 1))
    ++failures;
  EXPECT_EQ(cases, 6u);  // every frame, even with --failures-only (which is for stdout)
  EXPECT_EQ(failures, 2u);
  EXPECT_NE(xml.find("name=\"frame_a&amp;b&lt;&quot;&#39;&gt;.png\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<failure type=\"differing\" message=\"differing 50 &gt; 0\">"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<testcase classname=\"partsim.diff\" name=\"frame_00000.png\"/>"),
            std::string::npos)
      << xml;
  // The odd name in JSON too.
  const Json doc =
      parseJson(runStdout("diff " + pair(dir, "a", "b") + " --sheet-rows 0 --json").out);
  EXPECT_NE(frameNamed(doc, odd), nullptr);
  // --junit into a folder that does not exist: bad input, nothing compared.
  EXPECT_EQ(run("diff " + pair(dir, "a", "b") + " --junit " + (dir / "no/j.xml").string()).status,
            2);
}

TEST(DiffJunit, XmlEscapeHandlesMarkupControlsAndInvalidUtf8) {
  EXPECT_EQ(xmlEscape("<a & 'b' \"c\">"), "&lt;a &amp; &#39;b&#39; &quot;c&quot;&gt;");
  EXPECT_EQ(xmlEscape("x\x01y\xFFz"), "x\xEF\xBF\xBDy\xEF\xBF\xBDz");
  EXPECT_EQ(xmlEscape("t\tn\n"), "t\tn\n");
  EXPECT_EQ(xmlProblem("<a b=\"" + xmlEscape("<&>\"") + "\">" + xmlEscape("&<") + "</a>"), "");
  // The checker itself rejects what it should.
  EXPECT_NE(xmlProblem("<a b=\"<\"></a>"), "");
  EXPECT_NE(xmlProblem("<a>&b</a>"), "");
  EXPECT_NE(xmlProblem("<a><b></a>"), "");
}

// ---- the contact sheet: only when asked or when something failed -------------------------

TEST(DiffSheet, WrittenOnlyWhenAskedOrWhenAFrameFailed) {
  const fs::path dir = freshDir("diffci_sheet");
  makeFolders(dir, false);
  CliResult r = runIn(dir, "diff a b");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(fs::exists(dir / "diff_sheet.png")) << r.out;
  EXPECT_EQ(r.out.find("sheet:"), std::string::npos) << r.out;
  r = runIn(dir, "diff a b --sheet asked.png");  // asked for
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "asked.png"));
  r = runIn(dir, "diff a b --sheet-rows 2");
  EXPECT_TRUE(fs::exists(dir / "diff_sheet.png")) << r.out;
  fs::remove(dir / "diff_sheet.png");
  Image changed = frameImage(2);
  changed.pixel(0, 0)[0] = 0;
  changed.pixel(0, 0)[1] = 255;
  writePng((dir / "b" / frameName(2)).string(), changed);
  r = runIn(dir, "diff a b");  // a failure: the sheet, to show where
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(fs::exists(dir / "diff_sheet.png")) << r.out;
  const Json doc = parseJson(run("diff " + pair(dir, "a", "b") + " --json --sheet " +
                                 (dir / "s.png").string() + " 2>/dev/null; exit $?")
                                 .out);
  EXPECT_EQ(doc["summary"]["sheet"].str, (dir / "s.png").string());
}

// ---- anti-aliasing tolerant rule ---------------------------------------------------------

TEST(DiffAa, AOnePixelEdgeShiftIsExplainedATwoPixelShiftIsNot) {
  auto edge = [](int at) {
    Image img(20, 4);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 20; ++x) {
        std::uint8_t* p = img.pixel(x, y);
        p[0] = p[1] = p[2] = x < at ? 0 : 255;
        p[3] = 255;
      }
    return img;
  };
  const DiffRule exact{2, false}, aa{2, true};
  EXPECT_EQ(compareImages(edge(10), edge(11), exact).differing, 4u);  // one column
  EXPECT_EQ(compareImages(edge(10), edge(11), aa).differing, 0u);
  // Two columns off: x = 10 (A white, B black at 9..11) and x = 11 (B black, A white at 10..12).
  EXPECT_EQ(compareImages(edge(10), edge(12), aa).differing, 8u);
  EXPECT_EQ(compareImages(edge(12), edge(10), aa).differing, 8u);  // symmetric
  // The diff picture follows the rule: no red for the 1-px shift under --aa.
  const Image d = diffImage(edge(10), edge(11), aa);
  for (int x = 0; x < 20; ++x) EXPECT_LT(d.pixel(x, 2)[0], 128) << x;
  // A colour no neighbour has is not explained, even one pixel wide.
  Image dot = edge(10);
  dot.pixel(3, 1)[0] = 200;
  EXPECT_EQ(compareImages(edge(10), dot, aa).differing, 1u);
}

TEST(DiffAa, MutationOtherGlStackPassesAMovedParticleStillFails) {
  const fs::path dir = freshDir("diffci_aa");
  writePng((dir / "ref.png").string(), reference());
  writePng((dir / "other.png").string(), otherStack());
  writePng((dir / "moved.png").string(), otherStack(oneMoved()));
  // The exact rule rejects the other stack's frame: the test is not vacuous.
  const CliResult exact = run("diff " + pair(dir, "ref.png", "other.png"));
  EXPECT_EQ(exact.status, 1) << exact.out;
  const CliResult aa = run("diff " + pair(dir, "ref.png", "other.png") + " --aa");
  EXPECT_EQ(aa.status, 0) << aa.out;
  EXPECT_NE(aa.out.find(" differing=0 "), std::string::npos) << aa.out;
  // One particle moved by 3 px, on the other stack: fails, and the reason is the count.
  const CliResult moved = run("diff " + pair(dir, "ref.png", "moved.png") + " --aa");
  EXPECT_EQ(moved.status, 1) << moved.out;
  EXPECT_NE(moved.out.find("reason=differing"), std::string::npos) << moved.out;
  // The differing pixels are where the particle was and went: within its 5-px radius plus
  // the 3 px it moved, around (80..83, 40).
  const Image refImg = reference(), movedImg = otherStack(oneMoved());
  const Image d = diffImage(refImg, movedImg, DiffRule{2, true});
  int red = 0, redOutside = 0;
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x)
      if (d.pixel(x, y)[0] >= 128 && d.pixel(x, y)[1] == 0) {
        ++red;
        redOutside += std::hypot(x + 0.5 - 81.5, y + 0.5 - 40.0) > 8.0;
      }
  EXPECT_GT(red, 10);
  EXPECT_EQ(redOutside, 0);
}

// ---- SSIM ------------------------------------------------------------------------------

TEST(DiffSsim, ClosedFormsIdenticalAndConstantImages) {
  const Image a = reference();
  const SsimStats same = ssimStats(a, a, 1.0);
  EXPECT_EQ(same.mean, 1.0);
  EXPECT_EQ(same.low, 1.0);
  // Two constant images c1, c2: sigma = 0, so SSIM = (2 c1 c2 + C1) / (c1^2 + c2^2 + C1).
  auto flat = [](std::uint8_t v) {
    Image img(16, 16);
    for (std::size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = v;
    return img;
  };
  const double c1 = 100, c2 = 120, C1 = (0.01 * 255) * (0.01 * 255);
  const double want = (2 * c1 * c2 + C1) / (c1 * c1 + c2 * c2 + C1);
  const SsimStats s = ssimStats(flat(100), flat(120), 0.0);
  EXPECT_NEAR(s.mean, want, 1e-12);
  EXPECT_NEAR(s.low, want, 1e-12);
  EXPECT_THROW(ssimMap(flat(1), Image(3, 3)), InputError);
}

TEST(DiffSsim, MutationOtherGlStackPassesAMovedParticleFailsOnThePercentileNotTheMean) {
  const fs::path dir = freshDir("diffci_ssim");
  writePng((dir / "ref.png").string(), reference());
  writePng((dir / "other.png").string(), otherStack());
  writePng((dir / "moved.png").string(), otherStack(oneMoved()));
  const std::string limit = " --min-ssim 0.7 --ssim-percentile 1 --json";
  CliResult r = runStdout("diff " + pair(dir, "ref.png", "other.png") + limit);
  EXPECT_EQ(r.status, 0) << r.out;
  const Json other = parseJson(r.out)["frames"][0];
  EXPECT_GE(other["ssim_low"].num, 0.7);
  EXPECT_EQ(other["failures"].items.size(), 0u);  // the pixel count is not a limit here
  r = runStdout("diff " + pair(dir, "ref.png", "moved.png") + limit);
  EXPECT_EQ(r.status, 1) << r.out;
  const Json moved = parseJson(r.out)["frames"][0];
  EXPECT_LT(moved["ssim_low"].num, 0.7);
  EXPECT_GT(moved["ssim"].num, 0.7);  // the mean alone would have passed it
  ASSERT_EQ(moved["failures"].items.size(), 1u);
  EXPECT_EQ(moved["failures"][0]["limit"].str, "ssim");
  // --max-differing given with --min-ssim: the count is checked too.
  r = runStdout("diff " + pair(dir, "ref.png", "other.png") + limit + " --max-differing 0");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(parseJson(r.out)["frames"][0]["failures"][0]["limit"].str, "differing");
}
