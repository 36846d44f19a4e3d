// test_gallery.cpp — `partsim gallery` by running the binary on two tiny scenes (160x120,
// 0.5 s): the page (titles, descriptions, <video> sources that exist, sheets, summaries,
// escaping), the default scenes/*.toml, a failing scene, and — when Debian's `chromium` is
// installed (scripts/install-deps.sh --browser) — the page in a headless browser: a
// screenshot that is not blank and every video playable (canPlayType + loaded metadata).
#include <gtest/gtest.h>

#include <set>

#include "io/contact_sheet.h"
#include "io/png.h"
#include "io/video_sink.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;
namespace fs = std::filesystem;

namespace {

std::string sceneText(const std::string& comment, const std::string& name,
                      const std::string& color) {
  return comment + R"(
[scene]
name = ")" +
         name + R"("
duration = 0.5
fps = 20
# not part of the description
[camera]
eye = [0.0, 1.0, 4.0]
target = [0.0, 1.0, 0.0]
[render]
width = 320
height = 240
[[particle]]
position = [0.0, 1.0, 0.0]
radius = 0.15
color = )" +
         color + R"(
pinned = true
[[particle]]
position = [-0.8, 1.5, 0.0]
radius = 0.1
color = [0.9, 0.9, 0.2]
[[force]]
type = "gravity"
)";
}

const char* kAlphaComment =
    "# alpha.toml — A red ball & a <falling> yellow one.\n"
    "# Second line of alpha's \"description\".\n";
const char* kBetaComment =
    "\n# Beta: a green ball, pinned.\n"
    "#\n"
    "# After a blank comment line.\n";

// Writes alpha.toml and beta.toml into dir; returns their paths.
std::vector<std::string> writeScenes(const fs::path& dir) {
  return {writeFile(dir / "alpha.toml", sceneText(kAlphaComment, "alpha", "[1.0, 0.1, 0.1]")),
          writeFile(dir / "beta.toml", sceneText(kBetaComment, "beta", "[0.1, 0.9, 0.2]"))};
}

// Renders the two scenes into dir/out (160x120 by --size); asserts success.
fs::path renderGallery(const fs::path& dir) {
  const std::vector<std::string> scenes = writeScenes(dir);
  const CliResult r = run("gallery " + scenes[0] + " " + scenes[1] + " -o " +
                          (dir / "out").string() + " --size 160x120 --quiet");
  EXPECT_EQ(r.status, 0) << r.out;
  return dir / "out";
}

// Every piece of `text` that follows `open`, up to (not including) the next `close`.
std::vector<std::string> between(const std::string& text, const std::string& open,
                                 const std::string& close) {
  std::vector<std::string> out;
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at)) {
    at += open.size();
    const std::size_t end = text.find(close, at);
    if (end == std::string::npos) break;
    out.push_back(text.substr(at, end - at));
  }
  return out;
}

bool leftovers(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp") != std::string::npos || n.find("partsim-") != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST(Gallery, PageHasEverySceneWithTitleDescriptionVideoSheetAndSummary) {
  const fs::path dir = freshDir("gallery_page");
  const fs::path out = renderGallery(dir);
  ASSERT_TRUE(fs::exists(out / "index.html"));
  const std::string html = readFile(out / "index.html");

  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<html lang=\"en\">"), std::string::npos);
  EXPECT_NE(html.find("<meta charset=\"utf-8\">"), std::string::npos);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  // Self-contained: no external resources.
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);

  EXPECT_NE(html.find("<h2>alpha</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>beta</h2>"), std::string::npos);
  // Descriptions from the leading comment blocks, escaped, the "alpha.toml — " prefix gone.
  // Lines of a paragraph joined with a space; a blank comment line separates paragraphs.
  EXPECT_NE(html.find("A red ball &amp; a &lt;falling&gt; yellow one. Second line of "
                      "alpha&#39;s &quot;description&quot;."),
            std::string::npos)
      << html;
  EXPECT_EQ(html.find("alpha.toml —"), std::string::npos);
  EXPECT_NE(html.find("Beta: a green ball, pinned.\n\nAfter a blank comment line."),
            std::string::npos)
      << html;
  EXPECT_EQ(html.find("not part of the description"), std::string::npos);

  // One <video> per scene, with the required attributes and a <source> that exists.
  const auto videos = between(html, "<video ", ">");
  ASSERT_EQ(videos.size(), 2u) << html;
  for (const auto& v : videos)
    for (const char* a : {"controls", "muted", "playsinline", "preload=\"metadata\""})
      EXPECT_NE(v.find(a), std::string::npos) << v;
  const auto sources = between(html, "<source src=\"", "\" type=\"video/mp4\">");
  ASSERT_EQ(sources, (std::vector<std::string>{"alpha/alpha.mp4", "beta/beta.mp4"})) << html;
  for (const auto& s : sources) {
    ASSERT_TRUE(fs::exists(out / s)) << s;
    const VideoInfo info = probeVideo((out / s).string());
    EXPECT_EQ(info.codec, "h264");
    EXPECT_EQ(info.width, 160);
    EXPECT_EQ(info.height, 120);
    EXPECT_EQ(info.frames, 11);  // round(0.5 × 20) + 1
  }

  // The posters: the middle frame (frame 5 of 0..10), where the scene is under way, not
  // frame 0, its set-up; each is a frame that was written.
  const auto posters = between(html, " poster=\"", "\"");
  ASSERT_EQ(posters, (std::vector<std::string>{"alpha/frame_00005.png", "beta/frame_00005.png"}))
      << html;
  for (const auto& p : posters) EXPECT_TRUE(fs::exists(out / p)) << p;

  // The sheets: 4x3 cells at the frame width (11 frames: 3 rows), labelled.
  const auto imgs = between(html, "<img src=\"", "\"");
  ASSERT_EQ(imgs, (std::vector<std::string>{"alpha/sheet.png", "beta/sheet.png"}));
  for (const auto& s : imgs) {
    const Image sheet = readPng((out / s).string());
    EXPECT_EQ(sheet.width, 4 * 160 + 5 * kSheetGap) << s;
    EXPECT_EQ(sheet.height, 3 * (120 + kSheetLabelHeight) + 4 * kSheetGap) << s;
  }

  // The run summaries in <pre>, escaped ("->" of the energy line).
  EXPECT_EQ(between(html, "<pre>partsim render: ", "</pre>").size(), 2u) << html;
  EXPECT_NE(html.find("-&gt;"), std::string::npos);
  EXPECT_NE(html.find("11 frames at 160x120"), std::string::npos);
  EXPECT_FALSE(leftovers(out));
}

TEST(Gallery, DefaultsToScenesFolderAndOutput) {
  const fs::path dir = freshDir("gallery_default");
  fs::create_directories(dir / "scenes");
  writeFile(dir / "scenes" / "alpha.toml", sceneText(kAlphaComment, "alpha", "[1.0, 0.1, 0.1]"));
  const CliResult r = runIn(dir, "gallery --size 160x120 --duration 0.2 --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "output" / "index.html"));
  EXPECT_TRUE(fs::exists(dir / "output" / "alpha" / "alpha.mp4"));
  EXPECT_TRUE(fs::exists(dir / "output" / "alpha" / "frame_00004.png"));  // 0.2 s × 20 + 1
  EXPECT_TRUE(fs::exists(dir / "output" / "alpha" / "sheet.png"));
  EXPECT_NE(r.out.find("wrote output/index.html"), std::string::npos) << r.out;

  // No scenes folder: a usage error naming what is missing.
  const fs::path empty = freshDir("gallery_default_none");
  const CliResult none = runIn(empty, "gallery");
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("scenes/*.toml"), std::string::npos) << none.out;
}

TEST(Gallery, AFailingSceneIsReportedAndTheOthersStillRender) {
  const fs::path dir = freshDir("gallery_failing");
  const std::vector<std::string> scenes = writeScenes(dir);
  const std::string bad =
      writeFile(dir / "bad.toml", "# bad.toml — has a typo.\n[scene]\nname = \"bad\"\nfsp = 3\n");
  const CliResult r = run("gallery " + scenes[0] + " " + bad + " -o " + (dir / "out").string() +
                          " --size 160x120 --quiet");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("fsp"), std::string::npos) << r.out;
  const std::string html = readFile(dir / "out" / "index.html");
  EXPECT_NE(html.find("<source src=\"alpha/alpha.mp4\""), std::string::npos) << html;
  EXPECT_NE(html.find("<h2>bad</h2>"), std::string::npos) << html;
  EXPECT_NE(html.find("Not rendered:"), std::string::npos) << html;
  EXPECT_NE(html.find("has a typo."), std::string::npos) << html;

  // Two scenes with the same [scene] name would overwrite each other: refused up front.
  const std::string twin = writeFile(dir / "twin.toml", readFile(scenes[0]));
  const CliResult dup = run("gallery " + scenes[0] + " " + twin + " -o " + (dir / "dup").string() +
                            " --size 160x120 --quiet");
  EXPECT_EQ(dup.status, 2) << dup.out;
  EXPECT_NE(dup.out.find("both named"), std::string::npos) << dup.out;
  EXPECT_FALSE(fs::exists(dir / "dup" / "alpha"));
}

// ---- in a headless browser (optional: needs Debian's chromium) ------------------------

namespace {

const char* kChromium = "/usr/bin/chromium";

std::string chromium(const fs::path& profile, const std::string& args) {
  fs::remove_all(profile);
  return std::string("timeout 120 ") + kChromium +
         " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
         " --disable-background-networking --disable-component-update --disable-sync"
         " --user-data-dir='" +
         profile.string() + "' " + args;
}

std::string shell(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  *status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return out;
}

// The <body ...> start tag of a dumped DOM, and one of its numeric attributes (-1 if absent).
std::string bodyTag(const std::string& dom) {
  const auto tags = between(dom, "<body", ">");
  return tags.empty() ? std::string() : tags.front();
}

int bodyAttr(const std::string& dom, const std::string& name) {
  const auto values = between(bodyTag(dom), " " + name + "=\"", "\"");
  return values.empty() ? -1 : std::atoi(values.front().c_str());
}

}  // namespace

TEST(GalleryBrowser, ScreenshotIsNotBlankAndEveryVideoCanPlay) {
  if (!fs::exists(kChromium))
    GTEST_SKIP() << kChromium
                 << " not installed (optional: scripts/install-deps.sh --browser installs "
                    "Debian's chromium); the page is checked without a browser by Gallery.*";
  const fs::path dir = freshDir("gallery_browser");
  const fs::path out = renderGallery(dir);
  const std::string url = "file://" + fs::absolute(out / "index.html").string();

  // The screenshot: many colours (text, sheets, poster frames), not one flat background.
  int status = -1;
  const fs::path shot = dir / "shot.png";
  std::string log = shell(chromium(dir / "profile1", "--window-size=1280,2000 --screenshot='" +
                                                         shot.string() + "' '" + url + "' 2>&1"),
                          &status);
  ASSERT_EQ(status, 0) << log;
  ASSERT_TRUE(fs::exists(shot)) << log;
  const Image img = readPng(shot.string());
  EXPECT_EQ(img.width, 1280);
  EXPECT_EQ(img.height, 2000);
  std::set<std::uint32_t> colours;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      colours.insert(std::uint32_t{p[0]} << 16 | std::uint32_t{p[1]} << 8 | p[2]);
    }
  EXPECT_GT(colours.size(), 200u) << "the screenshot looks blank";
  // The red and green balls of the two sheets are on screen.
  int red = 0, green = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.pixel(x, y);
      red += p[0] > 150 && p[1] < 80 && p[2] < 80;
      green += p[1] > 150 && p[0] < 100 && p[2] < 120;
    }
  EXPECT_GT(red, 50);
  EXPECT_GT(green, 50);

  // The page's own check, read back from the DOM: every <video> can play H.264 and loaded
  // its metadata.
  const std::string dom =
      shell(chromium(dir / "profile2",
                     "--virtual-time-budget=10000 --dump-dom '" + url + "' 2>/dev/null"),
            &status);
  ASSERT_EQ(status, 0) << dom;
  const std::string body = bodyTag(dom);
  EXPECT_EQ(bodyAttr(dom, "data-videos"), 2) << body;
  EXPECT_EQ(bodyAttr(dom, "data-videos-checked"), 2) << body;
  EXPECT_EQ(bodyAttr(dom, "data-videos-ok"), 2) << body;
  EXPECT_EQ(bodyAttr(dom, "data-videos-decoded"), 2) << body;
  EXPECT_NE(dom.find("2 of 2 videos can play in this browser"), std::string::npos) << body;
}
