// multiversion.h — PARTSIM_MULTIVERSION: a hot loop compiled twice, for AVX2 (four doubles
// per vector) and for the baseline x86-64 (SSE2, two), the copy picked once at load time by
// the CPU (GCC's target_clones, an ELF ifunc). Only for loops whose every element is computed
// by the same few IEEE operations whatever the vector width: no reductions (but sums into a
// fixed set of explicit partial sums, each its own chain, as CG's dot products do), and no fused
// multiply-add (partsim_sim is compiled with -ffp-contract=off, and "avx2" does not enable
// FMA), so both copies give the same bits and a run is bit-identical on any x86-64 machine.
// Elsewhere (other CPUs and compilers) it is nothing.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__)
#define PARTSIM_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define PARTSIM_MULTIVERSION
#endif
