// spring_padded_product.h — fast layer: the springs' part of the implicit step matrix times a
// vector, on vectors of 4 doubles per particle (x, y, z, then a 0 in p, scratch in out), so a
// spring reads and writes a particle with one 4-wide load and store. For one linearised
// spring, w = (u, α), d = p_a - p_b (d₃ = 0):
//   v = w ∘ d,  s = α ((v₀ + v₂) + (v₁ + v₃)),  q = s w + β d,  out_a += q,  out_b -= q,
// which is C (p_a - p_b) with C = α u uᵀ + β I (sim/forces/spring.h). Two copies: plain C++
// (spring_padded_product.cpp) and AVX2 intrinsics (spring_padded_avx2.cpp), the same
// operations in the same order lane by lane, so the same bits on any x86-64 CPU; the AVX2
// copy runs where the CPU has it. No fused multiply-add in either (-ffp-contract=off; the
// "avx2" target does not enable FMA).
#pragma once

#include <cstddef>
#include <cstdint>

namespace partsim::fast {

// One spring's linearisation: u then α, so (u, α) is one 4-wide load.
struct SpringLinearisation {
  double u[3], alpha, beta;
  std::uint32_t a, b;
};

// out4 += the springs' C (p_a - p_b) at a, -= at b, spring after spring.
void scatterSpringsPadded(const SpringLinearisation* lin, std::size_t count, const double* p4,
                          double* out4);
// Testing: the plain C++ copy even where the CPU has AVX2 (process-wide).
void usePortableSpringProduct(bool on);

namespace detail {
void scatterSpringsPaddedPortable(const SpringLinearisation* lin, std::size_t count,
                                  const double* __restrict p, double* __restrict out);
// Defined only on x86-64 with GCC or Clang (PARTSIM_SPRING_AVX2).
void scatterSpringsPaddedAvx2(const SpringLinearisation* lin, std::size_t count,
                              const double* __restrict p, double* __restrict out);
}  // namespace detail

}  // namespace partsim::fast
