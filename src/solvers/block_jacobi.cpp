// block_jacobi.cpp — block_jacobi.h.
#include "solvers/block_jacobi.h"

#include "solvers/cg_reductions.h"

namespace partsim {

void invertBlocks(double* blocks, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &blocks[6 * i];
    const double xx = b[0], yy = b[1], zz = b[2], xy = b[3], xz = b[4], yz = b[5];
    const double cxx = yy * zz - yz * yz, cyy = xx * zz - xz * xz, czz = xx * yy - xy * xy;
    const double cxy = xz * yz - xy * zz, cxz = xy * yz - xz * yy, cyz = xy * xz - xx * yz;
    const double det = xx * cxx + xy * cxy + xz * cxz;
    if (!(det > 0.0)) {  // not positive definite (NaN forces): fall back to the diagonal
      b[0] = xx != 0.0 ? 1.0 / xx : 0.0, b[1] = yy != 0.0 ? 1.0 / yy : 0.0;
      b[2] = zz != 0.0 ? 1.0 / zz : 0.0, b[3] = b[4] = b[5] = 0.0;
      continue;
    }
    const double inv = 1.0 / det;
    b[0] = cxx * inv, b[1] = cyy * inv, b[2] = czz * inv;
    b[3] = cxy * inv, b[4] = cxz * inv, b[5] = cyz * inv;
  }
}

bool BlockJacobi::prepare(ImplicitSystem& sys) {
  // A's diagonal blocks are symmetric positive definite: the mass plus positive semi-definite
  // spring and drag terms.
  const std::size_t n = sys.particleCount();
  inv_.resize(6 * n);
  if (!sys.systemDiagonal(inv_.data())) return false;
  invertBlocks(inv_.data(), n);
  return true;
}

void BlockJacobi::apply(const double* r, double* z) const {
  parallel::forRange(inv_.size() / 6, cg::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) applyBlock(&inv_[6 * i], &r[3 * i], &z[3 * i]);
  });
}

}  // namespace partsim
