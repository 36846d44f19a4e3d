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
#include <vector>

namespace partsim::fast {

// One spring's linearisation: u then α, so (u, α) is one 4-wide load.
struct SpringLinearisation {
  double u[3], alpha, beta;
  std::uint32_t a, b;
};

// An order of springs (ends a[k], b[k] < particles) for scatterSpringsPadded with the same bits
// as spring order: rank[k], spring k's place. Spring k's level is one more than the highest
// level of the earlier springs that share a particle with it; the springs go by level, ties in
// spring order. Every particle then meets its springs in spring order (levels grow along
// them), so each out_i gets the same additions in the same order, and the springs of one level
// share no particle, so consecutive additions into out do not wait on each other's stores.
std::vector<std::uint32_t> levelOrder(const std::vector<std::uint32_t>& a,
                                      const std::vector<std::uint32_t>& b, std::size_t particles);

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
