// implicit_euler.cpp — Baraff & Witkin, "Large Steps in Cloth Simulation" (1998), eq. (6)
// in its mass-matrix form: one Newton step of backward Euler, linearised at (x0, v0),
//   (M - h ∂f/∂v - h² ∂f/∂x) Δv = h (f0 + h ∂f/∂x v0),   v1 = v0 + Δv,   x1 = x0 + h v1.
// First order; unconditionally stable on linear damped springs (it damps, never gains).
//
// Why this form: M and the Jacobians the forces supply in their symmetric form (springs:
// ∂f/∂x, ∂f/∂v negative semi-definite, see sim/forces/spring.h; drag -k I) make A
// symmetric positive definite for every h > 0, which is what conjugate gradients needs.
// (Dividing by M instead would lose the symmetry.) Forces without Jacobians (attraction,
// fields, contact forces) enter through f0 only: they are treated explicitly.
//
// Why matrix-free: CG needs only products A·p, and each force object computes its
// (∂f/∂x)·dx + (∂f/∂v)·dv on its own particles (ImplicitSystem::jacobianProducts). No
// sparse matrix is assembled or stored, nothing is rebuilt when emitters add or remove
// particles, and a force's Jacobian code sits next to its apply(). The price is redoing
// each spring's geometry (one sqrt) per CG iteration, small next to an assembly.
//
// Pinned particles (inverse mass 0): B&W's filter S zeroes their components of the
// right-hand side, the residual, the preconditioned residual and every A·p, so the
// search directions never touch them and their Δv is exactly 0 (a pinned particle keeps
// its velocity, as under the explicit methods, where its acceleration is 0). Particles in
// resting contact, pressed against a collider, lose the normal component the same way
// (ImplicitSystem::filter): the step cannot push them into the surface, so collisions
// need not pull them back out — a correction the springs of a cloth would otherwise
// store as energy at every step.
//
// CG ([solver] cg_preconditioner, setPreconditioner): preconditioned by the mass diagonal
// (so very different masses do not slow it), by block Jacobi: the inverses of A's 3×3 diagonal
// blocks, for a particle pressed against a collider the inverse of its block of the filtered S A S
// (see ParticleSystem::systemDiagonal), applied as S B⁻¹ S, so it is symmetric positive definite on
// the free directions and CG converges to the same Δv (tests/test_implicit_precond.cpp checks the
// blocks against A·e_k and the trajectories against the mass diagonal at CG 1e-13). On the 64²
// pinned cloth of bench_cloth_bullet it cuts the iterations 259 -> 105 per step. Multilevel (the
// default) adds to block Jacobi the coarse levels of an aggregation hierarchy (prepareMultilevel:
// aggregates of a node and its neighbours in A's graph, from ImplicitSystem::systemGraph, and their
// Galerkin operators Pᵀ A P, which for piecewise-constant P are again a node block per aggregate
// plus edges between aggregates); additively, z = S (B⁻¹ + P1 (D1⁻¹ + P2 (... + PL AL⁻¹ PLᵀ) ...
// P2ᵀ) P1ᵀ) S r, with each level's block Jacobi D⁻¹ and the coarsest (<= 40 nodes) solved by dense
// Cholesky: a sum of symmetric positive semi-definite terms, so still a valid preconditioner, and
// no extra product A·p per iteration. At CG 1e-4 it needs 1.8× fewer iterations than block Jacobi
// on the 64² and 128² cloths (1.2× on 32², none on 16²); it is not mesh-independent
// (piecewise-constant coarse spaces are weak, and a multiplicative V-cycle would cost 2 more
// products per iteration), and at CG 1e-13 it needs more iterations than block Jacobi (its
// eigenvalues spread wider). It became the default once the one-step energy spikes of the
// cloth-on-sphere scene (15-400 J, cloth particles pressed into the ground thrown off at 10-50
// m/s), which any change of the iterates could trigger, with the mass diagonal too, were traced to
// friction applied as an explicit force (now a drag inside the solve: ParticleSystem, contacts);
// ClothDynamics.ClothOnSphereLandsWithoutSpikesForAnyCgTolerance checks all three
// preconditioners. The products A·p use each force's
// linearisation cached once per step (Force::prepareImplicit: per spring its direction and two
// coefficients, no sqrt per iteration). A system without that form falls back to
// jacobianProducts and the mass diagonal. Stopped when |r| <= cgTolerance·|b| (relative
// residual of the unpreconditioned system, Euclidean norm) or after cgMaxIterations. (Measured
// on the 64² cloth: once it hangs still, b -> 0 and the relative criterion keeps CG at ~107
// iterations per step chasing an ever smaller absolute residual; an absolute floor of 1e-4·h|Mg|
// saves only 105 -> 81 per step over 240 steps, because the swinging phase costs as much, so
// the criterion is kept: the iterations are the preconditioner's problem.)
// Defaults (IntegratorOptions): 1e-10 and 200. 1e-10 keeps the solve error far below the O(h)
// truncation error, so the result is the method's, not the solver's (the convergence tests rely on
// that); the well-conditioned systems of typical scenes reach it in a few to a few tens of
// iterations. Scenes where that is too slow can loosen it ([solver] cg_tolerance, e.g. 1e-6). A
// solve that stops short is counted (cgUnconverged) and reported in the summary, never thrown.
#include "solvers/implicit_euler.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "core/multiversion.h"
#include "core/parallel.h"
#include "solvers/registry.h"

namespace partsim {
namespace {

// The defaults (IntegratorOptions, [solver] cg_preconditioner and cg_warm_start): multilevel
// with a warm start. Multilevel needs 47 iterations per step on the 64² cloth at CG 1e-4 against
// block Jacobi's 92 and the mass diagonal's 199 (all with the warm start); systems without the
// cached linearisation or the graph fall back to block Jacobi, then to the masses. The warm start
// starts from the last Δv filtered by this step's constraints (S Δv_prev, exact for the filtered
// system: tests check it reaches the cold start's steps at CG 1e-13); it saves most at loose
// tolerances, where the last Δv is most of the answer.

// CG's inner products, in 8 interleaved partial sums (element i into sum i mod 8, combined
// pairwise): eight independent addition chains instead of one, so a 12k-element product is no
// longer bound by the latency of 12k dependent additions (and the compiler may put the sums in
// vector lanes: the same additions in the same order either way, so the same bits).
constexpr std::size_t kLanes = 8;
double combineLanes(const double* s) {
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

PARTSIM_MULTIVERSION
double dot(const double* a, const double* b, std::size_t n) {
  double s[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) s[k] += a[i + k] * b[i + k];
  for (std::size_t k = 0; i < n; ++i, ++k) s[k] += a[i] * b[i];
  return combineLanes(s);
}

// The CG's reductions over long vectors: the sums of fixed chunks of kCgChunk doubles (each
// summed as above), added in chunk order, so the same bits on any number of threads.
// What the CG's loops run on the pool: systems of 2 parallel::kGrainSolverParticles particles or
// more (the 128² cloth's 16384 do not). Measured on this 2-core machine: below that, the vectors
// (100-400 KB) stay in one core's cache, and every loop handed to the other core costs more in
// moving them than it saves: on 2 threads the 96² cloth's step took 12.4 ms against 9.5-10.0 ms
// on 1, the 128²'s 24.7-24.9 against 20.5, with the product on one thread; the 64²'s was the same.
constexpr std::size_t kCgChunk = 4096;
constexpr std::size_t kCgGrainParticles = parallel::kGrainSolverParticles;
constexpr std::size_t kCgGrainChunks = 3 * kCgGrainParticles / kCgChunk;
constexpr std::size_t kCgGrainDoubles = 3 * kCgGrainParticles;
template <typename ChunkSum>
double chunkedSum(std::size_t n, std::vector<double>& partial, ChunkSum&& chunkSum) {
  const std::size_t chunks = (n + kCgChunk - 1) / kCgChunk;
  if (chunks <= 1) return chunkSum(std::size_t{0}, n);
  partial.resize(chunks);
  parallel::forRange(chunks, kCgGrainChunks, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = b; c < e; ++c)
      partial[c] = chunkSum(c * kCgChunk, std::min(n, (c + 1) * kCgChunk));
  });
  double sum = partial[0];
  for (std::size_t c = 1; c < chunks; ++c) sum += partial[c];
  return sum;
}

// dv += alpha p, r -= alpha q; returns |r|² summed as dot(r, r) sums it.
PARTSIM_MULTIVERSION
double stepAndNorm(double alpha, const double* p, const double* q, double* dv, double* r,
                   std::size_t n) {
  double s[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) {
      dv[i + k] += alpha * p[i + k];
      r[i + k] -= alpha * q[i + k];
      s[k] += r[i + k] * r[i + k];
    }
  for (std::size_t k = 0; i < n; ++i, ++k) {
    dv[i] += alpha * p[i];
    r[i] -= alpha * q[i];
    s[k] += r[i] * r[i];
  }
  return combineLanes(s);
}

}  // namespace

ImplicitEuler::Preconditioner ImplicitEuler::preconditionerFromName(const std::string& name) {
  const std::vector<std::string>& names = cgPreconditionerNames();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<Preconditioner>(i);
  throw InputError("implicit-euler: unknown CG preconditioner \"" + name +
                   "\" (mass, block-jacobi or multilevel)");
}

ImplicitEuler::ImplicitEuler(const IntegratorOptions& options)
    : tolerance_(options.cgTolerance),
      maxIterations_(std::max(1, options.cgMaxIterations)),
      preconditioner_(preconditionerFromName(options.cgPreconditioner)),
      warmStart_(options.cgWarmStart) {}

void ImplicitEuler::applyMatrix(ImplicitSystem& sys, double h, const double* p, double* out) {
  if (linearised_) {  // the forces' cached linearisation (ImplicitSystem::prepareSystem)
    sys.systemProduct(p, out);
    sys.filter(out);
    return;
  }
  for (std::size_t i = 0; i < n3_; ++i) {
    hp_[i] = h * p[i];
    h2p_[i] = h * h * p[i];
  }
  sys.jacobianProducts(h2p_.data(), hp_.data(), out);  // out = h² ∂f/∂x p + h ∂f/∂v p
  for (std::size_t i = 0; i < n3_; ++i) out[i] = mass_[i / 3] * p[i] - out[i];
  sys.filter(out);
}

void ImplicitEuler::precondition(const ImplicitSystem& sys, const double* r, double* z) const {
  const std::size_t n = n3_ / 3;
  if (!blockJacobi_) {
    for (std::size_t i = 0; i < n3_; ++i) z[i] = r[i] * invMass_[i / 3];  // M⁻¹ r, filtered
    return;
  }
  // Block Jacobi: z_i = B_i⁻¹ r_i, then S z.
  parallel::forRange(n, kCgGrainParticles, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const double* b = &blockInv_[6 * i];
      const double* ri = &r[3 * i];
      z[3 * i + 0] = b[0] * ri[0] + b[3] * ri[1] + b[4] * ri[2];
      z[3 * i + 1] = b[3] * ri[0] + b[1] * ri[1] + b[5] * ri[2];
      z[3 * i + 2] = b[4] * ri[0] + b[5] * ri[1] + b[2] * ri[2];
    }
  });
  if (multilevel_) multilevelCorrection(r, z);
  sys.filter(z);
}

namespace {
// Inverts n symmetric 3×3 blocks (xx yy zz xy xz yz) in place, by the adjugate.
void invertBlocks(double* blocks, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    double* b = &blocks[6 * i];
    const double xx = b[0], yy = b[1], zz = b[2], xy = b[3], xz = b[4], yz = b[5];
    const double cxx = yy * zz - yz * yz, cyy = xx * zz - xz * xz, czz = xx * yy - xy * xy;
    const double cxy = xz * yz - xy * zz, cxz = xy * yz - xz * yy, cyz = xy * xz - xx * yz;
    const double det = xx * cxx + xy * cxy + xz * cxz;
    if (!(det > 0.0)) {  // not positive definite (NaN forces): fall back to the diagonal
      b[0] = xx != 0.0 ? 1.0 / xx : 0.0, b[1] = yy != 0.0 ? 1.0 / yy : 0.0;
      b[2] = zz != 0.0 ? 1.0 / zz : 0.0, b[3] = b[4] = b[5] = 0.0;
      continue;
    }
    const double inv = 1.0 / det;
    b[0] = cxx * inv, b[1] = cyy * inv, b[2] = czz * inv;
    b[3] = cxy * inv, b[4] = cxz * inv, b[5] = cyz * inv;
  }
}

void addBlock(double* to, const double* c) {
  for (int e = 0; e < 6; ++e) to[e] += c[e];
}

// Aggregates of a graph's nodes (excluded ones get -1): a node none of whose neighbours is
// taken seeds an aggregate of itself and its neighbours; the rest join a neighbour's
// aggregate (or make their own). Node order decides: the same graph, the same aggregates.
std::vector<std::int32_t> aggregate(std::size_t n, const std::vector<std::uint32_t>& ea,
                                    const std::vector<std::uint32_t>& eb,
                                    const std::vector<std::uint8_t>& excluded, std::size_t& count) {
  std::vector<std::uint32_t> start(n + 1, 0), adj;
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

constexpr std::size_t kCoarsest = 40;  // nodes: solved exactly (dense Cholesky)
}  // namespace

bool ImplicitEuler::prepareBlockJacobi(ImplicitSystem& sys) {
  // The inverses of A's 3×3 diagonal blocks (symmetric positive definite: the mass plus
  // positive semi-definite spring and drag terms), by the adjugate.
  const std::size_t n = n3_ / 3;
  blockInv_.resize(6 * n);
  if (!sys.systemDiagonal(blockInv_.data())) return false;
  invertBlocks(blockInv_.data(), n);
  return true;
}

bool ImplicitEuler::buildHierarchy(std::size_t n, const std::vector<std::uint8_t>& excluded) {
  // The levels' structure from A's graph (edges_) and the pins: aggregates until at most
  // kCoarsest nodes remain (or aggregation stops coarsening), each level's edges merged by
  // the pair of aggregates they join, and where each finer edge goes (edgeTarget).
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
    L.r.assign(3 * L.n, 0.0);
    L.z.assign(3 * L.n, 0.0);
    cur = L.n;
    ea = L.ea;
    eb = L.eb;
    skip.assign(cur, 0);
    levels_.push_back(std::move(L));
  }
  return !levels_.empty();
}

bool ImplicitEuler::prepareMultilevel(ImplicitSystem& sys) {
  // Galerkin coarse levels Pᵀ A P of piecewise-constant aggregation: a node's block sums its
  // members' blocks, an edge inside an aggregate drops out, the edges between two aggregates
  // become one edge between them (their blocks summed), one to an excluded (pinned) node only
  // adds to the other's block. The aggregates and where each edge goes depend only on A's
  // graph and the pins, so they are kept while those stay the same (a cloth's whole run);
  // each step only sums the new values along them.
  const std::size_t n = n3_ / 3;
  node_.resize(6 * n);
  if (!sys.systemGraph(edges_, node_.data())) return false;
  std::vector<std::uint8_t> excluded(n);
  for (std::size_t i = 0; i < n; ++i) excluded[i] = invMass_[i] == 0.0;
  bool same = levels_.size() > 0 && topoA_.size() == edges_.size() && topoExcluded_ == excluded;
  for (std::size_t e = 0; same && e < edges_.size(); ++e)
    same = topoA_[e] == edges_[e].a && topoB_[e] == edges_[e].b;
  if (!same && !buildHierarchy(n, excluded)) return false;

  // The values, level by level: finer node blocks and edge blocks -> this level's.
  const double* fineNode = node_.data();
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& L = levels_[l];
    L.node.assign(6 * L.n, 0.0);
    L.edge.assign(6 * L.ea.size(), 0.0);
    for (std::size_t i = 0; i < L.agg.size(); ++i)
      if (L.agg[i] >= 0)
        addBlock(&L.node[6 * static_cast<std::size_t>(L.agg[i])], &fineNode[6 * i]);
    const std::size_t fineEdges = l == 0 ? edges_.size() : levels_[l - 1].ea.size();
    for (std::size_t e = 0; e < fineEdges; ++e) {
      const std::int32_t t = L.edgeTarget[e];
      if (t == -1) continue;  // inside one aggregate (or between two excluded nodes)
      const double* c = l == 0 ? edges_[e].c : &levels_[l - 1].edge[6 * e];
      if (t >= 0)
        addBlock(&L.edge[6 * static_cast<std::size_t>(t)], c);
      else
        addBlock(&L.node[6 * static_cast<std::size_t>(-2 - t)], c);
    }
    L.inv = L.node;
    for (std::size_t j = 0; j < L.ea.size(); ++j) {
      addBlock(&L.inv[6 * L.ea[j]], &L.edge[6 * j]);
      addBlock(&L.inv[6 * L.eb[j]], &L.edge[6 * j]);
    }
    invertBlocks(L.inv.data(), L.n);
    fineNode = L.node.data();
  }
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
    for (std::size_t j = 0; j < i; ++j) ai[j] = (ai[j] - dot(ai, &a[j * m], j)) / a[j * m + j];
    const double d = ai[i] - dot(ai, ai, i);
    if (!(d > 0.0)) return false;  // not positive definite (NaN forces): block Jacobi only
    ai[i] = std::sqrt(d);
  }
  // Its transpose too, so that the back substitution also sums along rows.
  coarseFactorT_.assign(m * m, 0.0);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j <= i; ++j) coarseFactorT_[j * m + i] = a[i * m + j];
  return true;
}

void ImplicitEuler::multilevelCorrection(const double* r, double* z) const {
  // z += P1 (D1⁻¹ r1 + P2 (D2⁻¹ r2 + ... + PL AL⁻¹ rL)), r(k+1) = P(k+1)ᵀ r(k): a sum of
  // symmetric positive semi-definite terms, so with S B⁻¹ S it stays a valid preconditioner.
  const double* fine = r;
  for (const Level& L : levels_) {
    std::fill(L.r.begin(), L.r.end(), 0.0);
    for (std::size_t i = 0; i < L.agg.size(); ++i) {
      const std::int32_t A = L.agg[i];
      if (A < 0) continue;
      for (int c = 0; c < 3; ++c) L.r[3 * static_cast<std::size_t>(A) + c] += fine[3 * i + c];
    }
    fine = L.r.data();
  }
  // The coarsest level exactly: forward and back substitution.
  const Level& last = levels_.back();
  const std::size_t m = 3 * last.n;
  const double* f = coarseFactor_.data();
  const double* ft = coarseFactorT_.data();
  double* zc = last.z.data();
  for (std::size_t i = 0; i < m; ++i) zc[i] = (last.r[i] - dot(&f[i * m], zc, i)) / f[i * m + i];
  for (std::size_t i = m; i-- > 0;)
    zc[i] = (zc[i] - dot(&ft[i * m + i + 1], &zc[i + 1], m - i - 1)) / ft[i * m + i];
  // Up: each level's block Jacobi plus the coarser level's correction.
  for (std::size_t l = levels_.size(); l-- > 0;) {
    const Level& L = levels_[l];
    if (l + 1 < levels_.size()) {
      for (std::size_t i = 0; i < L.n; ++i) {
        const double* b = &L.inv[6 * i];
        const double* ri = &L.r[3 * i];
        double* zi = &L.z[3 * i];
        zi[0] = b[0] * ri[0] + b[3] * ri[1] + b[4] * ri[2];
        zi[1] = b[3] * ri[0] + b[1] * ri[1] + b[5] * ri[2];
        zi[2] = b[4] * ri[0] + b[5] * ri[1] + b[2] * ri[2];
      }
      const Level& C = levels_[l + 1];
      for (std::size_t i = 0; i < C.agg.size(); ++i)
        if (C.agg[i] >= 0)
          for (int c = 0; c < 3; ++c)
            L.z[3 * i + c] += C.z[3 * static_cast<std::size_t>(C.agg[i]) + c];
    }
  }
  const Level& L0 = levels_.front();
  parallel::forRange(L0.agg.size(), kCgGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      if (L0.agg[i] >= 0)
        for (int c = 0; c < 3; ++c)
          z[3 * i + c] += L0.z[3 * static_cast<std::size_t>(L0.agg[i]) + c];
  });
}

double ImplicitEuler::dotChunked(const double* a, const double* b) {
  return chunkedSum(n3_, partial_,
                    [&](std::size_t i, std::size_t e) { return dot(a + i, b + i, e - i); });
}

bool ImplicitEuler::solve(ImplicitSystem& sys, double h, Guess guess) {
  const std::size_t n3 = n3_;
  const double bNorm = std::sqrt(dotChunked(b_.data(), b_.data()));
  if (guess == Guess::Warm && bNorm == 0.0) {  // then Δv = 0 exactly (A is positive definite)
    std::fill(dv_.begin(), dv_.end(), 0.0);
    guess = Guess::Zero;
  }
  bool fromGuess = guess != Guess::Zero;
  ++solves_;
  int it = 0;
  if (!std::isfinite(bNorm)) {
    // NaN/Inf forces: pass them into the state so the blow-up guard names the particle.
    for (std::size_t i = 0; i < n3; ++i) dv_[i] = b_[i] * invMass_[i / 3];
  } else if (bNorm > 0.0 || fromGuess) {
    const double goal = tolerance_ * bNorm;
    r_ = b_;
    if (fromGuess) {  // r = S (b - A Δv0)
      applyMatrix(sys, h, dv_.data(), q_.data());
      parallel::forRange(n3, kCgGrainDoubles, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) r_[i] -= q_[i];
      });
      // A warm start worse than zero (|r0| >= |b|: the motion reversed, or b fell by orders
      // of magnitude as a stiff mode died out) is dropped: else r0 = b - A Δv0 cancels, and its
      // rounding error, ~ε |A Δv0|, can lie above the goal tolerance·|b|, which CG then never
      // reaches (a stiff spring at CG 1e-10 did so in half its steps).
      if (guess == Guess::Warm && !(dotChunked(r_.data(), r_.data()) < bNorm * bNorm)) {
        std::fill(dv_.begin(), dv_.end(), 0.0);
        r_ = b_;
        fromGuess = false;
      }
    }
    precondition(sys, r_.data(), z_.data());
    p_ = z_;
    double rz = dotChunked(r_.data(), z_.data());
    bool converged = fromGuess && std::sqrt(dotChunked(r_.data(), r_.data())) <= goal;
    while (!converged && it < maxIterations_) {
      applyMatrix(sys, h, p_.data(), q_.data());
      ++it;
      const double pq = dotChunked(p_.data(), q_.data());
      if (!(pq > 0.0)) break;  // not positive definite along p (or NaN): stop short
      const double alpha = rz / pq;
      const double rr = chunkedSum(n3, partial_, [&](std::size_t i, std::size_t e) {
        return stepAndNorm(alpha, p_.data() + i, q_.data() + i, dv_.data() + i, r_.data() + i,
                           e - i);
      });
      if (std::sqrt(rr) <= goal) {
        converged = true;
        break;
      }
      precondition(sys, r_.data(), z_.data());
      const double rzNew = dotChunked(r_.data(), z_.data());
      const double beta = rzNew / rz;
      rz = rzNew;
      parallel::forRange(n3, kCgGrainDoubles, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) p_[i] = z_[i] + beta * p_[i];
      });
    }
    if (!converged) ++unconverged_;
  }
  iterations_ += it;
  mostIterations_ = std::max(mostIterations_, it);
  return std::isfinite(bNorm);
}

void ImplicitEuler::step(OdeSystem& base, double h) {
  auto* sysp = dynamic_cast<ImplicitSystem*>(&base);
  if (!sysp)
    throw RunError(
        "integrator implicit-euler needs a particle system with forces and their Jacobians "
        "(x, v and masses); this system does not provide them (a first-order system such as "
        "velocity fields): choose another integrator");
  ImplicitSystem& sys = *sysp;
  const std::size_t n = sys.particleCount(), n3 = 3 * n;
  if (sys.dim() != 6 * n) throw RunError("implicit-euler: state is not [x | v] of 3n each");
  n3_ = n3;
  s_.resize(2 * n3);
  for (auto* a : {&f0_, &bRaw_, &b_, &dv_, &r_, &z_, &p_, &q_, &hp_, &h2p_, &x1_}) a->resize(n3);
  mass_ = sys.masses();
  invMass_ = sys.inverseMasses();
  sys.clearConstraints();

  // Right-hand side b = h (f0 + h ∂f/∂x v0), at the start-of-step state (x0, v0).
  sys.getState(s_.data());
  const double* x0 = s_.data();
  const double* v0 = s_.data() + n3;
  sys.forceEval(f0_.data());
  ++derivEvals_;
  // The linearisation, and ∂f/∂x v0 in the same pass where the system can (else apart).
  linearised_ = sys.prepareSystem(h, bRaw_.data());
  if (!linearised_) sys.jacobianProducts(v0, nullptr, bRaw_.data());
  for (std::size_t i = 0; i < n3; ++i) bRaw_[i] = h * (f0_[i] + h * bRaw_[i]);
  b_ = bRaw_;
  sys.filter(b_.data());
  blockJacobi_ = preconditioner_ != Preconditioner::Mass && linearised_ && prepareBlockJacobi(sys);
  multilevel_ =
      blockJacobi_ && preconditioner_ == Preconditioner::Multilevel && prepareMultilevel(sys);
  blockJacobiSolves_ += blockJacobi_;

  // Filtered, preconditioned conjugate gradients from Δv = 0.
  // Warm start (Baraff & Witkin 1998, section 5.3): from the last step's Δv when the system
  // is the same size, since consecutive steps of a cloth change Δv little; else from 0. With
  // the two last steps' Δv, from their linear extrapolation 2 Δv(n-1) - Δv(n-2): on the cloths
  // of bench_cloth_bullet it needs 12-16 % fewer iterations than Δv(n-1) alone (64² at CG 1e-2:
  // 20.3 against 23.8 per step; at 1e-4: 46.7 against 53.0; 128² at 1e-2: 45.8 against 52.1).
  // A guess worse than zero is dropped in solve() either way.
  const bool warm = warmStart_ && linearised_ && dvPrev_.size() == n3;
  if (warm) {
    dv_ = dvPrev_;
    if (dvPrev2_.size() == n3)
      for (std::size_t i = 0; i < n3; ++i) dv_[i] += dvPrev_[i] - dvPrev2_[i];
    sys.filter(dv_.data());  // the constraints may have changed (contacts)
  } else {
    std::fill(dv_.begin(), dv_.end(), 0.0);
  }
  const bool finite = solve(sys, h, warm ? Guess::Warm : Guess::Zero);

  // Collisions inside the solve (B&W 1998, section 6): particles this Δv would carry into a
  // collider get their normal velocity prescribed so that they land on it, and the rest of
  // the system is solved again around them, from this Δv. A few rounds, since the
  // constrained particles hold back their neighbours, which may then cross too; whatever
  // still crosses after them is put back by the collision pass as before.
  constexpr int kConstraintRounds = 4;
  for (int round = 0; finite && round < kConstraintRounds; ++round) {
    for (std::size_t i = 0; i < n3; ++i) x1_[i] = x0[i] + h * (v0[i] + dv_[i]);
    const std::size_t added = sys.constrainCrossings(x1_.data(), h, dv_.data());
    if (added == 0) break;
    constrained_ += static_cast<long long>(added);
    ++constrainedSolves_;
    b_ = bRaw_;
    sys.filter(b_.data());
    if (blockJacobi_) {  // the constrained particles' blocks are now filtered
      blockJacobi_ = prepareBlockJacobi(sys);
      multilevel_ = blockJacobi_ && multilevel_ && prepareMultilevel(sys);
    }
    solve(sys, h, Guess::Constrained);
  }
  sys.clearConstraints();
  if (linearised_) {
    dvPrev2_.swap(dvPrev_);
    dvPrev_ = dv_;
  }

  // v1 = v0 + Δv, x1 = x0 + h v1.
  double* x = s_.data();
  double* v = s_.data() + n3;
  for (std::size_t i = 0; i < n3; ++i) {
    v[i] = v0[i] + dv_[i];
    x[i] = x0[i] + h * v[i];
  }
  sys.setState(s_.data(), sys.time() + h);
}

std::string ImplicitEuler::statistics() const {
  std::ostringstream s;
  s << "CG " << iterations_ << " it in " << solves_ << " solves (max " << mostIterations_ << ")";
  if (constrained_ > 0)
    s << "; " << constrained_ << " collider crossings solved as constraints in "
      << constrainedSolves_ << " extra solves";
  if (unconverged_ > 0)
    s << "; WARNING: " << unconverged_ << " solves stopped above cg_tolerance " << tolerance_
      << " (cg_max_iterations " << maxIterations_ << ")";
  return s.str();
}

std::unique_ptr<Integrator> makeImplicitEuler(const IntegratorOptions& options) {
  return std::make_unique<ImplicitEuler>(options);
}

}  // namespace partsim
