// overlay.h — text in the picture: what scene/overlay_spec.h asks for, laid out for a frame
// and drawn onto its finished RGBA image (after read-back, before the PNG, MP4 and GIF
// sinks), so neither the simulation nor the renderer changes. Pixels: io/overlay_draw.h.
//
//   corner box   title, "t = 1.50 s", "rk4, dt = 0.001 s", captions, at overlay.corner
//   lane labels  each [compare] lane's integrator, centred under the lane: the lane's anchor
//                (lane_label_at, else the bottom of the scene's initial extent) shifted by the
//                lane's offset and projected through the frame's camera (none for a lane
//                whose centre is behind the camera or beside the frame); kept inside the frame
//   colour bar   the first color_by = "speed" | "age" ramp of the scene, with its range, in the
//                bottom-right corner (bottom-left when the corner box is there)
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/view.h"
#include "io/overlay_draw.h"
#include "scene/scene_spec.h"

namespace partsim {

class FrameOverlay {
 public:
  // nullptr when the scene and flags ask for nothing: no box, no labelled lanes, no colour
  // bar (then nothing is drawn and the frames are the renderer's pixels).
  static std::unique_ptr<FrameOverlay> make(const SceneSpec& spec);
  explicit FrameOverlay(const SceneSpec& spec);

  // The camera frame `index` is drawn with, when the scene's camera moves (RunOutputs::submit;
  // the last two are kept: one frame is in flight).
  void noteCamera(int index, const CameraSpec& camera);
  // Draws frame `index`'s overlay onto its image.
  void draw(Image& img, int index) const;

  // Where each part went in the last draw (tests): empty rects for parts not drawn.
  struct Placed {
    Rect box, colorBar;
    std::vector<Rect> lanes;  // one per lane, in lane order
  };
  const Placed& placed() const { return placed_; }

 private:
  std::vector<OverlayLine> boxLines(int index, const OverlayMetrics& m) const;
  void drawLaneLabels(Image& img, const CameraSpec& camera) const;
  const CameraSpec& cameraOf(int index) const;

  OverlaySpec spec_;
  CameraSpec camera_;  // the scene's (still) camera
  int fps_ = 30;
  int prerollFrames_ = 0;  // [scene] preroll: frame k shows t = (k + prerollFrames_) / fps
  double duration_ = 0.0;
  std::string solverLine_;
  std::vector<std::string> laneNames_;                  // empty: no lane labels
  std::vector<std::array<double, 3>> laneLo_, laneHi_;  // each lane's anchor box, shifted
  bool colorBar_ = false;
  ColorBarSpec bar_;
  struct Noted {
    int index = -1;
    CameraSpec camera;
  };
  std::array<Noted, 2> noted_;
  mutable Placed placed_;
};

// The anchor box of lane labels in scene coordinates (before a lane's shift): the point
// lane_label_at, else the bottom face of the box around the scene's initial particles
// ([[particle]] with radii, [[particles]] blocks, cloths, emitter positions).
void laneAnchor(const SceneSpec& spec, std::array<double, 3>& lo, std::array<double, 3>& hi);

}  // namespace partsim
