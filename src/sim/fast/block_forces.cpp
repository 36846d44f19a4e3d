#include "sim/fast/block_forces.h"

#include <algorithm>
#include <cstring>

#include "core/multiversion.h"
#include "core/stopwatch.h"
#include "sim/forces/unary.h"

namespace partsim::fast {
namespace {

using Term = BlockForces::Term;
using Kind = Term::Kind;

Term fusedTermOf(const Force& force) {
  if (const auto* g = dynamic_cast<const Gravity*>(&force))
    return {Kind::Weight, {g->g()[0], g->g()[1], g->g()[2]}, 0.0};
  if (const auto* d = dynamic_cast<const ViscousDrag*>(&force))
    return {Kind::Drag, {0.0, 0.0, 0.0}, d->k()};
  return {};
}

// One force's fused term on one force component: exactly what its applyRange does to it.
template <Kind K>
inline double fusedTerm(double f, double m, double v, const Term& t, int c) {
  if constexpr (K == Kind::Weight) return f + m * t.g[c];  // Gravity: f += m g
  return f - t.k * v;                                      // ViscousDrag: f -= k v
}

// The fused loop for forces of kinds K0 (and K1 unless None): per component, the cleared
// accumulator and each force's term in order; then, if Gather, the gather · (1/m) into out
// (else out gets the forces).
template <Kind K0, Kind K1, bool Gather>
PARTSIM_MULTIVERSION void fusedLoop(const double* m, const double* w, const double* v,
                                    const Term& t0, const Term& t1, std::size_t n, double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double mi = m[i], wi = w[i];
    for (int c = 0; c < 3; ++c) {
      double f = 0.0;
      f = fusedTerm<K0>(f, mi, v[3 * i + c], t0, c);
      if constexpr (K1 != Kind::None) f = fusedTerm<K1>(f, mi, v[3 * i + c], t1, c);
      out[3 * i + c] = Gather ? f * wi : f;
    }
  }
}

template <bool Gather>
void fusedDispatch(const std::vector<Term>& terms, const double* m, const double* w,
                   const double* v, std::size_t n, double* out) {
  const Term& t0 = terms[0];
  const Term& t1 = terms.size() > 1 ? terms[1] : terms[0];
  const Kind k0 = t0.kind, k1 = terms.size() > 1 ? t1.kind : Kind::None;
  if (k0 == Kind::Weight && k1 == Kind::Drag)
    fusedLoop<Kind::Weight, Kind::Drag, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Weight)
    fusedLoop<Kind::Drag, Kind::Weight, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Weight && k1 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::Weight, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Drag && k1 == Kind::Drag)
    fusedLoop<Kind::Drag, Kind::Drag, Gather>(m, w, v, t0, t1, n, out);
  else if (k0 == Kind::Weight)
    fusedLoop<Kind::Weight, Kind::None, Gather>(m, w, v, t0, t1, n, out);
  else
    fusedLoop<Kind::Drag, Kind::None, Gather>(m, w, v, t0, t1, n, out);
}

}  // namespace

BlockForces::BlockForces(ParticleSystem& ps) : ps_(ps) {
  for (const auto& force : ps.forces()) {
    forces_.push_back(dynamic_cast<PerParticleForce*>(force.get()));
    terms_.push_back(fusedTermOf(*force));
  }
  fusable_ =
      !terms_.empty() && terms_.size() <= 2 &&
      std::all_of(terms_.begin(), terms_.end(), [](const Term& t) { return t.kind != Kind::None; });
}

bool BlockForces::fused(std::size_t begin, std::size_t end, bool gather, double* out,
                        double* seconds) {
  if (!fusable_) return false;
  const double start = seconds ? Stopwatch::now() : 0.0;
  const double* m = ps_.mass.data() + begin;
  const double* w = ps_.invMass.data() + begin;
  const double* vs = ps_.v.data() + 3 * begin;
  if (gather)
    fusedDispatch<true>(terms_, m, w, vs, end - begin, out);
  else
    fusedDispatch<false>(terms_, m, w, vs, end - begin, out);
  const std::size_t nf = forces_.size();
  if (seconds) {
    const double share = (Stopwatch::now() - start) / static_cast<double>(nf);
    for (std::size_t k = 0; k < nf; ++k) seconds[k] += share;
  }
  if (begin == 0)
    for (auto* force : forces_) ++force->calls;
  return true;
}

bool BlockForces::fusedAccel(std::size_t begin, std::size_t end, double* a, double* seconds) {
  if (!fusable_) return false;
  if (ps_.contactsEnabled && std::memchr(ps_.resting.data() + begin, 1, end - begin)) return false;
  return fused(begin, end, /*gather=*/true, a, seconds);
}

void BlockForces::forces(std::size_t begin, std::size_t end, double t, double* fBlock,
                         double* seconds) {
  if (fused(begin, end, /*gather=*/false, fBlock, seconds)) {  // clear + forces in one loop
    if (ps_.contactsEnabled) ps_.applyContactForces(begin, end, fBlock);
    return;
  }
  std::fill(fBlock, fBlock + 3 * (end - begin), 0.0);
  for (std::size_t k = 0; k < forces_.size(); ++k) {
    if (seconds) {
      Stopwatch sw;
      forces_[k]->applyRange(ps_, begin, end, t, fBlock);
      seconds[k] += sw.seconds();
    } else {
      forces_[k]->applyRange(ps_, begin, end, t, fBlock);
    }
    if (begin == 0) ++forces_[k]->calls;
  }
  if (ps_.contactsEnabled) ps_.applyContactForces(begin, end, fBlock);
}

}  // namespace partsim::fast
