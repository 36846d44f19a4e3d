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
  forEachTile([&](std::size_t b, std::size_t e, double* seconds) {
    double* ab = a + 3 * (b - begin_);
    if (forces_.fusedAccel(b, e, ab, seconds)) return;  // 1-4 in one loop
    double f[3 * kTile];
    forces_.forces(b, e, t_, f, seconds);  // 1-3: clear, the per-particle forces, contacts
    const double* w = ps_.invMass.data() + b;
    for (std::size_t i = 0; i < e - b; ++i) {
      ab[3 * i + 0] = f[3 * i + 0] * w[i];
      ab[3 * i + 1] = f[3 * i + 1] * w[i];
      ab[3 * i + 2] = f[3 * i + 2] * w[i];
    }
  });
}

void ParticleBlock::stepSymplecticEuler(double h) {
  forEachTile([&](std::size_t b, std::size_t e, double* seconds) {
    if (forces_.fusedStep(b, e, h, seconds)) return;  // forces, f/m and the update in one loop
    double f[3 * kTile];
    forces_.forces(b, e, t_, f, seconds);
    const double* w = ps_.invMass.data() + b;
    double* x = ps_.x.data() + 3 * b;
    double* v = ps_.v.data() + 3 * b;
    for (std::size_t i = 0; i < e - b; ++i)
      for (std::size_t c = 0; c < 3; ++c) {
        const double a = f[3 * i + c] * w[i];
        v[3 * i + c] += h * a;
        x[3 * i + c] += h * v[3 * i + c];
      }
  });
  t_ += h;
}

}  // namespace partsim::fast
