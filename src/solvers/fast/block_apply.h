// block_apply.h — fast layer: the hybrid preconditioner's pass over the particles
// (multilevel_preconditioner.h, applyHybrid), z_i = D_i⁻¹ r_i + z_c[agg_i] (agg_i < 0: no
// correction), with D_i⁻¹ a symmetric 3×3 block (xx yy zz xy xz yz). The reference is
// applyBlock then three additions (block_jacobi.h). The AVX2 copy computes one particle in one
// register (fast/block3_avx2.h): the same bits. It runs where the CPU has AVX2 and
// fast::enabled().
#pragma once

#include <cstddef>
#include <cstdint>

namespace partsim::fast {

// Particles [begin, end): z_i = D_i⁻¹ r_i, plus zc[3 agg_i ..] where agg_i >= 0.
void blockJacobiPlusCorrection(const double* inv, const double* r, const std::int32_t* agg,
                               const double* zc, double* z, std::size_t begin, std::size_t end);
// Testing: the plain C++ copy even where the CPU has AVX2 (process-wide).
void usePortableBlockApply(bool on);

}  // namespace partsim::fast
