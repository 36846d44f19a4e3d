// spring_step_terms.h — fast layer: what an implicit step needs of each damped spring at the
// start-of-step state, in one pass over the springs instead of two (Force::apply, then
// StepMatrixForce::prepareImplicit). Per spring, l = x_a - x_b, l̇ = v_a - v_b, u = l/|l|,
// t = max(0, 1 - r/|l|) (sim/forces/spring.h):
//   f_a  = -[ks (|l| - r) + kd (l̇·l)/|l|] l/|l|                 (the force, spring.h)
//   α    = h² ks (1 - t) + h kd,  β = h² ks t                     (its part of A)
//   df_a = -ks [(u·l̇) u + t P l̇] - kd (u·0) u,  P = I - u uᵀ      (its part of (∂f/∂x)·v)
// each with the operations, in the order, of the reference functions in
// sim/forces/spring.cpp (springForce, prepareImplicit, springSymmetricTerm), so the same bits;
// a spring with |l| < 1e-12 gets acts = 0 and a zero linearisation, as there. Nothing is
// summed here: the caller adds f_a and df_a into the particles in spring order.
// Two copies: plain C++ (spring_step_terms.cpp) and AVX2 intrinsics (spring_step_terms_avx2.cpp:
// four springs at a time, one per lane, the same operations lane by lane; IEEE division and
// square root round exactly, so the lanes give the scalar bits). No fused multiply-add in
// either (-ffp-contract=off; the "avx2" target does not enable FMA).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sim/fast/spring_padded_product.h"

namespace partsim {
struct SpringDef;
}

namespace partsim::fast {

// Where spring k's terms go: f_a at fa4[4k..4k+2], df_a at df4[4k..4k+2] (df4 null: not
// computed), acts[k], its linearisation at lin[slot[k]] (a, b included). Element 4k+3 of fa4
// and df4 is scratch.
struct SpringStepTerms {
  double* fa4;
  double* df4;
  std::uint8_t* acts;
  SpringLinearisation* lin;
  const std::uint32_t* slot;
};

// The terms of springs [begin, end) at positions x and velocities v (3 per particle), for a
// step of h.
void springStepTerms(const SpringDef* springs, std::size_t begin, std::size_t end, const double* x,
                     const double* v, double h, const SpringStepTerms& out);
// Testing: the plain C++ copy even where the CPU has AVX2 (process-wide).
void usePortableSpringStepTerms(bool on);

namespace detail {
void springStepTermsPortable(const SpringDef* springs, std::size_t begin, std::size_t end,
                             const double* x, const double* v, double h,
                             const SpringStepTerms& out);
// Defined only on x86-64 with GCC or Clang.
void springStepTermsAvx2(const SpringDef* springs, std::size_t begin, std::size_t end,
                         const double* x, const double* v, double h, const SpringStepTerms& out);
}  // namespace detail

}  // namespace partsim::fast
