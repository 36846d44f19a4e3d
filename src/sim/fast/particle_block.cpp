#include "sim/fast/particle_block.h"

#include <algorithm>
#include <cstring>

namespace partsim::fast {

void ParticleBlock::getState(double* out) const {
  const std::size_t n3 = 3 * (end_ - begin_);
  std::memcpy(out, ps_.x.data() + 3 * begin_, n3 * sizeof(double));
  std::memcpy(out + n3, ps_.v.data() + 3 * begin_, n3 * sizeof(double));
}

void ParticleBlock::setState(const double* in, double t) {
  const std::size_t n3 = 3 * (end_ - begin_);
  std::memcpy(ps_.x.data() + 3 * begin_, in, n3 * sizeof(double));
  std::memcpy(ps_.v.data() + 3 * begin_, in + n3, n3 * sizeof(double));
  t_ = t;
}

void ParticleBlock::derivEval(double* out) {
  // 3. gather [v, f/m], as ParticleSystem::derivEval
  const std::size_t n3 = 3 * (end_ - begin_);
  std::memcpy(out, ps_.v.data() + 3 * begin_, n3 * sizeof(double));
  accelEval(out + n3);
}

void ParticleBlock::accelEval(double* a) {
  seconds_.resize(forces_.forceCount());
  double* seconds = timed_ ? seconds_.data() : nullptr;
  const double* w = ps_.invMass.data();
  double f[3 * kTile];
  if (captureNext_) forces_.startCapture();
  for (std::size_t b = begin_; b < end_; b += kTile) {
    const std::size_t e = std::min(end_, b + kTile);
    double* ab = a + 3 * (b - begin_);
    if (forces_.fusedAccel(b, e, ab, seconds)) continue;  // 1-4 in one loop
    forces_.forces(b, e, t_, f, seconds);  // 1-3: clear, the per-particle forces, contacts
    for (std::size_t i = 0; i < e - b; ++i) {
      const double wi = w[b + i];
      ab[3 * i + 0] = f[3 * i + 0] * wi;
      ab[3 * i + 1] = f[3 * i + 1] * wi;
      ab[3 * i + 2] = f[3 * i + 2] * wi;
    }
  }
  if (captureNext_) forces_.stopCapture(), captureNext_ = false;
}

}  // namespace partsim::fast
