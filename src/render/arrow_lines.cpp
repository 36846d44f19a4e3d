#include "render/arrow_lines.h"

#include <cstdint>

namespace partsim {
namespace {

glm::vec3 vec(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

void addLine(TrailDraw& t, const glm::vec3& a, const glm::vec3& b,
             const std::array<float, 3>& rgb) {
  for (const glm::vec3& p : {a, b}) {
    t.points.insert(t.points.end(), {p.x, p.y, p.z});
    t.colors.insert(t.colors.end(), rgb.begin(), rgb.end());
  }
  t.offsets.push_back(static_cast<std::uint32_t>(t.points.size() / 3));
}

// A unit vector perpendicular to the shaft `dir` (unit) and, where it can be, to the line of
// sight `sight`: the barbs then lie across the picture.
glm::vec3 sideOf(const glm::vec3& dir, const glm::vec3& sight) {
  glm::vec3 side = glm::cross(dir, sight);
  if (glm::dot(side, side) < 1e-12f * glm::dot(sight, sight)) {  // looking along the shaft
    const glm::vec3 axis = std::abs(dir.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    side = glm::cross(dir, axis);
  }
  return glm::normalize(side);
}

}  // namespace

void arrowLines(const std::vector<ArrowDraw>& arrows, const glm::vec3& eye,
                std::vector<TrailDraw>& out) {
  out.clear();
  for (const ArrowDraw& a : arrows) {
    const glm::vec3 tail = vec(a.tail), tip = vec(a.tip);
    const float len = glm::length(tip - tail);
    if (!(len > 1e-9f)) continue;
    if (out.empty() || out.back().width != a.width) {
      out.emplace_back();
      out.back().offsets.push_back(0);
      out.back().width = a.width;
      out.back().fade = false;
    }
    TrailDraw& t = out.back();
    const glm::vec3 dir = (tip - tail) / len;
    const glm::vec3 side = sideOf(dir, tip - eye);
    const glm::vec3 back = tip - kArrowHeadLength * len * dir;
    const glm::vec3 off = kArrowHeadHalfWidth * kArrowHeadLength * len * side;
    addLine(t, tail, tip, a.color);
    addLine(t, tip, back + off, a.color);
    addLine(t, tip, back - off, a.color);
  }
}

}  // namespace partsim
