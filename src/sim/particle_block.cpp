#include "sim/particle_block.h"

#include <cstring>

namespace partsim {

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
  f_.resize(3 * (end_ - begin_));
  seconds_.resize(ps_.forces().size());
  ps_.computeForces(begin_, end_, t_, f_.data(),
                    seconds_.data());  // 1-2: clear and apply the per-particle forces
  const double* f = f_.data();
  const double* w = ps_.invMass.data() + begin_;
  for (std::size_t i = 0; i < end_ - begin_; ++i) {
    a[3 * i + 0] = f[3 * i + 0] * w[i];
    a[3 * i + 1] = f[3 * i + 1] * w[i];
    a[3 * i + 2] = f[3 * i + 2] * w[i];
  }
}

}  // namespace partsim
