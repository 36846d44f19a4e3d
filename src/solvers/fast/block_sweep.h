// block_sweep.h — fast layer: the block Gauss–Seidel sweeps of block_gauss_seidel.h on a level
// whose edge blocks lie in one array (6 doubles per edge: the hybrid's and v-cycle's coarse
// levels), in AVX2: each 3×3 block product in one register (fast/block3_avx2.h), added to the
// row's sum in the row's order: the same bits as the plain sweeps. blockSweepsAvailable() says
// whether to use them (an AVX2 CPU and fast::enabled()).
#pragma once

#include "solvers/block_gauss_seidel.h"

namespace partsim::fast {

bool blockSweepsAvailable();
// Testing: the plain sweeps even where the CPU has AVX2 (process-wide).
void usePortableBlockSweeps(bool on);
// forwardSweepFromZero and backwardSweep of block_gauss_seidel.h with blockOf(e) = edge + 6 e.
void forwardSweepFromZeroAvx2(const BlockGraph& g, const double* dinv, const double* edge,
                              const double* r, double* z, double* t);
void backwardSweepAvx2(const BlockGraph& g, const double* dinv, const double* edge, const double* r,
                       double* z);

}  // namespace partsim::fast
