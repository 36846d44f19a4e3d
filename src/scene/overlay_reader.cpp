#include "scene/overlay_reader.h"

#include <algorithm>
#include <cstdio>

#include "core/error.h"
#include "scene/overlay_spec.h"
#include "scene/table_reader.h"

namespace partsim {

namespace {

// A text key: a string the overlay font can draw (overlayTextProblem), else an error at it.
std::string overlayText(TableReader& r, const toml::node& n, const std::string& key) {
  if (!n.is_string()) r.fail(n.source(), key, "expected a string, got " + describe(n));
  const std::string text = n.as_string()->get();
  if (const std::string problem = overlayTextProblem(text); !problem.empty())
    r.fail(n.source(), key, problem);
  return text;
}

void readCaptions(TableReader& r, OverlaySpec& o) {
  const toml::node* n = r.node("captions");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || a->size() > kMaxOverlayCaptions)
    r.fail(n->source(), "captions",
           "expected an array of at most " + std::to_string(kMaxOverlayCaptions) +
               " strings, got " + describe(*n));
  for (const auto& e : *a) o.captions.push_back(overlayText(r, e, "captions"));
}

}  // namespace

std::string overlayTextProblem(const std::string& text) {
  for (const char c : text)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) {
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(c));
      return "expected printable ASCII text (the overlay font has no other characters), got "
             "the byte " +
             std::string(byte);
    }
  if (text.size() > kMaxOverlayText)
    return "expected at most " + std::to_string(kMaxOverlayText) + " characters, got " +
           std::to_string(text.size());
  return "";
}

void readOverlay(TableReader& r, SceneSpec& s) {
  OverlaySpec& o = s.overlay;
  o.box = true;
  if (const toml::node* n = r.node("title")) o.title = overlayText(r, *n, "title");
  readCaptions(r, o);
  o.corner = r.string("corner", o.corner, kOverlayCorners);
  o.time = r.boolean("time", o.time);
  o.solver = r.boolean("solver", o.solver);
  o.laneLabels = r.boolean("lane_labels", o.laneLabels);
  if (r.has("lane_label_at"))
    o.laneLabelAt = r.vec3("lane_label_at", {0, 0, 0}, "a point [x, y, z] in metres");
  o.colorBar = r.boolean("color_bar", o.colorBar);
}

// ---- the command-line flags -----------------------------------------------------------------

std::vector<std::pair<std::string, std::string>> OverlayFlags::toPairs() const {
  std::vector<std::pair<std::string, std::string>> out;
  if (off) out.emplace_back("--no-overlay", "");
  if (on) out.emplace_back("--overlay", "");
  if (title) out.emplace_back("--title", *title);
  for (const std::string& c : captions) out.emplace_back("--caption", c);
  if (corner) out.emplace_back("--overlay-corner", *corner);
  return out;
}

OverlayFlags OverlayFlags::fromPairs(
    const std::vector<std::pair<std::string, std::string>>& pairs) {
  OverlayFlags f;
  for (const auto& [flag, value] : pairs) {
    if (flag == "--no-overlay") f.off = true;
    if (flag == "--overlay") f.on = true;
    if (flag == "--title") f.title = value;
    if (flag == "--caption") f.captions.push_back(value);
    if (flag == "--overlay-corner") f.corner = value;
  }
  return f;
}

void applyOverlayFlags(OverlaySpec& o, const OverlayFlags& f) {
  auto check = [](const char* flag, const std::string& text) {
    if (const std::string problem = overlayTextProblem(text); !problem.empty())
      throw InputError(std::string(flag) + ": " + problem);
  };
  if (f.off && (f.title || !f.captions.empty() || f.corner || f.on))
    throw InputError("--no-overlay: contradicts " +
                     std::string(f.title               ? "--title"
                                 : !f.captions.empty() ? "--caption"
                                 : f.corner            ? "--overlay-corner"
                                                       : "--overlay") +
                     " (give one or the other)");
  if (f.off) {
    o.box = o.laneLabels = o.colorBar = false;
    return;
  }
  if (f.title) check("--title", *f.title), o.title = *f.title;
  if (f.captions.size() > kMaxOverlayCaptions)
    throw InputError("--caption: at most " + std::to_string(kMaxOverlayCaptions) + " lines, got " +
                     std::to_string(f.captions.size()));
  for (const std::string& c : f.captions) check("--caption", c);
  if (!f.captions.empty()) o.captions = f.captions;
  if (f.corner) {
    if (std::find(kOverlayCorners.begin(), kOverlayCorners.end(), *f.corner) ==
        kOverlayCorners.end())
      throw InputError("--overlay-corner: " + expectedOneOf(kOverlayCorners, *f.corner));
    o.corner = *f.corner;
  }
  if (f.title || !f.captions.empty() || f.corner || f.on) o.box = true;
}

}  // namespace partsim
