#include "scene/draw_reader.h"

#include <algorithm>

#include "scene/table_reader.h"

namespace partsim {
namespace {

// A non-empty array of particle indices (integers >= 0), sorted with repeats dropped; the
// upper bound is checked by checkModelDraw once the particle count is known.
std::vector<std::size_t> readIndices(TableReader& r, const std::string& key) {
  const toml::node* n = r.node(key);
  if (!n) return {};
  const toml::array* a = n->as_array();
  if (!a || a->empty())
    r.fail(n->source(), key, "expected a non-empty array of particle indices, got " + describe(*n));
  std::vector<std::size_t> out;
  for (const auto& e : *a) {
    if (!e.is_integer() || e.as_integer()->get() < 0)
      r.fail(e.source(), key, "expected a particle index (an integer >= 0), got " + describe(e));
    out.push_back(static_cast<std::size_t>(e.as_integer()->get()));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// A key that only means something with `needs`: an error without it.
void requireWith(TableReader& r, const std::string& key, bool given, const std::string& needs) {
  if (given || !r.has(key)) return;
  r.fail(r.node(key)->source(), key, "has no effect without " + needs);
}

void readSprings(TableReader& r, ModelDrawSpec& d) {
  d.springs = r.string("springs", "none", {"none", "lines"}) == "lines";
  SpringLineParams& p = d.springLines;
  if (const toml::node* n = r.node("spring_color")) {
    if (const auto* text = n->as_string()) {
      if (text->get() != "strain")
        r.fail(n->source(), "spring_color",
               "expected \"strain\" or a colour [r, g, b], got " + describe(*n));
      p.byStrain = true;
    } else {
      p.color = r.color(*n, "spring_color");
    }
  }
  p.width = static_cast<float>(
      r.real("spring_width", p.width, 0.0, 64.0, "a width in pixels (at 720 rows), > 0", true));
  p.strainRange = r.real("strain_range", p.strainRange, 0.0, 10.0,
                         "a strain (extension / rest length), > 0 and <= 10", true);
  for (const char* key : {"spring_color", "spring_width", "strain_range"})
    requireWith(r, key, d.springs, "springs = \"lines\"");
  requireWith(r, "strain_range", p.byStrain, "spring_color = \"strain\"");
}

void readArrows(TableReader& r, ModelDrawSpec& d) {
  const std::string what = r.string("arrows", "none", {"none", "velocity", "force"});
  d.arrows = what != "none";
  ArrowParams& p = d.arrowParams;
  p.quantity = what == "force" ? ArrowQuantity::Force : ArrowQuantity::Velocity;
  p.particles = readIndices(r, "arrow_particles");
  p.scale = r.real("arrow_scale", p.scale, 0.0, 1e6,
                   "metres of arrow per m/s (velocity) or per N (force), > 0", true);
  p.color = r.color("arrow_color", p.color);
  p.width = static_cast<float>(
      r.real("arrow_width", p.width, 0.0, 64.0, "a width in pixels (at 720 rows), > 0", true));
  for (const char* key : {"arrow_particles", "arrow_scale", "arrow_color", "arrow_width"})
    requireWith(r, key, d.arrows, "arrows = \"velocity\" or \"force\"");
  if (d.arrows && p.particles.empty())
    r.fail(r.node("arrows")->source(), "arrows",
           "needs arrow_particles, the particles to draw arrows for (e.g. [0, 3])");
}

// The fixed particles of the scene, in index order: explicit and rope, blocks, cloths.
long long fixedParticles(const SceneSpec& s) {
  long long n = static_cast<long long>(s.particles.size());
  for (const BlockSpec& b : s.blocks) n += b.count;
  for (const ClothSpec& c : s.cloths) n += static_cast<long long>(c.params.nu) * c.params.nv;
  return n;
}

void checkIndices(TableReader& r, const std::string& key, long long count) {
  const toml::node* n = r.node(key);
  if (!n) return;
  for (const auto& e : *n->as_array())
    if (e.as_integer()->get() >= count)
      r.fail(e.source(), key,
             "expected the index of one of the scene's " + std::to_string(count) +
                 " particles ([[particle]] and [[rope]], then [[particles]], then [[cloth]]), 0 "
                 "to " +
                 std::to_string(count - 1) + ", got " + describe(e));
}

}  // namespace

void readModelDraw(TableReader& r, SceneSpec& s) {
  readSprings(r, s.draw);
  readArrows(r, s.draw);
  s.draw.trailParticles = readIndices(r, "trail_particles");
  requireWith(r, "trail_particles", s.trails > 0, "trails = N (the trail length in frames)");
}

void readEntityTrail(TableReader& r, SceneSpec& s, std::size_t first, std::size_t count,
                     bool rope) {
  if (!r.has("trail")) return;
  std::size_t from = first, to = first;  // the chosen particles: [from, to)
  if (rope) {
    const std::string which = r.string("trail", "none", {"none", "end", "all"});
    if (which == "end") from = first + count - 1;
    if (which != "none") to = first + count;
  } else if (r.boolean("trail", false)) {
    to = first + count;
  }
  if (s.trails == 0 && to > from)
    r.fail(r.node("trail")->source(), "trail",
           "has no effect without [render] trails = N (the trail length in frames)");
  for (std::size_t i = from; i < to; ++i) s.draw.trailParticles.push_back(i);
}

void checkModelDraw(const toml::table& root, const std::string& path, SceneSpec& s) {
  std::vector<std::size_t>& chosen = s.draw.trailParticles;
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  const toml::node* render = root.get("render");
  if (!render || !render->is_table()) return;
  TableReader r(*render->as_table(), path, "[render]");
  const long long count = fixedParticles(s);
  checkIndices(r, "arrow_particles", count);
  checkIndices(r, "trail_particles", count);
  if (s.draw.arrows && s.draw.arrowParams.quantity == ArrowQuantity::Force && !s.fields.empty())
    r.fail(r.node("arrows")->source(), "arrows",
           "\"force\" has no forces to show in a velocity-field scene ([[field]] sets the "
           "velocity); use \"velocity\"");
}

}  // namespace partsim
