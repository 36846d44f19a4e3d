#include "sim/constraint_tree.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>

namespace partsim {

namespace {

// The inverse of the n × n block a (n <= kMaxDim; row-major), by Gauss–Jordan with partial
// pivoting (the blocks are symmetric but indefinite: a particle's holds its constraint rows).
template <std::size_t N>
std::array<double, N * N> inverse(const std::array<double, N * N>& a, int n) {
  double m[N][2 * N] = {};
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      m[r][c] = a[static_cast<std::size_t>(r * n + c)];
      m[r][n + c] = r == c ? 1.0 : 0.0;
    }
  for (int c = 0; c < n; ++c) {
    int best = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(m[r][c]) > std::abs(m[best][c])) best = r;
    std::swap(m[c], m[best]);
    const double pivot = m[c][c];
    for (int k = 0; k < 2 * n; ++k) m[c][k] /= pivot;
    for (int r = 0; r < n; ++r) {
      if (r == c) continue;
      const double s = m[r][c];
      for (int k = 0; k < 2 * n; ++k) m[r][k] -= s * m[c][k];
    }
  }
  std::array<double, N * N> out{};
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) out[static_cast<std::size_t>(r * n + c)] = m[r][n + c];
  return out;
}

std::size_t at(int r, int c, int cols) { return static_cast<std::size_t>(r * cols + c); }

// Union–find over the particles, for the loop test.
std::size_t root(std::vector<std::size_t>& up, std::size_t i) {
  while (up[i] != i) i = up[i] = up[up[i]];
  return i;
}

}  // namespace

std::unique_ptr<ConstraintTree> ConstraintTree::build(const std::vector<Link>& links) {
  auto tree = std::unique_ptr<ConstraintTree>(new ConstraintTree());
  tree->links_ = links;
  std::vector<Node>& nodes = tree->nodes_;
  std::map<std::size_t, std::size_t> particleNode;  // particle index -> node
  const auto nodeOf = [&](std::size_t p) {
    const auto [it, added] = particleNode.emplace(p, nodes.size());
    if (added) nodes.push_back({true, p, 3, -1, {}});
    return it->second;
  };
  std::vector<std::pair<std::size_t, std::size_t>> edges;  // rod node, particle node
  for (std::size_t l = 0; l < links.size(); ++l) {
    const std::size_t a = nodeOf(links[l].a);
    if (!links[l].rod) {  // a pivot or wire: rows of its particle's node
      nodes[a].anchors.push_back(l);
      nodes[a].dim += links[l].rows;
      if (nodes[a].dim > kMaxDim) return nullptr;
      continue;
    }
    const std::size_t b = nodeOf(links[l].b);
    const std::size_t self = nodes.size();
    nodes.push_back({false, l, 1, -1, {}});
    edges.emplace_back(self, a);
    edges.emplace_back(self, b);
  }
  // A loop of rods (particles joined twice) makes the graph cyclic: no tree.
  std::vector<std::size_t> up(nodes.size());
  std::iota(up.begin(), up.end(), std::size_t{0});
  for (const Link& l : links) {
    if (!l.rod) continue;
    const std::size_t ra = root(up, particleNode[l.a]), rb = root(up, particleNode[l.b]);
    if (ra == rb) return nullptr;
    up[ra] = rb;
  }
  std::vector<std::vector<std::size_t>> adjacent(nodes.size());
  for (const auto& [u, v] : edges) {
    adjacent[u].push_back(v);
    adjacent[v].push_back(u);
  }
  // Breadth first from a particle of each component: parents before children, and every rod
  // between its parent particle and its child particle.
  std::vector<std::uint8_t> seen(nodes.size(), 0);
  for (std::size_t start = 0; start < nodes.size(); ++start) {
    if (seen[start] || !nodes[start].particle) continue;
    seen[start] = 1;
    std::size_t head = tree->order_.size();
    tree->order_.push_back(start);
    while (head < tree->order_.size()) {
      const std::size_t u = tree->order_[head++];
      for (std::size_t v : adjacent[u]) {
        if (seen[v]) continue;
        seen[v] = 1;
        nodes[v].parent = static_cast<int>(u);
        tree->order_.push_back(v);
      }
    }
  }
  tree->diag_.resize(nodes.size());
  tree->inv_.resize(nodes.size());
  tree->link_.resize(nodes.size());
  tree->x_.resize(nodes.size());
  return tree;
}

void ConstraintTree::coupling(std::size_t i, const double* jac, double* out) const {
  // The rod's row gradient on the particle (minus on its b), in the particle's first 3 entries
  // (its anchor rows do not couple to the rod).
  const Node& n = nodes_[i];
  const Node& p = nodes_[static_cast<std::size_t>(n.parent)];
  const Node& rod = n.particle ? p : n;
  const Node& q = n.particle ? n : p;
  const Link& l = links_[rod.index];
  const double sign = q.index == l.b ? -1.0 : 1.0;
  for (int k = 0; k < q.dim; ++k) out[k] = 0.0;  // a column (particle node) or a row (rod)
  for (int d = 0; d < 3; ++d) out[d] = sign * jac[3 * l.firstRow + static_cast<std::size_t>(d)];
}

void ConstraintTree::solve(const double* mass, const double* q, const double* jac, const double* c,
                           double* lambda) {
  // The diagonal blocks: a rod's 0; a particle's m I bordered by its anchors' rows J_a.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    diag_[i].fill(0.0);
    if (!n.particle) continue;
    for (int d = 0; d < 3; ++d) diag_[i][at(d, d, n.dim)] = mass[n.index];
    int row = 3;
    for (std::size_t l : n.anchors)
      for (int k = 0; k < links_[l].rows; ++k, ++row)
        for (int d = 0; d < 3; ++d) {
          const double g = jac[3 * (links_[l].firstRow + static_cast<std::size_t>(k)) +
                               static_cast<std::size_t>(d)];
          diag_[i][at(row, d, n.dim)] = diag_[i][at(d, row, n.dim)] = g;
        }
  }
  // Factor, leaves first: D_i⁻¹, L_i = D_i⁻¹ H_{i,p}, and D_p −= H_{i,p}ᵀ L_i.
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    const std::size_t i = *it;
    const Node& n = nodes_[i];
    inv_[i] = inverse<kMaxDim>(diag_[i], n.dim);
    if (n.parent < 0) continue;
    const auto p = static_cast<std::size_t>(n.parent);
    const int dp = nodes_[p].dim;
    double h[kMaxDim] = {};
    coupling(i, jac, h);
    link_[i].fill(0.0);
    for (int r = 0; r < n.dim; ++r)
      for (int col = 0; col < dp; ++col)
        for (int k = 0; k < n.dim; ++k)
          link_[i][at(r, col, dp)] += inv_[i][at(r, k, n.dim)] * h[at(k, col, dp)];
    for (int r = 0; r < dp; ++r)
      for (int col = 0; col < dp; ++col)
        for (int k = 0; k < n.dim; ++k)
          diag_[p][at(r, col, dp)] -= h[at(k, r, dp)] * link_[i][at(k, col, dp)];
  }
  // The right-hand side: a particle's Q and its anchors' c, a rod's c.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    auto& x = x_[i];
    if (!n.particle) {
      x[0] = c[links_[n.index].firstRow];
      continue;
    }
    for (std::size_t d = 0; d < 3; ++d) x[d] = q[3 * n.index + d];
    std::size_t row = 3;
    for (std::size_t l : n.anchors)
      for (int k = 0; k < links_[l].rows; ++k)
        x[row++] = c[links_[l].firstRow + static_cast<std::size_t>(k)];
  }
  // Forward (leaves first), the diagonal, backward (roots first).
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    const Node& n = nodes_[*it];
    if (n.parent < 0) continue;
    const auto p = static_cast<std::size_t>(n.parent);
    const int dp = nodes_[p].dim;
    for (int col = 0; col < dp; ++col)
      for (int k = 0; k < n.dim; ++k)
        x_[p][static_cast<std::size_t>(col)] -=
            link_[*it][at(k, col, dp)] * x_[*it][static_cast<std::size_t>(k)];
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const int dim = nodes_[i].dim;
    std::array<double, kMaxDim> y{};
    for (int r = 0; r < dim; ++r)
      for (int k = 0; k < dim; ++k)
        y[static_cast<std::size_t>(r)] +=
            inv_[i][at(r, k, dim)] * x_[i][static_cast<std::size_t>(k)];
    x_[i] = y;
  }
  for (std::size_t i : order_) {
    const Node& n = nodes_[i];
    if (n.parent < 0) continue;
    const auto p = static_cast<std::size_t>(n.parent);
    const int dp = nodes_[p].dim;
    for (int r = 0; r < n.dim; ++r)
      for (int col = 0; col < dp; ++col)
        x_[i][static_cast<std::size_t>(r)] -=
            link_[i][at(r, col, dp)] * x_[p][static_cast<std::size_t>(col)];
  }
  // λ = −(the solution's constraint part): a rod's, and each particle's anchor rows.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    if (!n.particle) {
      lambda[links_[n.index].firstRow] = -x_[i][0];
      continue;
    }
    std::size_t row = 3;
    for (std::size_t l : n.anchors)
      for (int k = 0; k < links_[l].rows; ++k)
        lambda[links_[l].firstRow + static_cast<std::size_t>(k)] = -x_[i][row++];
  }
}

}  // namespace partsim
