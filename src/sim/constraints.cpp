#include "sim/constraints.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/stopwatch.h"
#include "sim/particle_system.h"

namespace partsim {

namespace {
double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

const char* constraintTypeName(ConstraintType type) {
  switch (type) {
    case ConstraintType::Rod:
      return "rod";
    case ConstraintType::Pivot:
      return "pivot";
    case ConstraintType::Wire:
      return "wire";
  }
  return "?";
}

Constraints::Constraints(std::vector<ConstraintDef> defs, ConstraintParams params)
    : defs_(std::move(defs)), params_(params) {
  for (const ConstraintDef& c : defs_) {
    ++stats_[static_cast<int>(c.type)].count;
    Row r{RowKind::Distance,
          c.type,
          c.a,
          c.b,
          {c.point[0], c.point[1], c.point[2]},
          {c.normal[0], c.normal[1], c.normal[2]},
          c.length};
    if (c.type == ConstraintType::Rod) {
      rows_.push_back(r);
    } else {
      r.kind = RowKind::Anchor;  // pivot, and the wire's sphere |x_a − c| = R
      rows_.push_back(r);
      if (c.type == ConstraintType::Wire) {
        r.kind = RowKind::Plane;  // the wire's plane n·(x_a − c) = 0
        rows_.push_back(r);
      }
    }
  }
  const std::size_t m = rows_.size();
  for (auto* v : {&rhs_, &lambda_, &diag_, &r_, &z_, &p_, &ap_, &accel_}) v->assign(m, 0.0);
  if (params_.method == ConstraintMethod::Lagrange && params_.direct) {
    std::vector<ConstraintTree::Link> links;
    std::size_t row = 0;
    for (const ConstraintDef& c : defs_) {
      const int rows = c.type == ConstraintType::Wire ? 2 : 1;
      links.push_back({c.a, c.b, c.type == ConstraintType::Rod, row, rows});
      row += static_cast<std::size_t>(rows);
    }
    tree_ = ConstraintTree::build(links);  // null for a loop of rods
  }
  jac_.assign(3 * m, 0.0);
}

void Constraints::rowVectors(const ParticleSystem& ps, const Row& r, double* d, double* u) const {
  const double* xa = &ps.x[3 * r.a];
  const double* va = &ps.v[3 * r.a];
  for (int k = 0; k < 3; ++k) {
    switch (r.kind) {
      case RowKind::Distance:
        d[k] = xa[k] - ps.x[3 * r.b + k];
        u[k] = va[k] - ps.v[3 * r.b + k];
        break;
      case RowKind::Anchor:
        d[k] = xa[k] - r.p[k];
        u[k] = va[k];
        break;
      case RowKind::Plane:
        d[k] = r.n[k];
        u[k] = va[k];
        break;
    }
  }
}

double Constraints::rowC(const ParticleSystem& ps, const Row& r) const {
  double d[3] = {}, u[3] = {};
  rowVectors(ps, r, d, u);
  if (r.kind != RowKind::Plane) return std::abs(std::sqrt(dot3(d, d)) - r.length);
  double off[3];
  for (int k = 0; k < 3; ++k) off[k] = ps.x[3 * r.a + k] - r.p[k];
  return std::abs(dot3(r.n, off));
}

double Constraints::rowCdot(const ParticleSystem& ps, const Row& r) const {
  double d[3] = {}, u[3] = {};
  rowVectors(ps, r, d, u);
  const double len = r.kind == RowKind::Plane ? 1.0 : std::sqrt(dot3(d, d));
  return len > 0.0 ? std::abs(dot3(d, u)) / len : 0.0;
}

double Constraints::violation(const ParticleSystem& ps, int type) const {
  double worst = 0.0;
  for (const Row& r : rows_)
    if (type < 0 || static_cast<int>(r.type) == type) worst = std::max(worst, rowC(ps, r));
  return worst;
}

double Constraints::velocityViolation(const ParticleSystem& ps, int type) const {
  double worst = 0.0;
  for (const Row& r : rows_)
    if (type < 0 || static_cast<int>(r.type) == type) worst = std::max(worst, rowCdot(ps, r));
  return worst;
}

void Constraints::product(const ParticleSystem& ps, const double* p, double* out) {
  // t = Jᵀ p, only at the constrained particles (zeroed first), then out = J W t.
  for (const Row& r : rows_) {
    std::fill_n(&force_[3 * r.a], 3, 0.0);
    if (r.kind == RowKind::Distance) std::fill_n(&force_[3 * r.b], 3, 0.0);
  }
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    const double* g = &jac_[3 * i];
    for (int k = 0; k < 3; ++k) force_[3 * r.a + k] += g[k] * p[i];
    if (r.kind == RowKind::Distance)
      for (int k = 0; k < 3; ++k) force_[3 * r.b + k] -= g[k] * p[i];
  }
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    const double* g = &jac_[3 * i];
    double s = ps.invMass[r.a] * dot3(g, &force_[3 * r.a]);
    if (r.kind == RowKind::Distance) s -= ps.invMass[r.b] * dot3(g, &force_[3 * r.b]);
    out[i] = s;
  }
}

int Constraints::solve(const ParticleSystem& ps) {
  // Jacobi-preconditioned conjugate gradients on J W Jᵀ λ = rhs, from λ = 0.
  const std::size_t m = rows_.size();
  std::fill(lambda_.begin(), lambda_.end(), 0.0);
  r_ = rhs_;
  double bb = 0.0, rz = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    bb += rhs_[i] * rhs_[i];
    z_[i] = r_[i] / diag_[i];
    rz += r_[i] * z_[i];
  }
  p_ = z_;
  const double stop2 = params_.tolerance * params_.tolerance * bb;
  if (!(bb > 0.0)) return 0;
  int it = 0;
  while (it < params_.maxIterations) {
    ++it;
    product(ps, p_.data(), ap_.data());
    double pap = 0.0;
    for (std::size_t i = 0; i < m; ++i) pap += p_[i] * ap_[i];
    if (!(pap > 0.0)) break;  // singular direction (redundant constraints): keep what we have
    const double alpha = rz / pap;
    double rr = 0.0, rzNew = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      lambda_[i] += alpha * p_[i];
      r_[i] -= alpha * ap_[i];
      rr += r_[i] * r_[i];
      z_[i] = r_[i] / diag_[i];
      rzNew += r_[i] * z_[i];
    }
    if (rr <= stop2) break;
    const double beta = rzNew / rz;
    rz = rzNew;
    for (std::size_t i = 0; i < m; ++i) p_[i] = z_[i] + beta * p_[i];
  }
  return it;
}

void Constraints::applyForces(ParticleSystem& ps) {
  if (params_.method != ConstraintMethod::Lagrange) return;
  Stopwatch sw;
  force_.resize(ps.x.size());
  // Per row: the gradient on particle a (J's row), the diagonal of J W Jᵀ and the right-hand
  // side −J̇ẋ − J W Q − ks C − kd Ċ (Witkin & Baraff, Constrained Dynamics, eq. 11 and §8).
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    double d[3] = {}, u[3] = {};
    rowVectors(ps, r, d, u);
    double* g = &jac_[3 * i];
    const double wa = ps.invMass[r.a];
    const double wb = r.kind == RowKind::Distance ? ps.invMass[r.b] : 0.0;
    double c, cdot, jdotxdot;
    if (r.kind == RowKind::Plane) {
      for (int k = 0; k < 3; ++k) g[k] = r.n[k];
      double off[3];
      for (int k = 0; k < 3; ++k) off[k] = ps.x[3 * r.a + k] - r.p[k];
      c = dot3(r.n, off);
      cdot = dot3(r.n, u);
      jdotxdot = 0.0;
    } else {  // C = (d·d − L²) / (2L): J = dᵀ/L, Ċ = d·u/L, J̇ẋ = u·u/L
      const double invL = 1.0 / r.length;
      for (int k = 0; k < 3; ++k) g[k] = d[k] * invL;
      c = 0.5 * (dot3(d, d) - r.length * r.length) * invL;
      cdot = dot3(d, u) * invL;
      jdotxdot = dot3(u, u) * invL;
    }
    double jwq = wa * dot3(g, &ps.f[3 * r.a]);
    if (r.kind == RowKind::Distance) jwq -= wb * dot3(g, &ps.f[3 * r.b]);
    accel_[i] = -jdotxdot - params_.ks * c - params_.kd * cdot;
    rhs_[i] = accel_[i] - jwq;
    const double dg = (wa + wb) * dot3(g, g);
    diag_[i] = dg > 0.0 ? dg : 1.0;
  }
  const int it = tree_ ? 1 : solve(ps);
  if (tree_) tree_->solve(ps.mass.data(), ps.f.data(), jac_.data(), accel_.data(), lambda_.data());
  ++solves_;
  iterations_ += it;
  mostIterations_ = std::max(mostIterations_, it);
  // The constraint force Jᵀλ into the accumulators.
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    const double* g = &jac_[3 * i];
    for (int k = 0; k < 3; ++k) ps.f[3 * r.a + k] += g[k] * lambda_[i];
    if (r.kind == RowKind::Distance)
      for (int k = 0; k < 3; ++k) ps.f[3 * r.b + k] -= g[k] * lambda_[i];
  }
  seconds += sw.seconds();
}

template <class Fix>
void Constraints::sweepUntilWithin(Fix&& fix) {
  // Gauss–Seidel: fix(row) corrects one row and returns how far off it was; the sweeps repeat
  // until no row was off by more than the tolerance (or max_iterations sweeps).
  int sweep = 0;
  while (sweep < params_.maxIterations) {
    ++sweep;
    double worst = 0.0;
    for (const Row& r : rows_) worst = std::max(worst, fix(r));
    if (worst <= params_.tolerance) break;
  }
  iterations_ += sweep;
  mostIterations_ = std::max(mostIterations_, sweep);
}

void Constraints::projectPositions(ParticleSystem& ps) {
  // Each row moves its particles (mass-weighted) onto its surface: a distance row along d to
  // |d| = L, a plane row along n onto the plane.
  sweepUntilWithin([&](const Row& r) {
    double d[3] = {}, u[3] = {};
    rowVectors(ps, r, d, u);
    double* xa = &ps.x[3 * r.a];
    const double wa = ps.invMass[r.a];
    if (r.kind == RowKind::Plane) {
      double off[3];
      for (int k = 0; k < 3; ++k) off[k] = xa[k] - r.p[k];
      const double c = dot3(r.n, off);
      for (int k = 0; k < 3; ++k) xa[k] -= c * r.n[k];
      return std::abs(c);
    }
    const double len = std::sqrt(dot3(d, d));
    if (!(len > 0.0)) return 0.0;  // no direction to move along
    const double c = len - r.length;
    const double wb = r.kind == RowKind::Distance ? ps.invMass[r.b] : 0.0;
    const double s = c / (len * (wa + wb));
    for (int k = 0; k < 3; ++k) xa[k] -= wa * s * d[k];
    if (r.kind == RowKind::Distance)
      for (int k = 0; k < 3; ++k) ps.x[3 * r.b + k] += wb * s * d[k];
    return std::abs(c);
  });
}

void Constraints::projectVelocities(ParticleSystem& ps) {
  // Each row's Ċ = ĝ·u removed along W ĝ (ĝ its unit gradient at the projected positions).
  sweepUntilWithin([&](const Row& r) {
    double d[3] = {}, u[3] = {};
    rowVectors(ps, r, d, u);
    const double len = r.kind == RowKind::Plane ? 1.0 : std::sqrt(dot3(d, d));
    if (!(len > 0.0)) return 0.0;
    const double cdot = dot3(d, u) / len;
    const double wa = ps.invMass[r.a];
    const double wb = r.kind == RowKind::Distance ? ps.invMass[r.b] : 0.0;
    const double mu = cdot / ((wa + wb) * len);
    for (int k = 0; k < 3; ++k) ps.v[3 * r.a + k] -= wa * mu * d[k];
    if (r.kind == RowKind::Distance)
      for (int k = 0; k < 3; ++k) ps.v[3 * r.b + k] += wb * mu * d[k];
    return std::abs(cdot);
  });
}

void Constraints::record(const ParticleSystem& ps) {
  for (const Row& r : rows_) {
    ConstraintStats& s = stats_[static_cast<int>(r.type)];
    s.maxC = std::max(s.maxC, rowC(ps, r));
    s.maxCdot = std::max(s.maxCdot, rowCdot(ps, r));
  }
}

void Constraints::settle(ParticleSystem& ps) {
  const long long it = iterations_;
  const int most = mostIterations_;
  projectPositions(ps);
  projectVelocities(ps);
  iterations_ = it;
  mostIterations_ = most;
}

void Constraints::afterStep(ParticleSystem& ps) {
  Stopwatch sw;
  if (params_.method == ConstraintMethod::Projection) {
    projectPositions(ps);
    projectVelocities(ps);
    ++solves_;
  }
  record(ps);
  seconds += sw.seconds();
}

std::vector<std::string> Constraints::summaryLines() const {
  std::vector<std::string> lines;
  char buf[256];
  for (int k = 0; k < kConstraintTypes; ++k) {
    const ConstraintStats& s = stats_[k];
    if (s.count == 0) continue;
    std::snprintf(buf, sizeof buf, "%s x%zu: max |C| %.3g m, max |C'| %.3g m/s",
                  constraintTypeName(static_cast<ConstraintType>(k)), s.count, s.maxC, s.maxCdot);
    lines.emplace_back(buf);
  }
  if (tree_) {
    std::snprintf(buf, sizeof buf, "lagrange (direct): %lld solves, linear time (a forest)",
                  solves_);
    lines.emplace_back(buf);
    return lines;
  }
  const bool lagrange = params_.method == ConstraintMethod::Lagrange;
  std::snprintf(buf, sizeof buf, "%s: %lld %s, %.3g %s each on average, at most %d",
                lagrange ? "lagrange (CG)" : "projection", solves_, lagrange ? "solves" : "passes",
                solves_ > 0 ? static_cast<double>(iterations_) / static_cast<double>(solves_) : 0.0,
                lagrange ? "iterations" : "sweeps", mostIterations_);
  lines.emplace_back(buf);
  return lines;
}

}  // namespace partsim
