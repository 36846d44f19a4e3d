// trails.h — the recent path of every particle, for drawing trails (integral curves in a
// flow field, orbits). Exists only when a scene asks for trails: one ring of the last
// `length` output-frame positions per live particle, keyed by id, exported oldest first.
// With a selection ([render] trail_particles) only the chosen particles are recorded and
// drawn: one ring each, nothing kept for the others.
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
  // Trails of the particles at these indices only (fixed particles: their indices never
  // change; World::permanent).
  TrailHistory(int length, std::vector<std::size_t> only)
      : length_(length), only_(std::move(only)) {}
  // Appends the current positions; forgets particles that are gone.
  void record(const ParticleSystem& ps);
  // One polyline per live particle with at least two points, in particle (id) order,
  // coloured like the particle (`colors`: rgb per particle, as in the Frame).
  void fill(const ParticleSystem& ps, const std::vector<float>& colors, TrailDraw& out) const;
  int length() const { return length_; }
  std::size_t ringCount() const { return rings_.size(); }  // particles with a history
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

  // Particle indices to visit: the selection, or all n (selection empty).
  template <class Fn>
  void forEachTraced(std::size_t n, Fn&& fn) const {
    if (only_.empty()) {
      for (std::size_t i = 0; i < n; ++i)
        if (!isHidden(i)) fn(i);
    } else {
      for (const std::size_t i : only_)
        if (i < n) fn(i);
    }
  }

  int length_;
  std::vector<std::size_t> only_;  // [render] trail_particles; empty: every particle
  std::vector<std::pair<std::size_t, std::size_t>> hidden_;
  std::uint64_t stamp_ = 0;
  std::unordered_map<std::uint64_t, Ring> rings_;
};

}  // namespace partsim
