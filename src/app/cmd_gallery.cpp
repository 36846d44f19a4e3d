// cmd_gallery.cpp — `partsim gallery [SCENES...] [-o DIR]`: renders every scene (default:
// scenes/*.toml of the current folder) with the same pipeline as `render` into DIR/<name>/,
// writes DIR/<name>/sheet.png (4x3 evenly spaced frames) and DIR/index.html (one section per
// scene: title, the description from the scene file's leading # comments, the video, the
// sheet and the run summary). A scene that fails is reported (stderr and its section) and
// the others still render; the exit status is that of the first failure (0 if none).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "app/interrupt.h"
#include "app/pipeline.h"
#include "app/review_commands.h"
#include "core/error.h"
#include "io/contact_sheet.h"
#include "io/gallery_page.h"
#include "io/png.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

// Collects what is written to a FILE* into a string (POSIX open_memstream).
class MemoryStream {
 public:
  MemoryStream() : file_(open_memstream(&buf_, &len_)) {
    if (file_ == nullptr) throw RunError("gallery: cannot capture the run summary");
  }
  ~MemoryStream() {
    if (file_ != nullptr) std::fclose(file_);
    std::free(buf_);
  }
  MemoryStream(const MemoryStream&) = delete;
  MemoryStream& operator=(const MemoryStream&) = delete;
  std::FILE* file() { return file_; }
  std::string text() {
    std::fflush(file_);
    return std::string(buf_ ? buf_ : "", len_);
  }

 private:
  char* buf_ = nullptr;
  std::size_t len_ = 0;
  std::FILE* file_;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

// The `#` lines at the top of a scene file (leading blank lines skipped), without the `#`
// and one following space. A first line "fountain.toml — text" (the repository's
// convention) loses its "fountain.toml — " prefix.
std::string sceneDescription(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  bool started = false, first = true;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = trim(line);
    if (t.empty() && !started) continue;
    if (t.empty() || t[0] != '#') break;
    started = true;
    std::string text = t.substr(1);
    if (!text.empty() && text[0] == ' ') text.erase(0, 1);
    if (first) {
      const std::string file = fs::path(path).filename().string();
      for (const char* sep : {" \xE2\x80\x94 ", " \xE2\x80\x93 ", " - ", ": "}) {
        const std::string prefix = file + sep;
        if (text.rfind(prefix, 0) == 0) {
          text.erase(0, prefix.size());
          break;
        }
      }
      first = false;
    }
    // Lines of a paragraph are joined (the comment's own wrapping is not the page's); a
    // blank comment line starts a new paragraph.
    if (trim(text).empty())
      out += "\n\n";
    else
      out += (out.empty() || out.back() == '\n' ? "" : " ") + text;
  }
  return trim(out);
}

std::vector<std::string> defaultScenes() {
  std::vector<std::string> scenes;
  std::error_code ec;
  for (fs::directory_iterator it("scenes", ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code ec2;
    if (it->path().extension() == ".toml" && it->is_regular_file(ec2))
      scenes.push_back(it->path().string());
  }
  std::sort(scenes.begin(), scenes.end());
  if (scenes.empty())
    throw InputError("gallery: no scenes/*.toml in the current folder (" +
                     fs::current_path(ec).string() + "); name the scene files to render");
  return scenes;
}

// Up to columns*rows frame indices, evenly spaced from the first frame to the last.
std::vector<int> sheetFrames(int frames) {
  const int cells = kGalleryColumns * kGalleryRows;
  std::vector<int> idx;
  if (frames <= cells) {
    for (int k = 0; k < frames; ++k) idx.push_back(k);
    return idx;
  }
  for (int i = 0; i < cells; ++i)
    idx.push_back(
        static_cast<int>(std::lround(static_cast<double>(i) * (frames - 1) / (cells - 1))));
  return idx;
}

// The video's poster (what the page shows before it plays): the middle frame, where the
// scene is under way; frame 0 is often its set-up (a jet not yet emitted, a cloth not yet
// fallen).
int posterFrame(int frames) { return (frames - 1) / 2; }

void writeSceneSheet(const SceneSpec& spec, const fs::path& dir) {
  std::vector<Image> images;
  std::vector<std::string> labels;
  for (int k : sheetFrames(spec.frameCount())) {
    char name[32], label[64];
    std::snprintf(name, sizeof name, "frame_%05d.png", k);
    std::snprintf(label, sizeof label, "frame %d  t=%.2f s", k, spec.frameTime(k));
    images.push_back(readPng((dir / name).string()));
    labels.emplace_back(label);
  }
  const int cellWidth = std::min(kGalleryMaxCellWidth, images.front().width);
  writePng((dir / "sheet.png").string(),
           makeContactSheet(images, kGalleryColumns, cellWidth, labels));
}

std::string detailsOf(const SceneSpec& s) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%d frames at %dx%d, %d fps, %.3g s, %s", s.frameCount(),
                s.render.width, s.render.height, s.fps, s.duration, s.integrator.c_str());
  return buf;
}

// One scene of the gallery: its spec (none when it failed to load) and its page section.
struct Item {
  std::optional<SceneSpec> spec;
  GallerySection section;
  int status = kExitOk;
};

// Every scene loaded (a failure is reported and kept as its section's error); two scenes of
// one [scene] name are an InputError, since their outputs would overwrite each other.
std::vector<Item> loadItems(const std::vector<std::string>& paths, const Overrides& overrides) {
  std::vector<Item> items(paths.size());
  std::map<std::string, std::string> fileOfName;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    Item& it = items[i];
    it.section.sourceFile = paths[i];
    it.section.title = fs::path(paths[i]).stem().string();
    it.section.description = sceneDescription(paths[i]);
    try {
      it.spec = loadScene(paths[i], overrides);
    } catch (const Error& e) {
      std::fprintf(stderr, "partsim: error: %s\n", e.what());
      it.section.error = e.what();
      it.status = e.exitCode();
      continue;
    }
    const std::string& name = it.spec->name;
    if (auto [at, fresh] = fileOfName.emplace(name, paths[i]); !fresh)
      throw InputError("gallery: " + at->second + " and " + paths[i] + " are both named \"" + name +
                       "\" ([scene] name): their outputs would overwrite each other");
    it.section.name = name;
    it.section.title = name;
    it.section.details = detailsOf(*it.spec);
  }
  return items;
}

void makeOutputFolder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir))
    throw InputError("gallery: cannot create output folder '" + dir + "'" +
                     (ec ? ": " + ec.message() : std::string()));
}

// The section of a rendered scene: its summary (also printed), video, poster and sheet.
void fillRendered(Item& it, const SceneSpec& spec, const fs::path& dir, int rc,
                  const std::string& summary) {
  it.status = rc;
  it.section.summary = summary;
  std::fputs(it.section.summary.c_str(), stdout);
  if (rc != kExitOk) {
    it.section.error = "render exited with status " + std::to_string(rc);
    return;
  }
  writeSceneSheet(spec, dir);
  it.section.ok = true;
  it.section.video = spec.name + "/" + spec.name + ".mp4";
  char poster[48];
  std::snprintf(poster, sizeof poster, "/frame_%05d.png", posterFrame(spec.frameCount()));
  it.section.poster = spec.name + poster;
  it.section.sheet = spec.name + "/sheet.png";
  it.section.width = spec.render.width;
  it.section.height = spec.render.height;
}

// Renders scene i of n into outDir/<name>/ with the pipeline of `render`. Returns the
// pipeline's status when it was interrupted (>= 128), else kExitOk (the scene's own status
// is in it.status).
int renderItem(Item& it, std::size_t i, std::size_t n, const std::string& path,
               const GalleryOptions& o) {
  const SceneSpec& spec = *it.spec;
  const fs::path dir = fs::path(o.outDir) / spec.name;
  std::printf("gallery: [%zu/%zu] %s (%s)\n", i + 1, n, spec.name.c_str(), path.c_str());
  std::fflush(stdout);
  RunOptions ro;
  ro.render = true;
  ro.outDir = dir.string();
  ro.quiet = o.quiet;
  ro.command = "render";
  MemoryStream summary;
  ro.summaryOut = summary.file();
  try {
    const int rc = runPipeline(spec, ro);
    if (rc >= 128) return rc;  // interrupted: stop, leave the page as it was
    fillRendered(it, spec, dir, rc, summary.text());
  } catch (const Error& e) {
    std::fprintf(stderr, "partsim: error: %s: %s\n", path.c_str(), e.what());
    it.section.ok = false;
    it.section.error = e.what();
    it.status = e.exitCode();
  }
  return kExitOk;
}

void writeIndex(const std::vector<Item>& items, const std::string& outDir, int failed) {
  std::vector<GallerySection> sections;
  for (const Item& it : items) sections.push_back(it.section);
  const std::string index = (fs::path(outDir) / "index.html").string();
  writeTextFileAtomic(index, galleryHtml(sections, "partsim gallery"));
  std::printf("gallery: wrote %s (%zu scene%s, %d failed)\n", index.c_str(), items.size(),
              items.size() == 1 ? "" : "s", failed);
  std::fflush(stdout);
}

}  // namespace

// Stages: load every scene -> output folder -> render each (a failure is its section's
// error) -> index.html. The exit status is the first failure's.
int cmdGallery(const GalleryOptions& o) {
  const std::vector<std::string> paths = o.scenes.empty() ? defaultScenes() : o.scenes;
  std::vector<Item> items = loadItems(paths, o.overrides);
  makeOutputFolder(o.outDir);
  int status = kExitOk, failed = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    Item& it = items[i];
    if (interrupted()) return 128 + interruptSignal();
    if (it.spec) {
      const int rc = renderItem(it, i, items.size(), paths[i], o);
      if (rc >= 128) return rc;
    }
    if (it.status != kExitOk) {
      ++failed;
      if (status == kExitOk) status = it.status;
    }
  }
  writeIndex(items, o.outDir, failed);
  return status;
}

}  // namespace partsim
