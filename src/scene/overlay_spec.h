// overlay_spec.h — the text drawn on the finished frames (app/overlay.h draws it): the
// [overlay] table of a scene and the command-line flags of `render` and `simulate` that
// override it (--title, --caption, --overlay-corner, --overlay, --no-overlay). Three parts:
//   the corner box   title, simulated time, integrator and dt, caption lines (only with an
//                    [overlay] table or a flag that asks for it);
//   lane labels      each [compare] lane's integrator under the lane (on when a scene has lanes);
//   a colour bar     the colour ramp of color_by = "speed" or "age", with its quantity, unit and
//                    range (on when a scene colours by one of them).
// With none of the three, nothing is drawn and the frames are the renderer's pixels.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace partsim {

// Where the corner box goes.
inline const std::vector<std::string> kOverlayCorners = {"top-left", "top-right", "bottom-left",
                                                         "bottom-right"};

// Overlay text: printable ASCII (the font has no other glyphs), at most this many bytes a line.
inline constexpr std::size_t kMaxOverlayText = 120;
inline constexpr std::size_t kMaxOverlayCaptions = 8;

struct OverlaySpec {
  bool box = false;  // the corner box: true with an [overlay] table or --title/--caption/--overlay
  std::string title;
  std::vector<std::string> captions;
  std::string corner = "top-left";  // one of kOverlayCorners
  bool time = true;                 // "t = 1.50 s"
  bool solver = true;               // "rk4, dt = 0.001 s"
  bool laneLabels = true;           // [compare] lanes: each lane's integrator under it
  bool colorBar = true;             // color_by = "speed" | "age": a colour bar
  // The point (scene coordinates, before a lane's shift) under which each lane's label goes;
  // unset: the bottom centre of the scene's initial extent (app/overlay.cpp).
  std::optional<std::array<double, 3>> laneLabelAt;
};

// The overlay flags of `render` / `simulate`, as given (each unset when not given).
struct OverlayFlags {
  std::optional<std::string> title;
  std::vector<std::string> captions;  // --caption, in order (repeatable)
  std::optional<std::string> corner;
  bool on = false;   // --overlay: the corner box (time, integrator and dt) without a title
  bool off = false;  // --no-overlay: nothing at all, whatever the scene says

  bool any() const { return title || !captions.empty() || corner || on || off; }
  // As (flag, value) pairs, e.g. {"--title", "Fountain"}, {"--no-overlay", ""}: what the frame
  // cache's manifest records (one "overlay_flag" line each) and reads back with fromPairs.
  std::vector<std::pair<std::string, std::string>> toPairs() const;
  static OverlayFlags fromPairs(const std::vector<std::pair<std::string, std::string>>& pairs);
};

// Why `text` cannot be drawn (a byte outside printable ASCII, or longer than kMaxOverlayText),
// or "" when it can.
std::string overlayTextProblem(const std::string& text);

// The flags applied on top of the scene's [overlay]: --no-overlay turns everything off;
// --title, --caption, --overlay-corner and --overlay turn the corner box on and set what they
// name (captions from the flags replace the scene's). Throws InputError naming the flag when a
// text or corner is not valid.
void applyOverlayFlags(OverlaySpec& overlay, const OverlayFlags& flags);

}  // namespace partsim
