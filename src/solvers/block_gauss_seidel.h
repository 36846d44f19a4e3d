// block_gauss_seidel.h — block Gauss–Seidel sweeps on a matrix given as a graph, the smoother
// of the V-cycle preconditioner (multilevel_preconditioner.h):
//   A = blockdiag(node) + Σ_e (e_a − e_b)ᵀ ⊗ C_e (e_a − e_b)   (ImplicitSystem::systemGraph),
// so that A_ii = node_i + Σ_{e ∋ i} C_e and A_ij = −Σ_{e = (i,j)} C_e, C symmetric 3×3 blocks
// (xx yy zz xy xz yz). With D⁻¹ the inverses of the diagonal blocks (for a filtered particle
// the pseudo-inverse of its filtered block, 0 for a pinned one), one sweep updates every node
// in turn from its row,
//   z_i ← D_i⁻¹ (r_i + Σ_j C_ij z_j),
// in increasing node order (forward) or decreasing (backward). A forward sweep followed by a
// backward one is symmetric Gauss–Seidel (Saad, Iterative Methods for Sparse Linear Systems,
// 2003, sections 4.1 and 10.2). Sequential by nature: the same order, the same bits, on any
// thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "solvers/block_jacobi.h"

namespace partsim {

// The rows of A's graph: node i's neighbours j < i in [start[i], lowerEnd[i]), its neighbours
// j > i in [lowerEnd[i], start[i + 1]), each with the edge that joins them (self-loops dropped;
// parallel edges kept, one entry each).
struct BlockGraph {
  void build(std::size_t n, const std::vector<std::uint32_t>& ea,
             const std::vector<std::uint32_t>& eb);
  std::size_t nodes() const { return lowerEnd.size(); }
  std::vector<std::uint32_t> start, lowerEnd, nbr, edge;
};

// out += C v for one symmetric block c (xx yy zz xy xz yz).
inline void addBlockProduct(const double* c, const double* v, double* out) {
  out[0] += c[0] * v[0] + c[3] * v[1] + c[4] * v[2];
  out[1] += c[3] * v[0] + c[1] * v[1] + c[5] * v[2];
  out[2] += c[4] * v[0] + c[5] * v[1] + c[2] * v[2];
}

// A forward sweep from z = 0, which reads only each node's lower neighbours, and t = the
// residual r − A z after it at every node whose D⁻¹ is its block's exact inverse (at a filtered
// or pinned node t is not the residual; the V-cycle does not restrict those): t_i = Σ_{j>i} C_ij
// z_j, scattered while z_j is computed. blockOf(e): edge e's block (6 doubles).
template <class BlockOf>
void forwardSweepFromZero(const BlockGraph& g, const double* dinv, BlockOf blockOf, const double* r,
                          double* z, double* t) {
  const std::size_t n = g.nodes();
  for (std::size_t i = 0; i < 3 * n; ++i) t[i] = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double s[3] = {r[3 * i], r[3 * i + 1], r[3 * i + 2]};
    for (std::uint32_t k = g.start[i]; k < g.lowerEnd[i]; ++k)
      addBlockProduct(blockOf(g.edge[k]), &z[3 * std::size_t{g.nbr[k]}], s);
    applyBlock(&dinv[6 * i], s, &z[3 * i]);
    for (std::uint32_t k = g.start[i]; k < g.lowerEnd[i]; ++k)
      addBlockProduct(blockOf(g.edge[k]), &z[3 * i], &t[3 * std::size_t{g.nbr[k]}]);
  }
}

// A backward sweep from the current z (every neighbour read).
template <class BlockOf>
void backwardSweep(const BlockGraph& g, const double* dinv, BlockOf blockOf, const double* r,
                   double* z) {
  for (std::size_t i = g.nodes(); i-- > 0;) {
    double s[3] = {r[3 * i], r[3 * i + 1], r[3 * i + 2]};
    for (std::uint32_t k = g.start[i]; k < g.start[i + 1]; ++k)
      addBlockProduct(blockOf(g.edge[k]), &z[3 * std::size_t{g.nbr[k]}], s);
    applyBlock(&dinv[6 * i], s, &z[3 * i]);
  }
}

}  // namespace partsim
