#include "sim/trails.h"

#include "sim/particle_system.h"

namespace partsim {

void TrailHistory::record(const ParticleSystem& ps) {
  ++stamp_;
  const std::size_t n = ps.count();
  std::size_t recorded = 0;
  forEachTraced(n, [&](std::size_t i) {
    ++recorded;
    Ring& r = rings_[ps.id[i]];
    if (r.xyz.empty()) r.xyz.resize(static_cast<std::size_t>(length_) * 3);
    for (int k = 0; k < 3; ++k)
      r.xyz[static_cast<std::size_t>(r.next) * 3 + k] = static_cast<float>(ps.x[3 * i + k]);
    r.next = (r.next + 1) % length_;
    if (r.size < length_) ++r.size;
    r.stamp = stamp_;
  });
  if (rings_.size() > recorded)  // some particles died: drop their rings
    std::erase_if(rings_, [&](const auto& kv) { return kv.second.stamp != stamp_; });
}

void TrailHistory::fill(const ParticleSystem& ps, const std::vector<float>& colors,
                        TrailDraw& out) const {
  out.points.clear();
  out.colors.clear();
  out.offsets.assign(1, 0);
  const std::size_t n = ps.count();
  forEachTraced(n, [&](std::size_t i) {
    const auto it = rings_.find(ps.id[i]);
    if (it == rings_.end() || it->second.size < 2) return;
    const Ring& r = it->second;
    const int first = (r.next - r.size + length_) % length_;
    for (int j = 0; j < r.size; ++j) {
      const auto at = static_cast<std::size_t>((first + j) % length_) * 3;
      out.points.insert(out.points.end(), r.xyz.begin() + static_cast<std::ptrdiff_t>(at),
                        r.xyz.begin() + static_cast<std::ptrdiff_t>(at + 3));
      out.colors.insert(out.colors.end(), colors.begin() + static_cast<std::ptrdiff_t>(3 * i),
                        colors.begin() + static_cast<std::ptrdiff_t>(3 * i + 3));
    }
    out.offsets.push_back(static_cast<std::uint32_t>(out.points.size() / 3));
  });
}

}  // namespace partsim
