// spring.h — damped springs between particle pairs (binary force), the lecture's
//   f_a = -[ks(|l| - r) + kd (l̇·l)/|l|] l/|l|,  f_b = -f_a,  l = x_a - x_b.
// One object holds all springs of a kind, so dispatch is per kind, not per spring.
// Jacobians (u = l/|l|, P = I - u uᵀ, ∂f_a/∂x_a = K, ∂f_a/∂v_a = D = -kd u uᵀ):
//   Exact:     K = -ks[u uᵀ + (1 - r/|l|) P] - kd[u (P l̇)ᵀ + (l̇·u) P]/|l|
//   Symmetric: K = -ks[u uᵀ + max(0, 1 - r/|l|) P]; the damping's position derivative is
//              dropped (the common simplification of Baraff & Witkin 1998: it is not
//              symmetric) and a compressed spring's transverse term is clamped at 0, so
//              K and D are negative semi-definite and bounded by ks, kd even as |l| -> 0.
// A spring with |l| < 1e-12 exerts no force (below) and has zero Jacobian.
// In parallel (core/parallel.h), each spring's f_a is computed once into a buffer and every
// particle then gathers its springs' contributions in spring order — exactly the additions,
// in exactly the order, of the one-thread scatter loop, so the bits do not change. The step
// matrix's product (addSystemProduct) runs over fixed blocks of particles instead: each block's
// springs in parallel, then the springs between blocks, the same order on any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/fast/spring_padded_product.h"
#include "sim/force.h"
#include "sim/step_matrix_force.h"

namespace partsim {

struct SpringDef {
  std::size_t a = 0, b = 0;
  double ks = 0.0, kd = 0.0, rest = 0.0;
};

class DampedSprings final : public Force, public StepMatrixForce {
 public:
  // `label` names the kind in the run summary ("cloth structural springs" -> "cloth
  // structural springs x4032"); the default is "springs".
  explicit DampedSprings(std::vector<SpringDef> springs, std::string label = "springs")
      : springs_(std::move(springs)), label_(std::move(label)) {}
  std::string name() const override;
  void apply(ParticleSystem& ps) override;
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override;  // sum ks/2 (|l|-r)²
  // The damping is the non-conservative part: its power f_a·v_a + f_b·v_b = f_a·l̇ is
  // -kd (l̇·u)² per spring (u = l/|l|), never positive.
  bool conservative() const override;  // every kd = 0
  double nonConservativePower(const ParticleSystem& ps) const override;
  // The stiffest spring on particle i and its ks·h²/m (explicit methods need it ≪ 1).
  std::string involvement(const ParticleSystem& ps, std::size_t i, double h) const override;
  bool hasJacobians() const override { return true; }
  void addJacobianProducts(const ParticleSystem& ps, const double* dx, const double* dv,
                           double* out, JacobianForm form) const override;
  const std::vector<SpringDef>& springs() const { return springs_; }
  // Per spring, its part of A is the 3×3 block C = α u uᵀ + β I on the diagonal at a and b
  // and -C off it, with α = h² ks (1 - t) + h kd, β = h² ks t, t = max(0, 1 - r/|l|).
  void prepareImplicit(const ParticleSystem& ps, double h, double* kv) override;
  // apply and prepareImplicit in one pass over the springs (sim/fast/spring_step_terms.h).
  bool fusedImplicit() const override { return true; }
  void applyAndPrepareImplicit(ParticleSystem& ps, double h, double* kv) override;
  void addSystemProduct(const double* p, double* out) const override;
  bool systemProductPadded() const override { return true; }
  void addSystemProductPadded(const double* p4, double* out4) const override;
  // Testing: the padded product's plain C++ copy even where the CPU has AVX2 (process-wide;
  // the two give the same bits, which tests check).
  static void usePortableProduct(bool on);
  void addDiagonalBlocks(double* blocks) const override;
  bool addSystemEdges(std::vector<SystemEdge>& edges) const override;  // one per spring

 private:
  // The parallel path: per-spring results (3 per spring, and whether the spring acts), then
  // a gather over the particles through their incident springs.
  // terms: spring j's 3 values at terms[stride j].
  void gather(const double* terms, std::size_t stride, double* out) const;
  void buildIncidence() const;
  // The system product's order: lin_[slot_[k]] is spring k's linearisation, grouped by the
  // block of particles that holds both its ends, lin_[blockStart_[b] .. blockStart_[b+1]), and
  // the springs between blocks after them (from blockStart_.back()). Built on first use.
  void buildProductOrder() const;

  using Linearised = fast::SpringLinearisation;  // u, α, β and the ends (one array read)
  std::vector<SpringDef> springs_;
  std::vector<Linearised> lin_;
  std::string label_;
  // Incidence (built on first parallel use): particle i's springs are incEntry_[incStart_[i]
  // .. incStart_[i+1]), in spring order, each 2 s + (1 if i is the spring's b end).
  mutable std::vector<std::uint32_t> incStart_, incEntry_;
  mutable std::vector<double> perSpring_;
  // applyAndPrepareImplicit's per-spring f_a and (∂f/∂x)·v terms, 4 per spring.
  std::vector<double> forceTerms_, stiffnessTerms_;
  mutable std::vector<std::uint8_t> acts_;
  mutable std::vector<std::uint32_t> slot_;
  mutable std::vector<std::size_t> blockStart_;
};

}  // namespace partsim
