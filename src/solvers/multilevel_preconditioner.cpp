// multilevel_preconditioner.cpp — multilevel_preconditioner.h: aggregation, Galerkin levels,
// the coarsest level's Cholesky factor, and the correction applied per CG iteration.
#include "solvers/multilevel_preconditioner.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/parallel.h"
#include "solvers/block_jacobi.h"
#include "solvers/cg_reductions.h"
#include "solvers/fast/block_apply.h"
#include "solvers/fast/block_sweep.h"

namespace partsim {
namespace {

constexpr std::size_t kCoarsest = 40;  // nodes: solved exactly (dense Cholesky)

void addBlock(double* to, const double* c) {
  for (int e = 0; e < 6; ++e) to[e] += c[e];
}

// Items [0, count) grouped by key(i) < groups (key < 0: in no group), each group in item order:
// group g's items are out.item[out.start[g] .. out.start[g + 1]).
template <typename Key>
void groupBy(std::size_t groups, std::size_t count, Key key, GroupLists& out) {
  out.start.assign(groups + 1, 0);
  for (std::size_t i = 0; i < count; ++i)
    if (const std::int64_t g = key(i); g >= 0) ++out.start[static_cast<std::size_t>(g) + 1];
  for (std::size_t g = 0; g < groups; ++g) out.start[g + 1] += out.start[g];
  out.item.resize(out.start[groups]);
  std::vector<std::uint32_t> next(out.start.begin(), out.start.end() - 1);
  for (std::size_t i = 0; i < count; ++i)
    if (const std::int64_t g = key(i); g >= 0)
      out.item[next[static_cast<std::size_t>(g)]++] = static_cast<std::uint32_t>(i);
}

// to = first + the blocks block(k) of group g's items k (item order), summed in registers.
template <typename Block>
void sumGroup(const GroupLists& lists, std::size_t g, const double* first, Block block,
              double* to) {
  double sum[6];
  for (int e = 0; e < 6; ++e) sum[e] = first[e];
  for (std::uint32_t k = lists.start[g]; k < lists.start[g + 1]; ++k) {
    const double* c = block(lists.item[k]);
    for (int e = 0; e < 6; ++e) sum[e] += c[e];
  }
  for (int e = 0; e < 6; ++e) to[e] = sum[e];
}

// Aggregates of a graph's nodes (excluded ones get -1): a node none of whose neighbours is
// taken seeds an aggregate of itself and its neighbours; the rest join a neighbour's
// aggregate (or make their own). Node order decides: the same graph, the same aggregates.
std::vector<std::int32_t> aggregate(std::size_t n, const std::vector<std::uint32_t>& ea,
                                    const std::vector<std::uint32_t>& eb,
                                    const std::vector<std::uint8_t>& excluded, std::size_t& count) {
  std::vector<std::uint32_t> start(n + 1, 0), adj;  // the adjacency lists, compressed
  for (std::size_t e = 0; e < ea.size(); ++e)
    if (ea[e] != eb[e]) ++start[ea[e] + 1], ++start[eb[e] + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  adj.resize(start[n]);
  std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
  for (std::size_t e = 0; e < ea.size(); ++e)
    if (ea[e] != eb[e]) adj[next[ea[e]]++] = eb[e], adj[next[eb[e]]++] = ea[e];
  std::vector<std::int32_t> agg(n, -1);
  std::int32_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (excluded[i] || agg[i] >= 0) continue;
    bool free = true;
    for (std::uint32_t j = start[i]; j < start[i + 1] && free; ++j)
      free = excluded[adj[j]] || agg[adj[j]] < 0;
    if (!free) continue;
    agg[i] = k;
    for (std::uint32_t j = start[i]; j < start[i + 1]; ++j)
      if (!excluded[adj[j]]) agg[adj[j]] = k;
    ++k;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (excluded[i] || agg[i] >= 0) continue;
    for (std::uint32_t j = start[i]; j < start[i + 1] && agg[i] < 0; ++j) agg[i] = agg[adj[j]];
    if (agg[i] < 0) agg[i] = k++;
  }
  count = static_cast<std::size_t>(k);
  return agg;
}

}  // namespace

std::vector<std::size_t> MultilevelPreconditioner::levelSizes() const {
  std::vector<std::size_t> s;
  for (const Level& l : levels_) s.push_back(l.n);
  return s;
}

std::vector<double> MultilevelPreconditioner::firstRestriction(const double* r) const {
  restrictTo(levels_.front(), r);
  return levels_.front().r;
}

bool MultilevelPreconditioner::prepare(ImplicitSystem& sys) {
  const std::size_t n = sys.particleCount();
  node_.resize(6 * n);
  if (!sys.systemGraph(edges_, node_.data())) return false;
  const std::vector<std::uint8_t> excluded = excludedParticles(sys);
  if (!sameGraph(excluded) && !buildHierarchy(n, excluded)) return false;
  sumGalerkinLevels();
  if (cycle_ != Cycle::Additive) fineInverseBlocks();
  return factorCoarsest();
}

std::vector<std::uint8_t> MultilevelPreconditioner::excludedParticles(const ImplicitSystem& sys) {
  const std::size_t n = sys.particleCount();
  std::vector<std::uint8_t> excluded(n);
  const double* invMass = sys.inverseMasses();
  for (std::size_t i = 0; i < n; ++i) excluded[i] = invMass[i] == 0.0;
  if (cycle_ == Cycle::Additive) return excluded;
  // The filter is block-diagonal: its block S_i has the filtered e_x, e_y, e_z at i as columns.
  for (std::size_t c = 0; c < 3; ++c) {
    probe_[c].assign(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) probe_[c][3 * i + c] = 1.0;
    sys.filter(probe_[c].data());
  }
  filter_.resize(9 * n);
  filtered_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    bool identity = true;
    for (std::size_t row = 0; row < 3; ++row)
      for (std::size_t c = 0; c < 3; ++c) {
        const double s = probe_[c][3 * i + row];
        filter_[9 * i + 3 * row + c] = s;
        identity = identity && s == (row == c ? 1.0 : 0.0);
      }
    filtered_[i] = !identity;
  }
  return cycle_ == Cycle::VCycle ? filtered_ : excluded;
}

void MultilevelPreconditioner::fineInverseBlocks() {
  // fineInv_ holds A_ii = node_i + the blocks of its edges (sumGalerkinLevels); a filtered
  // particle's D_i⁻¹ = (S A_ii S)⁺, as S (S A_ii S + I − S)⁻¹ S (S a projector: the added I − S
  // only fills its null space).
  const std::size_t n = filtered_.size();
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &fineInv_[6 * i];
    if (!filtered_[i]) {
      invertBlocks(b, 1);
      continue;
    }
    const Eigen::Matrix3d S =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&filter_[9 * i]);
    Eigen::Matrix3d B;
    B << b[0], b[3], b[4], b[3], b[1], b[5], b[4], b[5], b[2];
    const Eigen::Matrix3d F = S * B * S + (Eigen::Matrix3d::Identity() - S);
    Eigen::Matrix3d G = S * F.inverse() * S;
    G = 0.5 * (G + G.transpose());
    b[0] = G(0, 0), b[1] = G(1, 1), b[2] = G(2, 2), b[3] = G(0, 1), b[4] = G(0, 2), b[5] = G(1, 2);
  }
}

bool MultilevelPreconditioner::sameGraph(const std::vector<std::uint8_t>& excluded) const {
  bool same = levels_.size() > 0 && topoA_.size() == edges_.size() && topoExcluded_ == excluded;
  for (std::size_t e = 0; same && e < edges_.size(); ++e)
    same = topoA_[e] == edges_[e].a && topoB_[e] == edges_[e].b;
  return same;
}

bool MultilevelPreconditioner::buildHierarchy(std::size_t n,
                                              const std::vector<std::uint8_t>& excluded) {
  // Aggregates until at most kCoarsest nodes remain (or aggregation stops coarsening), each
  // level's edges merged by the pair of aggregates they join, and where each finer edge goes.
  levels_.clear();
  topoExcluded_ = excluded;
  topoA_.resize(edges_.size());
  topoB_.resize(edges_.size());
  for (std::size_t e = 0; e < edges_.size(); ++e) topoA_[e] = edges_[e].a, topoB_[e] = edges_[e].b;
  std::vector<std::uint32_t> ea = topoA_, eb = topoB_;
  std::vector<std::uint8_t> skip = excluded;
  std::size_t cur = n;
  while (cur > kCoarsest) {
    Level L;
    L.agg = aggregate(cur, ea, eb, skip, L.n);
    if (L.n == 0 || 10 * L.n > 7 * cur) break;  // not coarsening
    std::unordered_map<std::uint64_t, std::int32_t> merged;
    L.edgeTarget.resize(ea.size());
    for (std::size_t e = 0; e < ea.size(); ++e) {
      const std::int32_t A = L.agg[ea[e]], B = L.agg[eb[e]];
      if (A == B) {
        L.edgeTarget[e] = -1;
      } else if (A < 0 || B < 0) {
        L.edgeTarget[e] = -2 - (A < 0 ? B : A);
      } else {
        const auto lo = static_cast<std::uint32_t>(std::min(A, B));
        const auto hi = static_cast<std::uint32_t>(std::max(A, B));
        const auto [it, added] = merged.try_emplace((std::uint64_t{lo} << 32) | hi,
                                                    static_cast<std::int32_t>(L.ea.size()));
        if (added) L.ea.push_back(lo), L.eb.push_back(hi);
        L.edgeTarget[e] = it->second;
      }
    }
    // What sumGalerkinLevels sums, per coarse node and edge, in the order of the finer level.
    groupBy(
        L.n, L.agg.size(), [&](std::size_t i) { return std::int64_t{L.agg[i]}; }, L.members);
    groupBy(
        L.n, ea.size(),
        [&](std::size_t e) {
          const std::int32_t t = L.edgeTarget[e];
          return t < -1 ? std::int64_t{-2 - t} : std::int64_t{-1};
        },
        L.pinnedEdges);
    groupBy(
        L.ea.size(), ea.size(), [&](std::size_t e) { return std::int64_t{L.edgeTarget[e]}; },
        L.sources);
    L.r.assign(3 * L.n, 0.0);
    L.z.assign(3 * L.n, 0.0);
    if (cycle_ != Cycle::Additive) {
      L.rows.build(L.n, L.ea, L.eb);
      L.t.assign(3 * L.n, 0.0);
    }
    cur = L.n;
    ea = L.ea;
    eb = L.eb;
    skip.assign(cur, 0);
    levels_.push_back(std::move(L));
  }
  // Each particle's edges (both ends; none from a node to itself), in edge order.
  std::vector<std::uint32_t> ends(2 * topoA_.size());
  for (std::size_t e = 0; e < topoA_.size(); ++e)
    ends[2 * e] = topoA_[e], ends[2 * e + 1] = topoB_[e];
  groupBy(
      n, ends.size(),
      [&](std::size_t k) {
        return topoA_[k / 2] == topoB_[k / 2] ? std::int64_t{-1} : std::int64_t{ends[k]};
      },
      fineEdges_);
  for (std::uint32_t& k : fineEdges_.item) k /= 2;
  if (cycle_ == Cycle::VCycle) {
    fineRows_.build(n, topoA_, topoB_);
    fineT_.assign(3 * n, 0.0);
  }
  return !levels_.empty();
}

void MultilevelPreconditioner::sumGalerkinLevels() {
  // Pᵀ A P for piecewise-constant P: a node's block sums its members' blocks, an edge inside an
  // aggregate drops out, the edges between two aggregates become one edge between them (their
  // blocks summed), one to an excluded (pinned) node only adds to the other's block. Each block
  // gathers its terms (the lists of buildHierarchy) from 0 in the finer level's order: the
  // members' blocks, then the edges to pinned nodes.
  static constexpr double kZero[6] = {0, 0, 0, 0, 0, 0};
  const auto particleEdge = [&](std::uint32_t e) { return edges_[e].c; };
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& L = levels_[l];
    const double* fineNode = l == 0 ? node_.data() : levels_[l - 1].node.data();
    const double* coarserEdges = l == 0 ? nullptr : levels_[l - 1].edge.data();
    const auto levelEdge = [&](std::uint32_t e) { return &coarserEdges[6 * std::size_t{e}]; };
    const auto node = [&](std::uint32_t i) { return &fineNode[6 * std::size_t{i}]; };
    L.node.resize(6 * L.n);
    L.edge.resize(6 * L.ea.size());
    for (std::size_t A = 0; A < L.n; ++A) {
      double* to = &L.node[6 * A];
      sumGroup(L.members, A, kZero, node, to);
      if (l == 0)
        sumGroup(L.pinnedEdges, A, to, particleEdge, to);
      else
        sumGroup(L.pinnedEdges, A, to, levelEdge, to);
    }
    for (std::size_t t = 0; t < L.ea.size(); ++t) {
      if (l == 0)
        sumGroup(L.sources, t, kZero, particleEdge, &L.edge[6 * t]);
      else
        sumGroup(L.sources, t, kZero, levelEdge, &L.edge[6 * t]);
    }
    // The diagonal blocks: the node block plus each incident edge's.
    L.inv = L.node;
    for (std::size_t j = 0; j < L.ea.size(); ++j) {
      addBlock(&L.inv[6 * L.ea[j]], &L.edge[6 * j]);
      addBlock(&L.inv[6 * L.eb[j]], &L.edge[6 * j]);
    }
    invertBlocks(L.inv.data(), L.n);
  }
  // Hybrid and VCycle: the particles' diagonal blocks A_ii = node_i + the blocks of its edges, in
  // edge order (for fineInverseBlocks).
  if (cycle_ == Cycle::Additive) return;
  fineInv_.resize(node_.size());
  for (std::size_t i = 0; i < node_.size() / 6; ++i)
    sumGroup(fineEdges_, i, &node_[6 * i], particleEdge, &fineInv_[6 * i]);
}

bool MultilevelPreconditioner::factorCoarsest() {
  // The coarsest level's matrix, dense, and its Cholesky factor (lower, row-major).
  const Level& last = levels_.back();
  const std::size_t m = 3 * last.n;
  coarseFactor_.assign(m * m, 0.0);
  static constexpr int kEntry[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};  // (r, c) -> xx..yz
  const auto add = [&](std::size_t i, std::size_t j, const double* c, double sign) {
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t k = 0; k < 3; ++k)
        coarseFactor_[(3 * i + r) * m + 3 * j + k] += sign * c[kEntry[r][k]];
  };
  for (std::size_t i = 0; i < last.n; ++i) add(i, i, &last.node[6 * i], 1.0);
  for (std::size_t j = 0; j < last.ea.size(); ++j) {
    const double* c = &last.edge[6 * j];
    add(last.ea[j], last.ea[j], c, 1.0);
    add(last.eb[j], last.eb[j], c, 1.0);
    add(last.ea[j], last.eb[j], c, -1.0);
    add(last.eb[j], last.ea[j], c, -1.0);
  }
  // Cholesky by rows (Cholesky–Banachiewicz): every sum is over two contiguous row prefixes.
  double* a = coarseFactor_.data();
  for (std::size_t i = 0; i < m; ++i) {
    double* ai = &a[i * m];
    for (std::size_t j = 0; j < i; ++j) ai[j] = (ai[j] - cg::dot(ai, &a[j * m], j)) / a[j * m + j];
    const double d = ai[i] - cg::dot(ai, ai, i);
    if (!(d > 0.0)) return false;  // not positive definite (NaN forces): block Jacobi only
    ai[i] = std::sqrt(d);
  }
  // Its transpose too, so that the back substitution also sums along rows.
  coarseFactorT_.assign(m * m, 0.0);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j <= i; ++j) coarseFactorT_[j * m + i] = a[i * m + j];
  return true;
}

void MultilevelPreconditioner::restrictTo(const Level& C, const double* fine) {
  // C.r = Pᵀ fine: each aggregate sums its members' values from 0, in increasing member order
  // (gathered per aggregate, so the sums wait on no store).
  for (std::size_t a = 0; a < C.n; ++a) {
    double s[3] = {0.0, 0.0, 0.0};
    for (std::uint32_t k = C.members.start[a]; k < C.members.start[a + 1]; ++k)
      for (int c = 0; c < 3; ++c) s[c] += fine[3 * std::size_t{C.members.item[k]} + c];
    for (int c = 0; c < 3; ++c) C.r[3 * a + c] = s[c];
  }
}

void MultilevelPreconditioner::prolongFrom(const Level& C, double* fine) {
  // fine += P C.z: each member gets its aggregate's value.
  for (std::size_t i = 0; i < C.agg.size(); ++i)
    if (C.agg[i] >= 0)
      for (int c = 0; c < 3; ++c)
        fine[3 * i + c] += C.z[3 * static_cast<std::size_t>(C.agg[i]) + c];
}

void MultilevelPreconditioner::restrictToLevels(const double* r) const {
  // r(k+1) = P(k+1)ᵀ r(k).
  const double* fine = r;
  for (const Level& L : levels_) {
    restrictTo(L, fine);
    fine = L.r.data();
  }
}

void MultilevelPreconditioner::solveCoarsest() const {
  // L Lᵀ z = r: forward and back substitution.
  const Level& last = levels_.back();
  const std::size_t m = 3 * last.n;
  const double* f = coarseFactor_.data();
  const double* ft = coarseFactorT_.data();
  double* zc = last.z.data();
  for (std::size_t i = 0; i < m; ++i)
    zc[i] = (last.r[i] - cg::dot(&f[i * m], zc, i)) / f[i * m + i];
  for (std::size_t i = m; i-- > 0;)
    zc[i] = (zc[i] - cg::dot(&ft[i * m + i + 1], &zc[i + 1], m - i - 1)) / ft[i * m + i];
}

void MultilevelPreconditioner::prolongAndSmooth() const {
  // Each finer level's z = D⁻¹ r (its block Jacobi) plus the coarser level's z prolonged.
  for (std::size_t l = levels_.size() - 1; l-- > 0;) {
    const Level& L = levels_[l];
    for (std::size_t i = 0; i < L.n; ++i) applyBlock(&L.inv[6 * i], &L.r[3 * i], &L.z[3 * i]);
    prolongFrom(levels_[l + 1], L.z.data());
  }
}

void MultilevelPreconditioner::addCorrection(const double* r, double* z) const {
  const Level& L0 = levels_.front();
  if (cycle_ == Cycle::Hybrid) {
    restrictTo(L0, r);
    coarseCycle(0);
  } else {
    restrictToLevels(r);
    solveCoarsest();
    prolongAndSmooth();
  }
  parallel::forRange(L0.agg.size(), cg::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      if (L0.agg[i] >= 0)
        for (int c = 0; c < 3; ++c)
          z[3 * i + c] += L0.z[3 * static_cast<std::size_t>(L0.agg[i]) + c];
  });
}

void MultilevelPreconditioner::applyHybrid(const double* r, double* z) const {
  // The coarse V-cycle first, then in one pass over the particles z_i = D_i⁻¹ r_i, plus its
  // aggregate's correction: the operations of applyBlockJacobi then addCorrection.
  const Level& L0 = levels_.front();
  restrictTo(L0, r);
  coarseCycle(0);
  parallel::forRange(L0.agg.size(), cg::kGrainParticles, [&](std::size_t b, std::size_t e) {
    fast::blockJacobiPlusCorrection(fineInv_.data(), r, L0.agg.data(), L0.z.data(), z, b, e);
  });
}

void MultilevelPreconditioner::applyBlockJacobi(const double* r, double* z) const {
  parallel::forRange(fineInv_.size() / 6, cg::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) applyBlock(&fineInv_[6 * i], &r[3 * i], &z[3 * i]);
  });
}

void MultilevelPreconditioner::coarseCycle(std::size_t l) const {
  // levels_[l].z = the V-cycle from level l down applied to levels_[l].r: a forward sweep
  // from 0, its residual restricted to the next level and cycled there, that correction
  // prolonged, a backward sweep; the coarsest level solved exactly.
  if (l + 1 == levels_.size()) {
    solveCoarsest();
    return;
  }
  const Level& L = levels_[l];
  const auto block = [&](std::uint32_t e) { return &L.edge[6 * std::size_t{e}]; };
  const bool avx2 = fast::blockSweepsAvailable();  // the same bits (fast/block_sweep.h)
  if (avx2)
    fast::forwardSweepFromZeroAvx2(L.rows, L.inv.data(), L.edge.data(), L.r.data(), L.z.data(),
                                   L.t.data());
  else
    forwardSweepFromZero(L.rows, L.inv.data(), block, L.r.data(), L.z.data(), L.t.data());
  restrictTo(levels_[l + 1], L.t.data());
  coarseCycle(l + 1);
  prolongFrom(levels_[l + 1], L.z.data());
  if (avx2)
    fast::backwardSweepAvx2(L.rows, L.inv.data(), L.edge.data(), L.r.data(), L.z.data());
  else
    backwardSweep(L.rows, L.inv.data(), block, L.r.data(), L.z.data());
}

void MultilevelPreconditioner::applyVCycle(const double* r, double* z) const {
  // The same cycle with the particles as its finest level (their matrix S A S).
  const auto fineBlock = [&](std::uint32_t e) { return edges_[e].c; };
  forwardSweepFromZero(fineRows_, fineInv_.data(), fineBlock, r, z, fineT_.data());
  restrictTo(levels_.front(), fineT_.data());
  coarseCycle(0);
  prolongFrom(levels_.front(), z);
  backwardSweep(fineRows_, fineInv_.data(), fineBlock, r, z);
}

}  // namespace partsim
