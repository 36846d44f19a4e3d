#include "sim/forces/attraction.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "sim/particle_system.h"

namespace partsim {

namespace {

constexpr std::size_t kTile = 32;         // particles per block of the parallel schedule
constexpr std::size_t kEnergyRows = 256;  // fixed row chunk of the potential-energy sum

}  // namespace

void Attraction::apply(ParticleSystem& ps) {
  const std::size_t n = ps.count();
  const double* x = ps.x.data();
  const double* m = ps.mass.data();
  double* f = ps.f.data();
  const double kk = k_, soft2 = soft2_;
  // The pair (p, q), p < q: f_p -= s l, f_q += s l.
  const auto pair = [x, m, f, kk, soft2](std::size_t p, std::size_t q) {
    const double l[3] = {x[3 * p] - x[3 * q], x[3 * p + 1] - x[3 * q + 1],
                         x[3 * p + 2] - x[3 * q + 2]};
    const double r2 = l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + soft2;
    if (r2 == 0.0) return;  // coincident and unsoftened: no direction, no force
    const double s = kk * m[p] * m[q] / (r2 * std::sqrt(r2));
    for (int k = 0; k < 3; ++k) {
      f[3 * p + k] -= s * l[k];
      f[3 * q + k] += s * l[k];
    }
  };
  const std::size_t blocks = (n + kTile - 1) / kTile;
  // O(n²): at 20 M particles one pass takes hours, so a stop request (Ctrl-C) ends it early
  // (polled per row and per tile); the World then stops the run (core/stop_flag.h).
  if (parallel::parts(blocks, 2) <= 1) {
    for (std::size_t p = 0; p < n && !ps.stopRequested(); ++p)
      for (std::size_t q = p + 1; q < n; ++q) pair(p, q);
    return;
  }
  // In parallel, bit for bit the loop above. That loop adds to f_i the pair terms of its
  // partners j in increasing order of j. Cut the particles into blocks of kTile; the tile
  // (I, J), I <= J, is the pairs p in block I, q in block J (q > p when I = J), run in the
  // loop's order, so it continues the sums of block I's particles with block J's partners
  // and of block J's with block I's. Block B's sums need the tiles (min(B, P), max(B, P))
  // for P = 0, 1, ... in turn: their anti-diagonals I + J = B + P increase, so running the
  // anti-diagonals one after another keeps every sum in its order. The tiles of one
  // anti-diagonal touch disjoint blocks (I1 < I2 <= J2 < J1), so they run in parallel.
  const auto tile = [&](std::size_t bi, std::size_t bj) {
    if (ps.stopRequested()) return;
    const std::size_t p0 = bi * kTile, p1 = std::min(n, p0 + kTile);
    const std::size_t q0 = bj * kTile, q1 = std::min(n, q0 + kTile);
    for (std::size_t p = p0; p < p1; ++p)
      for (std::size_t q = std::max(q0, p + 1); q < q1; ++q) pair(p, q);
  };
  for (std::size_t d = 0; d + 1 < 2 * blocks; ++d) {
    const std::size_t first = d >= blocks ? d - blocks + 1 : 0, last = d / 2;  // I range
    parallel::forRange(last - first + 1, 1, [&](std::size_t b, std::size_t e) {
      for (std::size_t t = b; t < e; ++t) tile(first + t, d - first - t);
    });
  }
}

double Attraction::potentialEnergy(const ParticleSystem& ps) const {
  const std::size_t n = ps.count();
  // Rows in fixed chunks, summed in chunk order (parallel.h): thread-count independent.
  return parallel::sum(n, kEnergyRows, [&](std::size_t b, std::size_t end) {
    double e = 0.0;
    for (std::size_t p = b; p < end && !ps.stopRequested(); ++p)  // O(n²): see apply()
      for (std::size_t q = p + 1; q < n; ++q) {
        double r2 = soft2_;
        for (int k = 0; k < 3; ++k) {
          const double d = ps.x[3 * p + k] - ps.x[3 * q + k];
          r2 += d * d;
        }
        if (r2 > 0.0) e -= k_ * ps.mass[p] * ps.mass[q] / std::sqrt(r2);
      }
    return e;
  });
}

}  // namespace partsim
