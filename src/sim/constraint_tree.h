// constraint_tree.h — the direct, linear-time solve for the Lagrange multipliers of constraints
// whose graph is a forest (chains, trees; no loop of rods): Baraff, "Linear-Time Dynamics using
// Lagrange Multipliers" (SIGGRAPH 1996). Instead of J W Jᵀ λ = b it solves the larger but sparse
// system
//     [ M  Jᵀ ] [  ẍ ]   [ Q ]
//     [ J  0  ] [ −λ ] = [ c ],   c = −J̇ẋ − ks C − kd Ċ,
// whose graph has one node per constrained particle and one per rod, an edge where a rod acts on
// a particle. A particle's node also holds the rows of its pivots and wires (constraints on it
// alone): the block [m I, J_aᵀ; J_a, 0], invertible when those rows are independent. With every
// rod between two particle nodes no constraint is a leaf, so eliminating the nodes leaves first
// (block LDLᵀ) never meets a zero pivot block (unless a particle's own constraints leave it no
// motion along one of its rods), and for a forest it creates no fill-in: each node's
// block is updated once by each child, so factor and solve take time linear in the number of
// constraints.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

namespace partsim {

class ConstraintTree {
 public:
  // One constraint: its particles (b: rods only) and its rows [firstRow, firstRow + rows).
  struct Link {
    std::size_t a = 0, b = 0;
    bool rod = false;
    std::size_t firstRow = 0;
    int rows = 1;
  };
  // The tree of these constraints, or null when the rods close a loop or a particle holds more
  // than 3 rows of pivots and wires (then J W Jᵀ is solved by CG instead).
  static std::unique_ptr<ConstraintTree> build(const std::vector<Link>& links);

  // λ (one per row) from the masses, the applied forces Q (3 per particle), the rows' gradients
  // on particle a (3 per row; on b a rod's is minus that) and c (one per row).
  void solve(const double* mass, const double* q, const double* jac, const double* c,
             double* lambda);

 private:
  static constexpr int kMaxDim = 6;  // a particle and up to 3 rows of its own constraints
  using Block = std::array<double, kMaxDim * kMaxDim>;  // row-major
  struct Node {
    bool particle = false;
    std::size_t index = 0;             // particle index, or the rod's link index
    int dim = 3;                       // a particle: 3 + its pivots' and wires' rows; a rod: 1
    int parent = -1;                   // node index, -1 for a root
    std::vector<std::size_t> anchors;  // a particle's pivot and wire links, rows 3, 4, ...
  };
  // H_{i, parent(i)}: the block between node i and its parent (dim_i × dim_parent).
  void coupling(std::size_t i, const double* jac, double* out) const;

  std::vector<Link> links_;
  std::vector<Node> nodes_;
  std::vector<std::size_t> order_;  // breadth first from the roots: parents before children
  // Scratch of one solve: D⁻¹, L = D⁻¹ H_{i,parent} and the right-hand side / solution per node.
  std::vector<Block> diag_, inv_, link_;
  std::vector<std::array<double, kMaxDim>> x_;
};

}  // namespace partsim
