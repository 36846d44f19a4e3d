// trails.h — the recent path of every particle, for drawing trails (integral curves in a
// flow field, orbits). Exists only when a scene asks for trails: one ring of the last
// `length` output-frame positions per live particle, keyed by id, exported oldest first.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/frame.h"

namespace partsim {

class ParticleSystem;

class TrailHistory {
 public:
  explicit TrailHistory(int length) : length_(length) {}
  // Appends the current positions; forgets particles that are gone.
  void record(const ParticleSystem& ps);
  // One polyline per live particle with at least two points, in particle (id) order,
  // coloured like the particle (`colors`: rgb per particle, as in the Frame).
  void fill(const ParticleSystem& ps, const std::vector<float>& colors, TrailDraw& out) const;
  int length() const { return length_; }
  // Particle index ranges [first, first + count) that get no trail (cloths drawn as a mesh).
  void setHidden(std::vector<std::pair<std::size_t, std::size_t>> ranges) {
    hidden_ = std::move(ranges);
  }

 private:
  struct Ring {
    std::vector<float> xyz;  // length_ * 3, circular
    int next = 0, size = 0;
    std::uint64_t stamp = 0;  // the last record() that saw the particle
  };
  bool isHidden(std::size_t i) const {
    for (const auto& [first, count] : hidden_)
      if (i >= first && i < first + count) return true;
    return false;
  }

  int length_;
  std::vector<std::pair<std::size_t, std::size_t>> hidden_;
  std::uint64_t stamp_ = 0;
  std::unordered_map<std::uint64_t, Ring> rings_;
};

}  // namespace partsim
