// step_matrix.cpp — the implicit step's matrix A = M - h ∂f/∂v - h² ∂f/∂x (Baraff & Witkin
// 1998, eq. 6) through each force's cached linearisation (sim/step_matrix_force.h): its
// product, its 3×3 diagonal blocks and its graph, with the contact filter S and the friction
// drag of resting particles. The matrix-free form (ParticleSystem::jacobianProducts) is the
// reference; this one saves each spring's geometry per conjugate-gradient iteration.
#include <Eigen/Core>
#include <algorithm>

#include "core/fast_paths.h"
#include "core/parallel.h"
#include "core/stopwatch.h"
#include "sim/block3.h"
#include "sim/particle_system.h"
#include "sim/unit_normal.h"

namespace partsim {

bool ParticleSystem::allStepMatrixForces() const {
  for (std::size_t k = 0; k < forces_.size(); ++k)
    if (forces_[k]->hasJacobians() && !stepMatrix_[k]) return false;
  return true;
}

bool ParticleSystem::prepareSystem(double h, double* stiffnessTimesVelocity) {
  if (!allStepMatrixForces()) return false;
  if (stiffnessTimesVelocity) parallel::fill(stiffnessTimesVelocity, x.size(), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {  // in jacobianProducts' order: same sums
    if (!forces_[k]->hasJacobians()) continue;
    Stopwatch sw;
    stepMatrix_[k]->prepareImplicit(*this, h, stiffnessTimesVelocity);
    forces_[k]->seconds += sw.seconds();
  }
  systemStep_ = h;
  return true;
}

bool ParticleSystem::forceEvalAndPrepare(double h, double* out, double* stiffnessTimesVelocity) {
  if (!fast::enabled() || !allStepMatrixForces()) {  // the reference: two passes
    forceEval(out);
    return prepareSystem(h, stiffnessTimesVelocity);
  }
  // forceEval and prepareSystem with each force's two parts in one call: f and kv each get
  // their terms in the forces' order, as from the two passes (the same sums).
  startForceEval();
  if (stiffnessTimesVelocity) parallel::fill(stiffnessTimesVelocity, x.size(), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    Force& force = *forces_[k];
    Stopwatch sw;
    if (!force.hasJacobians()) {
      force.apply(*this);
    } else if (stepMatrix_[k]->fusedImplicit()) {
      stepMatrix_[k]->applyAndPrepareImplicit(*this, h, stiffnessTimesVelocity);
    } else {
      force.apply(*this);
      stepMatrix_[k]->prepareImplicit(*this, h, stiffnessTimesVelocity);
    }
    force.seconds += sw.seconds();
    ++force.calls;
  }
  systemStep_ = h;
  finishForceEval(out);
  return true;
}

void ParticleSystem::systemProduct(const double* p, double* out) {
  const std::size_t n = count();
  // The padded form (step_matrix_force.h) for systems whose vectors stay in cache (up to
  // 2 kGrainSolverParticles particles; beyond, packing costs more memory traffic than the
  // 4-wide loads save), on this thread: out = M p + the padded forces' sum, then the rest.
  // (Measurements: docs/notes-sim.md#padded-product.)
  const auto matrixPart = [&](std::size_t k) {  // force k's part of A, or null: none
    return forces_[k]->hasJacobians() ? stepMatrix_[k] : nullptr;
  };
  bool padded = false;
  if (n <= 2 * parallel::kGrainSolverParticles)
    for (std::size_t k = 0; k < forces_.size(); ++k)
      padded = padded || (matrixPart(k) && matrixPart(k)->systemProductPadded());
  if (padded) {
    p4_.resize(4 * n);
    out4_.resize(4 * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) p4_[4 * i + c] = p[3 * i + c];
      p4_[4 * i + 3] = 0.0;
      for (int c = 0; c < 4; ++c) out4_[4 * i + c] = 0.0;
    }
    for (std::size_t k = 0; k < forces_.size(); ++k) {
      if (!matrixPart(k) || !matrixPart(k)->systemProductPadded()) continue;
      Stopwatch sw;
      matrixPart(k)->addSystemProductPadded(p4_.data(), out4_.data());
      forces_[k]->seconds += sw.seconds();
    }
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) out[3 * i + c] = mass[i] * p[3 * i + c] + out4_[4 * i + c];
  } else {
    parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        for (int c = 0; c < 3; ++c) out[3 * i + c] = mass[i] * p[3 * i + c];
    });
  }
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    if (!matrixPart(k) || (padded && matrixPart(k)->systemProductPadded())) continue;
    Stopwatch sw;
    matrixPart(k)->addSystemProduct(p, out);
    forces_[k]->seconds += sw.seconds();
  }
  addFrictionDrag(p, systemStep_, out);  // - h ∂f/∂v of the friction drag: h c P_t
}

namespace {

// A particle free only along a surface of unit normal n (filter): its block B becomes
// S B S + s n nᵀ, S = I - n nᵀ, s = nᵀ B n, whose inverse is (S B S)⁺ on the surface plus
// n nᵀ / s. After the filter the preconditioner applies (S B S)⁺, the exact inverse of the
// block of the filtered matrix S A S (Baraff & Witkin 1998, section 5.3).
void filterBlock(double* b, const double* nn) {
  const Eigen::Map<const Eigen::Vector3d> n(nn);
  Eigen::Matrix3d block = block3::unpacked(b);
  // B n, as the sum of B's columns in order: Eigen's own `block * n` associates the three
  // products of a row in another order (other bits).
  const Eigen::Vector3d w = block.col(0) * n(0) + block.col(1) * n(1) + block.col(2) * n(2);
  const double s = n.dot(w);
  // S B S + s n nᵀ = B - n wᵀ - w nᵀ + 2 s n nᵀ (B symmetric, |n| = 1).
  block += -n * w.transpose() - w * n.transpose() + 2.0 * s * n * n.transpose();
  block3::at(b) = block3::packed(block);
}

// The friction drag's h c P_t (applyContactForces) on the diagonal blocks of the particles
// in `list` (blocks: xx, yy, zz, xy, xz, yz).
void addFrictionBlocks(const std::vector<std::size_t>& list, const std::vector<double>& drag,
                       const std::vector<ParticleState::Contact>& contact,
                       const std::vector<ParticleState::MoreContacts>& moreContacts,
                       const std::vector<std::uint8_t>& pressed, double h, double* blocks) {
  for (std::size_t i : list) {
    double u[ParticleState::kMaxSurfaces][3];
    const ParticleState::MoreContacts* more = moreContacts.empty() ? nullptr : &moreContacts[i];
    const int m = contactBasis(contact[i], more, pressed[i], u);
    double diag[3] = {1.0, 1.0, 1.0};  // P_t = I - sum u uᵀ
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < 3; ++k) diag[k] -= u[j][k] * u[j][k];
    const double hc = h * drag[i];
    double* b = &blocks[6 * i];
    b[0] += hc * diag[0], b[1] += hc * diag[1], b[2] += hc * diag[2];
    for (int j = 0; j < m; ++j)
      b[3] -= hc * u[j][0] * u[j][1], b[4] -= hc * u[j][0] * u[j][2],
          b[5] -= hc * u[j][1] * u[j][2];
  }
}

}  // namespace

bool ParticleSystem::systemDiagonal(double* blocks) {
  const std::size_t n = count();
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &blocks[6 * i];
    b[0] = b[1] = b[2] = mass[i];
    b[3] = b[4] = b[5] = 0.0;
  }
  for (std::size_t k = 0; k < forces_.size(); ++k)
    if (forces_[k]->hasJacobians()) stepMatrix_[k]->addDiagonalBlocks(blocks);
  addFrictionBlocks(frictionList_, frictionDrag_, contact, moreContacts, pressed, systemStep_,
                    blocks);
  if (contactsEnabled)
    for (std::size_t i = 0; i < n; ++i) {
      if (!(resting[i] && pressed[i]) || invMass[i] == 0.0) continue;
      double q[kMaxSurfaces][3];
      const int m = contactBasis(contact[i], moreContactsOf(i), pressed[i], q);
      for (int j = 0; j < m; ++j) filterBlock(&blocks[6 * i], q[j]);  // S B S, q orthonormal
    }
  for (const Constraint& k : constraints_) filterBlock(&blocks[6 * k.i], k.n);
  return true;
}

bool ParticleSystem::systemGraph(std::vector<SystemEdge>& edges, double* node) {
  edges.clear();
  for (std::size_t i = 0; i < count(); ++i) {
    double* b = &node[6 * i];
    b[0] = b[1] = b[2] = mass[i];
    b[3] = b[4] = b[5] = 0.0;
  }
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    if (!forces_[k]->hasJacobians()) continue;
    StepMatrixForce& part = *stepMatrix_[k];
    if (part.addSystemEdges(edges)) continue;
    if (!part.blockDiagonalSystem()) return false;
    part.addDiagonalBlocks(node);
  }
  addFrictionBlocks(frictionList_, frictionDrag_, contact, moreContacts, pressed, systemStep_,
                    node);
  return true;
}

}  // namespace partsim
