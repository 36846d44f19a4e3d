// test_diff_dirs.cpp — `partsim diff DIR_A DIR_B` by running the binary on folders of small
// PNGs with known differences (per-frame table, summary, exit status, contact sheet), the
// two-image form's single metrics line (CONTRACT.md), and the contact-sheet building blocks
// (io/contact_sheet.h) directly.
#include <gtest/gtest.h>

#include <sstream>

#include "diff_test_frames.h"
#include "io/contact_sheet.h"
#include "io/png.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
using namespace difftest;
namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 5;

// dir/a and dir/b with the same kFrames frames.
void makeFolders(const fs::path& dir) {
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  for (int k = 0; k < kFrames; ++k) {
    writePng((dir / "a" / frameName(k)).string(), frameImage(k));
    writePng((dir / "b" / frameName(k)).string(), frameImage(k));
  }
}

// Overwrites a 10x5 block at (5, 5) of B's frame k with white: 50 pixels differ.
void changeFrame(const fs::path& dir, int k) {
  Image img = frameImage(k);
  for (int y = 5; y < 10; ++y)
    for (int x = 5; x < 15; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = p[1] = p[2] = 255;
    }
  writePng((dir / "b" / frameName(k)).string(), img);
}

std::string diffDirs(const fs::path& dir, const std::string& extra = "") {
  return "diff " + (dir / "a").string() + " " + (dir / "b").string() + " --sheet " +
         (dir / "sheet.png").string() + extra;
}

// The table line of one frame ("" if none).
std::string lineOf(const std::string& out, const std::string& frame) {
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(frame, 0) == 0) return line;
  return "";
}

std::string summaryOf(const std::string& out) {
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("summary:", 0) == 0) return line;
  return "";
}

int expectedSheetWidth(int columns, int cell) { return columns * cell + (columns + 1) * kSheetGap; }
int expectedSheetHeight(int rows, int cell, bool labels) {
  return rows * (cell + (labels ? kSheetLabelHeight : 0)) + (rows + 1) * kSheetGap;
}

}  // namespace

TEST(DiffDirs, IdenticalFoldersPassWithEveryFrameInTheTable) {
  const fs::path dir = freshDir("diffdirs_same");
  makeFolders(dir);
  const CliResult r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 0) << r.out;
  for (int k = 0; k < kFrames; ++k) {
    const std::string line = lineOf(r.out, frameName(k));
    ASSERT_FALSE(line.empty()) << frameName(k) << "\n" << r.out;
    EXPECT_NE(line.find("inf"), std::string::npos) << line;
    EXPECT_NE(line.find("pass"), std::string::npos) << line;
  }
  // A header row, and aligned columns: every row's "result" column starts at the same place.
  const std::string header = lineOf(r.out, "frame ");
  ASSERT_FALSE(header.empty()) << r.out;
  for (const char* col : {"psnr", "rmse", "max", "differing", "result"})
    EXPECT_NE(header.find(col), std::string::npos) << header;
  const std::size_t resultCol = header.find("result");
  for (int k = 0; k < kFrames; ++k) EXPECT_EQ(lineOf(r.out, frameName(k)).find("pass"), resultCol);
  const std::string s = summaryOf(r.out);
  EXPECT_NE(s.find("frames=5"), std::string::npos) << s;
  EXPECT_NE(s.find("compared=5"), std::string::npos) << s;
  EXPECT_NE(s.find("failed=0"), std::string::npos) << s;
  EXPECT_NE(s.find("result=pass"), std::string::npos) << s;
}

TEST(DiffDirs, OneChangedFrameIsTheWorstAndTheOnlyFailure) {
  const fs::path dir = freshDir("diffdirs_changed");
  makeFolders(dir);
  changeFrame(dir, 3);
  const CliResult r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 1) << r.out;
  for (int k = 0; k < kFrames; ++k) {
    const std::string line = lineOf(r.out, frameName(k));
    ASSERT_FALSE(line.empty()) << r.out;
    if (k == 3) {
      EXPECT_NE(line.find("FAIL"), std::string::npos) << line;
      EXPECT_NE(line.find(" 50 "), std::string::npos) << line;  // differing pixels
    } else {
      EXPECT_NE(line.find("pass"), std::string::npos) << line;
    }
  }
  const std::string s = summaryOf(r.out);
  EXPECT_NE(s.find("failed=1"), std::string::npos) << s;
  EXPECT_NE(s.find("worst=frame_00003.png"), std::string::npos) << s;
  EXPECT_NE(s.find("differing=50"), std::string::npos) << s;
  EXPECT_NE(s.find("result=fail"), std::string::npos) << s;
  EXPECT_EQ(s.find("psnr=inf"), std::string::npos) << s;  // the worst frame's metrics

  // The thresholds apply per frame: 50 of 1200 pixels is 4.2 %.
  EXPECT_EQ(run(diffDirs(dir, " --max-differing 5%")).status, 0);
  EXPECT_EQ(run(diffDirs(dir, " --max-differing 4%")).status, 1);
  EXPECT_EQ(run(diffDirs(dir, " --max-differing 50")).status, 0);
  EXPECT_EQ(run(diffDirs(dir, " --max-differing 50 --min-psnr 99")).status, 1);
  EXPECT_EQ(run(diffDirs(dir, " --threshold 255")).status, 0);
}

TEST(DiffDirs, AFrameMissingFromOneFolderFailsAndIsNamed) {
  const fs::path dir = freshDir("diffdirs_missing");
  makeFolders(dir);
  fs::remove(dir / "b" / frameName(2));
  CliResult r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 1) << r.out;
  std::string line = lineOf(r.out, frameName(2));
  EXPECT_NE(line.find("FAIL"), std::string::npos) << r.out;
  EXPECT_NE(line.find("missing from B"), std::string::npos) << line;
  EXPECT_NE(r.out.find("failed: frame_00002.png"), std::string::npos) << r.out;
  EXPECT_NE(summaryOf(r.out).find("missing=1"), std::string::npos) << r.out;

  // An extra frame in B counts the same way.
  writePng((dir / "b" / frameName(7)).string(), frameImage(7));
  r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 1) << r.out;
  EXPECT_NE(lineOf(r.out, frameName(7)).find("missing from A"), std::string::npos) << r.out;
}

TEST(DiffDirs, SizeMismatchOrUnreadableFrameFailsThatFrameWithAMessage) {
  const fs::path dir = freshDir("diffdirs_size");
  makeFolders(dir);
  writePng((dir / "b" / frameName(1)).string(), Image(20, 10));
  writeFile(dir / "b" / frameName(4), "not a png");
  const CliResult r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 1) << r.out;
  EXPECT_NE(lineOf(r.out, frameName(1)).find("sizes differ: A is 40x30, B is 20x10"),
            std::string::npos)
      << r.out;
  EXPECT_NE(lineOf(r.out, frameName(4)).find("cannot read PNG"), std::string::npos) << r.out;
  EXPECT_NE(lineOf(r.out, frameName(0)).find("pass"), std::string::npos) << r.out;
  EXPECT_NE(summaryOf(r.out).find("failed=2"), std::string::npos) << r.out;
}

TEST(DiffDirs, SheetHasOneRowOfThreeCellsPerWorstFrameWorstFirst) {
  const fs::path dir = freshDir("diffdirs_sheet");
  makeFolders(dir);
  changeFrame(dir, 3);
  // Default: up to 6 rows; 5 frames -> 5 rows of A | B | diff, cells at the frame width.
  CliResult r = run(diffDirs(dir));
  ASSERT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("sheet: " + (dir / "sheet.png").string()), std::string::npos) << r.out;
  Image sheet = readPng((dir / "sheet.png").string());
  EXPECT_EQ(sheet.width, expectedSheetWidth(3, kW));
  EXPECT_EQ(sheet.height, expectedSheetHeight(kFrames, kH, true));
  // Row 0 is frame 3: its diff cell (third column) has the red block at (5..14, 5..9).
  const int x0 = kSheetGap + 2 * (kW + kSheetGap), y0 = kSheetGap + kSheetLabelHeight;
  const std::uint8_t* red = sheet.pixel(x0 + 10, y0 + 7);
  EXPECT_GE(red[0], 128);
  EXPECT_EQ(red[1], 0);
  EXPECT_EQ(red[2], 0);
  // Row 0's B cell shows B's white block.
  const std::uint8_t* white = sheet.pixel(kSheetGap + (kW + kSheetGap) + 10, y0 + 7);
  EXPECT_EQ(white[0] + white[1] + white[2], 3 * 255);
  // Row 1's diff cell has no red (identical frames).
  const int y1 = y0 + kH + kSheetLabelHeight + kSheetGap;
  for (int y = y1; y < y1 + kH; ++y)
    for (int x = x0; x < x0 + kW; ++x) ASSERT_FALSE(sheet.pixel(x, y)[0] >= 128) << x << "," << y;

  r = run(diffDirs(dir, " --sheet-rows 2"));
  ASSERT_EQ(r.status, 1) << r.out;
  sheet = readPng((dir / "sheet.png").string());
  EXPECT_EQ(sheet.width, expectedSheetWidth(3, kW));
  EXPECT_EQ(sheet.height, expectedSheetHeight(2, kH, true));

  fs::remove(dir / "sheet.png");
  r = run(diffDirs(dir, " --sheet-rows 0"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_FALSE(fs::exists(dir / "sheet.png"));
}

TEST(DiffDirs, DefaultSheetIsWrittenInTheCurrentFolderWhenAFrameFailsAndPrinted) {
  const fs::path dir = freshDir("diffdirs_default_sheet");
  makeFolders(dir);
  changeFrame(dir, 3);
  const CliResult r = runIn(dir, "diff a b");
  ASSERT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("sheet: diff_sheet.png"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "diff_sheet.png"));
}

TEST(DiffDirs, BadInputIsAUsageError) {
  const fs::path dir = freshDir("diffdirs_bad");
  makeFolders(dir);
  fs::create_directories(dir / "empty");
  const std::string a = (dir / "a").string();
  const std::string file = (dir / "a" / frameName(0)).string();
  CliResult r = run("diff " + a + " " + file);  // a folder and a file
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("is a folder"), std::string::npos) << r.out;
  EXPECT_EQ(run("diff " + file + " " + a).status, 2);
  r = run("diff " + a + " " + (dir / "nope").string());  // a missing folder
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("nope"), std::string::npos) << r.out;
  r = run("diff " + a + " " + (dir / "empty").string());  // no frames
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("no frame_*.png"), std::string::npos) << r.out;
  EXPECT_EQ(run(diffDirs(dir, " --diff " + (dir / "d.png").string())).status, 2);
  EXPECT_EQ(run("diff " + a + " " + (dir / "b").string() + " --sheet " +
                (dir / "no" / "such" / "s.png").string())
                .status,
            2);
  EXPECT_EQ(run("diff " + file + " " + file + " --sheet " + (dir / "s.png").string()).status, 2);
}

TEST(DiffDirs, TwoImageFormStillPrintsItsSingleMetricsLine) {
  const fs::path dir = freshDir("diffdirs_two_images");
  makeFolders(dir);
  changeFrame(dir, 3);
  const std::string a = (dir / "a" / frameName(3)).string();
  const std::string b = (dir / "b" / frameName(3)).string();
  CliResult r = run("diff " + a + " " + b);
  EXPECT_EQ(r.status, 1);
  // One line: "psnr=<dB> rmse=<x> max=<n> differing=50 pixels=1200 threshold=2 result=fail
  // reason=differing".
  double psnr = 0, rmse = 0;
  int max = 0, consumed = 0;
  ASSERT_EQ(
      std::sscanf(r.out.c_str(), "psnr=%lf rmse=%lf max=%d %n", &psnr, &rmse, &max, &consumed), 3)
      << r.out;
  EXPECT_EQ(r.out.substr(static_cast<std::size_t>(consumed)),
            "differing=50 pixels=1200 threshold=2 result=fail reason=differing\n");
  EXPECT_GT(psnr, 0.0);
  EXPECT_GT(rmse, 0.0);
  EXPECT_GT(max, 0);
  r = run("diff " + a + " " + a + " --diff " + (dir / "d.png").string());
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, "psnr=inf rmse=0.000 max=0 differing=0 pixels=1200 threshold=2 result=pass\n");
  EXPECT_TRUE(fs::exists(dir / "d.png"));
  EXPECT_FALSE(fs::exists("diff_sheet.png"));  // no sheet for two images
}

// ---- io/contact_sheet.h -------------------------------------------------------------

TEST(ContactSheet, BoxFilterAveragesTheCoveredPixels) {
  Image img(4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = p[1] = p[2] = (x + y) % 2 ? 200 : 0;  // a checkerboard
      p[3] = 255;
    }
  const Image half = resizeBox(img, 2, 1);
  ASSERT_EQ(half.width, 2);
  ASSERT_EQ(half.height, 1);
  EXPECT_EQ(half.pixel(0, 0)[0], 100);
  EXPECT_EQ(half.pixel(1, 0)[1], 100);
  // A non-integer ratio: 4 -> 3 columns; the middle output pixel covers half of x=1 and x=2.
  Image ramp(4, 1);
  for (int x = 0; x < 4; ++x) ramp.pixel(x, 0)[0] = static_cast<std::uint8_t>(x * 60);
  const Image r3 = resizeBox(ramp, 3, 1);
  EXPECT_EQ(r3.pixel(0, 0)[0], 15);   // (0·1 + 60·1/3) / (4/3)
  EXPECT_EQ(r3.pixel(1, 0)[0], 90);   // (60 + 120) / 2
  EXPECT_EQ(r3.pixel(2, 0)[0], 165);  // (120·1/3 + 180·1)/(4/3)
  EXPECT_THROW(resizeBox(Image(), 2, 2), std::exception);
}

TEST(ContactSheet, GridSizeFollowsTheDocumentedLayout) {
  std::vector<Image> frames(10, Image(64, 48));
  Image sheet = makeContactSheet(frames, 4, 32);
  EXPECT_EQ(sheet.width, expectedSheetWidth(4, 32));
  EXPECT_EQ(sheet.height, expectedSheetHeight(3, 24, false));
  sheet = makeContactSheet(frames, 4, 32, {"frame 0"});
  EXPECT_EQ(sheet.height, expectedSheetHeight(3, 24, true));
  // The label is drawn: some label-coloured pixels in the first label strip.
  int lit = 0;
  for (int y = kSheetGap; y < kSheetGap + kSheetLabelHeight; ++y)
    for (int x = kSheetGap; x < kSheetGap + 32; ++x)
      lit += sheet.pixel(x, y)[0] == kSheetLabelColor[0];
  EXPECT_GT(lit, 10);
  EXPECT_EQ(makeContactSheet(std::vector<Image>(2, Image(8, 8)), 4, 8).width,
            expectedSheetWidth(2, 8));
  EXPECT_THROW(makeContactSheet({}, 4, 32), std::exception);
  EXPECT_THROW(makeContactSheet(frames, 0, 32), std::exception);
}
