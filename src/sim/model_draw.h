// model_draw.h — the model drawn into the Frame where the scene asks for it ([render] springs,
// arrows): springs as straight lines between their particles, optionally coloured by strain,
// and velocity or force arrows for chosen particles. Each object exists only when its key is
// given (World::springLines, World::arrows are null otherwise: nothing runs, nothing is kept).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/frame.h"
#include "sim/forces/spring.h"

namespace partsim {

class ParticleSystem;

// The colour of a spring of strain ε = (|l| − r)/r (Hooke's extension over the rest length):
// s = clamp(ε / range, −1, 1); `neutral` at s = 0, blended linearly towards kStretched at
// s = 1 and towards kCompressed at s = −1. A spring of rest length 0 is drawn neutral.
struct StrainColors {
  static constexpr std::array<float, 3> kStretched{1.0f, 0.12f, 0.08f};
  static constexpr std::array<float, 3> kCompressed{0.15f, 0.35f, 1.0f};
  static std::array<float, 3> at(double strain, double range, const std::array<float, 3>& neutral);
};

struct SpringLineParams {
  bool byStrain = false;                           // spring_color = "strain"
  std::array<float, 3> color{0.85f, 0.85f, 0.9f};  // one colour, or the neutral of the strain map
  double strainRange = 0.1;                        // |ε| drawn fully red or blue
  float width = 2.0f;                              // pixels at 720 rows
};

// The scene's [[spring]]s (and spring-linked [[rope]]s) as a trail layer of opaque two-point
// lines, x_a to x_b, one per spring, in declaration order. Cloth springs are not here: a
// cloth is drawn as its mesh.
class SpringLines {
 public:
  SpringLines(std::vector<SpringDef> springs, const SpringLineParams& p)
      : springs_(std::move(springs)), p_(p) {}
  void fill(const ParticleSystem& ps, TrailDraw& out) const;
  std::size_t count() const { return springs_.size(); }

 private:
  std::vector<SpringDef> springs_;
  SpringLineParams p_;
};

enum class ArrowQuantity { Velocity, Force };

struct ArrowParams {
  ArrowQuantity quantity = ArrowQuantity::Velocity;
  std::vector<std::size_t> particles;  // indices of the scene's fixed particles
  double scale = 0.1;                  // metres of arrow per m/s, or per N
  std::array<float, 3> color{1.0f, 0.85f, 0.2f};
  float width = 2.0f;  // pixels at 720 rows
};

// One arrow per chosen particle from x to x + scale·q, q its velocity or the force on it: the
// sum of the force objects' contributions (gravity, drag, fields, springs, attraction) at the
// frame's state, without resting-contact and constraint forces. Computing the force leaves the
// accumulators and the forces' timers as they were (the run does not change).
class ParticleArrows {
 public:
  explicit ParticleArrows(ArrowParams p) : p_(std::move(p)) {}
  void fill(ParticleSystem& ps, std::vector<ArrowDraw>& out) const;

 private:
  ArrowParams p_;
};

}  // namespace partsim
