// contact_sweeps.cpp — the AVX2 sweeps of sim/fast/contact_sweeps.h: contact q + k of a group
// of four in lane k. Each contact's (n, gap) and (λ_n, λ_t) and each body's (v, w) or (x, r)
// are loaded as 32-byte rows and transposed into lanes (sim/fast/transpose4_avx2.h); what a
// lane changes is transposed back into rows and stored, only for the lanes that the reference
// would change.
#include "sim/fast/contact_sweeps.h"

#include <atomic>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include "sim/fast/transpose4_avx2.h"
#endif

namespace partsim::fast {

namespace {
std::atomic<bool> referenceSweepsOnly{false};  // useReferenceContactSweeps (tests)
}

void useReferenceContactSweeps(bool on) { referenceSweepsOnly.store(on); }

void fillProjectRows(const ContactRow* c, std::size_t b, std::size_t e, const SweepBodies& w,
                     ProjectRow* rows) {
  for (std::size_t q = b; q < e; ++q) {
    ProjectRow& r = rows[q];
    r.i = c[q].i;
    r.j = c[q].j;
    for (int d = 0; d < 3; ++d) r.n[d] = c[q].n[d];
    r.plane = c[q].i >= w.staticBase ? w.plane[q * w.planeStride] : 0.0;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)

bool contactSweepsAvailable() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2 && !referenceSweepsOnly.load(std::memory_order_relaxed);
}

namespace sweeps {  // a named namespace: the unity build joins this file with others

using avx2::transpose4;

// (a0 b0 + a1 b1) + a2 b2, lane by lane: the reference's dot().
__attribute__((target("avx2"))) inline __m256d dot3(const __m256d* a, const __m256d* b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                       _mm256_mul_pd(a[2], b[2]));
}

// All ones in lane k where on[k].
__attribute__((target("avx2"))) inline __m256d laneMask(const bool on[4]) {
  return _mm256_castsi256_pd(_mm256_setr_epi64x(-std::int64_t{on[0]}, -std::int64_t{on[1]},
                                                -std::int64_t{on[2]}, -std::int64_t{on[3]}));
}

// v[0 .. 4) in lanes 0 .. 3, from the scalars (not one vector load of four scalar stores,
// which the CPU cannot forward from its store buffer).
__attribute__((target("avx2"))) inline __m256d lanes(const double v[4]) {
  return _mm256_setr_pd(v[0], v[1], v[2], v[3]);
}

// The four doubles of a 32-byte record (its first member's address).
__attribute__((target("avx2"))) inline __m256d row(const void* record) {
  return _mm256_loadu_pd(static_cast<const double*>(record));
}
__attribute__((target("avx2"))) inline void storeRow(void* record, __m256d r) {
  _mm256_storeu_pd(static_cast<double*>(record), r);
}

// How many contacts ahead of the one being done the next ones' bodies are fetched into the
// cache (prefetched: no effect on the results).
constexpr std::size_t kAhead = 8;

// Fetches the bodies of contacts r[0 .. 4) into the cache (a record of 32 bytes may span two
// cache lines), and the contacts r[kAhead .. kAhead + 4).
template <class Row, class Record>
__attribute__((target("avx2"))) inline void prefetchBodies(const Row* r, const Record* bodies,
                                                           std::uint32_t staticBase) {
  const auto fetch = [](const Record* record) {
    _mm_prefetch(reinterpret_cast<const char*>(record), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(record) + sizeof(Record) - 1, _MM_HINT_T0);
  };
  for (int k = 0; k < 4; ++k) {
    fetch(&bodies[r[k].j]);
    if (r[k].i < staticBase) fetch(&bodies[r[k].i]);
  }
  // The contacts whose bodies the next call fetches.
  for (std::size_t at = 0; at < 4 * sizeof(Row) + 64; at += 64)
    _mm_prefetch(reinterpret_cast<const char*>(r + kAhead) + at, _MM_HINT_T0);
}

}  // namespace sweeps

// Lane by lane ParticleContacts::solveContact: u = v_j − v_i (a collider: v_i = 0, as the
// reference's v_j − 0.0), the normal update λ_n' = max(0, λ_n + m (target − u_n)), the
// friction λ_t' = λ_t − m (u' − (u'·n) n) clamped to |λ_t'| <= μ λ_n', and the impulse
// p = (λ_n' − λ_n) n + (λ_t' − λ_t) onto the bodies. A lane whose λ_n is 0 and whose u_n
// already meets the target is left as it was (the reference's early return).
__attribute__((target("avx2"))) std::size_t solveContactsAvx2(ContactRow* c, std::size_t b,
                                                              std::size_t e, const SweepBodies& w,
                                                              double h) {
  using namespace sweeps;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d sign = _mm256_set1_pd(-0.0), vh = _mm256_set1_pd(h);
  std::size_t q = b;
  for (; q + 4 <= e; q += 4) {
    ContactRow* r = c + q;
    if (q + 2 * kAhead + 4 <= e) prefetchBodies(r + kAhead, w.motion, w.staticBase);
    ContactMotion *J[4], *I[4];
    bool collider[4];
    double mu[4];
    __m256d a[4], l[4], vj[4], vi[4];  // rows, then lanes: (n, gap), (λ_n, λ_t), (v, w)
    for (int k = 0; k < 4; ++k) {
      collider[k] = r[k].i >= w.staticBase;
      J[k] = &w.motion[r[k].j];
      I[k] = collider[k] ? nullptr : &w.motion[r[k].i];
      mu[k] = collider[k] ? w.staticFriction[r[k].i - w.staticBase] : w.pairFriction;
      a[k] = row(r[k].n);
      l[k] = row(&r[k].lambdaN);
      vj[k] = row(J[k]);
      vi[k] = I[k] ? row(I[k]) : zero;
    }
    transpose4(a);
    transpose4(l);
    transpose4(vj);
    transpose4(vi);
    __m256d u[3];
    for (int d = 0; d < 3; ++d) u[d] = _mm256_sub_pd(vj[d], vi[d]);
    // target = −max(gap, 0)/h; max(0, gap) in this order gives std::max(gap, 0.0)'s bits
    // (gap itself where it is −0 or NaN).
    const __m256d target = _mm256_div_pd(_mm256_xor_pd(_mm256_max_pd(zero, a[3]), sign), vh);
    const __m256d un = dot3(u, a);
    const int rest = _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(l[0], zero, _CMP_EQ_OQ),
                                                      _mm256_cmp_pd(un, target, _CMP_GE_OQ)));
    if (rest == 0xF) continue;
    // m = 1/(w_i + w_j), a collider's 1/w_j.
    const __m256d m = _mm256_div_pd(
        one, _mm256_blendv_pd(_mm256_add_pd(vi[3], vj[3]), vj[3], laneMask(collider)));
    const __m256d lambda =
        _mm256_max_pd(_mm256_add_pd(l[0], _mm256_mul_pd(m, _mm256_sub_pd(target, un))), zero);
    const __m256d dn = _mm256_sub_pd(lambda, l[0]), dnm = _mm256_div_pd(dn, m);
    __m256d p[3];
    for (int d = 0; d < 3; ++d) {
      p[d] = _mm256_mul_pd(dn, a[d]);
      u[d] = _mm256_add_pd(u[d], _mm256_mul_pd(dnm, a[d]));
    }
    const __m256d un2 = dot3(u, a);
    __m256d lt[4];  // rows to be: λ_n', λ_t'
    lt[0] = lambda;
    for (int d = 0; d < 3; ++d)
      lt[d + 1] =
          _mm256_sub_pd(l[d + 1], _mm256_mul_pd(m, _mm256_sub_pd(u[d], _mm256_mul_pd(un2, a[d]))));
    const __m256d lt2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(zero, _mm256_mul_pd(lt[1], lt[1])),
                                    _mm256_mul_pd(lt[2], lt[2])),
                      _mm256_mul_pd(lt[3], lt[3]));
    const __m256d limit = _mm256_mul_pd(lanes(mu), lambda);
    const __m256d clamp = _mm256_cmp_pd(lt2, _mm256_mul_pd(limit, limit), _CMP_GT_OQ);
    const __m256d scale = _mm256_div_pd(limit, _mm256_sqrt_pd(lt2));
    for (int d = 0; d < 3; ++d) {
      lt[d + 1] = _mm256_blendv_pd(lt[d + 1], _mm256_mul_pd(lt[d + 1], scale), clamp);
      p[d] = _mm256_add_pd(p[d], _mm256_sub_pd(lt[d + 1], l[d + 1]));
      vj[d] = _mm256_add_pd(vj[d], _mm256_mul_pd(vj[3], p[d]));
      vi[d] = _mm256_sub_pd(vi[d], _mm256_mul_pd(vi[3], p[d]));
    }
    transpose4(lt);
    transpose4(vj);
    transpose4(vi);
    for (int k = 0; k < 4; ++k) {
      if (rest >> k & 1) continue;
      storeRow(&r[k].lambdaN, lt[k]);
      storeRow(J[k], vj[k]);
      if (I[k]) storeRow(I[k], vi[k]);
    }
  }
  return q;
}

// Lane by lane the warm start of ParticleContacts::contactPass: the gap after the impacts'
// shifts, ((gap + n_0 s_0) + n_1 s_1) + n_2 s_2 with s = shift_j − shift_i (a collider:
// shift_j − 0.0, as the reference), and p = λ_n n + λ_t onto the bodies. The reference writes
// every contact's gap and bodies' velocities (even v + 0 · p, which turns −0 into +0), so
// every lane is stored.
__attribute__((target("avx2"))) std::size_t warmStartAvx2(ContactRow* c, std::size_t b,
                                                          std::size_t e, const SweepBodies& w,
                                                          const double* shift,
                                                          std::size_t shiftStride) {
  using namespace sweeps;
  const __m256d zero = _mm256_setzero_pd();
  std::size_t q = b;
  for (; q + 4 <= e; q += 4) {
    ContactRow* r = c + q;
    if (q + 2 * kAhead + 4 <= e) prefetchBodies(r + kAhead, w.motion, w.staticBase);
    ContactMotion *J[4], *I[4];
    __m256d a[4], l[4], sj[4], si[4], vj[4], vi[4];  // rows, then lanes
    for (int k = 0; k < 4; ++k) {
      const bool collider = r[k].i >= w.staticBase;
      J[k] = &w.motion[r[k].j];
      I[k] = collider ? nullptr : &w.motion[r[k].i];
      a[k] = row(r[k].n);
      l[k] = row(&r[k].lambdaN);
      sj[k] = row(shift + std::size_t{r[k].j} * shiftStride);  // (shift, the record's next)
      si[k] = collider ? zero : row(shift + std::size_t{r[k].i} * shiftStride);
      vj[k] = row(J[k]);
      vi[k] = I[k] ? row(I[k]) : zero;
    }
    transpose4(a);
    transpose4(l);
    transpose4(sj);
    transpose4(si);
    transpose4(vj);
    transpose4(vi);
    for (int d = 0; d < 3; ++d) {
      a[3] = _mm256_add_pd(a[3], _mm256_mul_pd(a[d], _mm256_sub_pd(sj[d], si[d])));
      const __m256d p = _mm256_add_pd(_mm256_mul_pd(l[0], a[d]), l[d + 1]);
      vj[d] = _mm256_add_pd(vj[d], _mm256_mul_pd(vj[3], p));
      vi[d] = _mm256_sub_pd(vi[d], _mm256_mul_pd(vi[3], p));
    }
    transpose4(a);
    transpose4(vj);
    transpose4(vi);
    for (int k = 0; k < 4; ++k) {
      storeRow(r[k].n, a[k]);
      storeRow(J[k], vj[k]);
      if (I[k]) storeRow(I[k], vi[k]);
    }
  }
  return q;
}

// Lane by lane ParticleContacts::collide: u = v_j − v_i, a lane bounces unless toi > 1,
// u_n >= 0 or −e u_n < restSpeed (a NaN bounces, as in the reference's tests); P_n = −(1 + e)
// u_n m, P_t = min(|u_t| m, μ P_n) against u_t, p = P_n n − (P_t/|u_t|) u_t (0 where |u_t| = 0),
// onto the velocities; t = std::max({toi, τ_j, τ_i}) (the first of equals, a collider's τ_i =
// 0), shift_j −= t h w_j p, shift_i += t h w_i p, τ = t. Only the lanes that bounce are stored.
__attribute__((target("avx2"))) std::size_t collideAvx2(const ContactRow* c, std::size_t b,
                                                        std::size_t e, const SweepBodies& w,
                                                        const ImpactRecords& m, double h,
                                                        double restSpeed, long long& hits) {
  using namespace sweeps;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d sign = _mm256_set1_pd(-0.0), vh = _mm256_set1_pd(h);
  const __m256d rest = _mm256_set1_pd(restSpeed);
  long long count = 0;
  std::size_t q = b;
  for (; q + 4 <= e; q += 4) {
    const ContactRow* r = c + q;
    if (q + 2 * kAhead + 4 <= e) prefetchBodies(r + kAhead, w.motion, w.staticBase);
    ContactMotion *J[4], *I[4];
    bool collider[4];
    double toi[4], res[4];
    __m256d n[4], vj[4], vi[4];  // rows, then lanes: (n, gap), (v, w)
    for (int k = 0; k < 4; ++k) {
      collider[k] = r[k].i >= w.staticBase;
      J[k] = &w.motion[r[k].j];
      I[k] = collider[k] ? nullptr : &w.motion[r[k].i];
      toi[k] = m.toi[(q + k) * m.infoStride];
      res[k] = m.e[(q + k) * m.infoStride];
      n[k] = row(r[k].n);
      vj[k] = row(J[k]);
      vi[k] = I[k] ? row(I[k]) : zero;
    }
    transpose4(n);
    transpose4(vj);
    transpose4(vi);
    __m256d u[3];
    for (int d = 0; d < 3; ++d) u[d] = _mm256_sub_pd(vj[d], vi[d]);
    const __m256d un = dot3(u, n), vToi = lanes(toi), vE = lanes(res);
    const __m256d bounce = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(vToi, one, _CMP_NGT_UQ), _mm256_cmp_pd(un, zero, _CMP_NGE_UQ)),
        _mm256_cmp_pd(_mm256_mul_pd(_mm256_xor_pd(vE, sign), un), rest, _CMP_NLT_UQ));
    const int bounces = _mm256_movemask_pd(bounce);
    if (bounces == 0) continue;
    double mu[4], tauJ[4], tauI[4];
    for (int k = 0; k < 4; ++k) {
      mu[k] = collider[k] ? w.staticFriction[r[k].i - w.staticBase] : w.pairFriction;
      tauJ[k] = m.tau[std::size_t{r[k].j} * m.bodyStride];
      tauI[k] = collider[k] ? 0.0 : m.tau[std::size_t{r[k].i} * m.bodyStride];
    }
    const __m256d mass = _mm256_div_pd(
        one, _mm256_blendv_pd(_mm256_add_pd(vi[3], vj[3]), vj[3], laneMask(collider)));
    const __m256d pn =
        _mm256_mul_pd(_mm256_mul_pd(_mm256_xor_pd(_mm256_add_pd(one, vE), sign), un), mass);
    __m256d ut[3];
    for (int d = 0; d < 3; ++d) ut[d] = _mm256_sub_pd(u[d], _mm256_mul_pd(un, n[d]));
    const __m256d utLen = _mm256_sqrt_pd(dot3(ut, ut));
    // std::min(stick, μ P_n): (μ P_n < stick) ? μ P_n : stick.
    const __m256d pt = _mm256_min_pd(_mm256_mul_pd(lanes(mu), pn), _mm256_mul_pd(utLen, mass));
    const __m256d along =
        _mm256_blendv_pd(zero, _mm256_div_pd(pt, utLen), _mm256_cmp_pd(utLen, zero, _CMP_GT_OQ));
    // t: the reference's first largest of (toi, τ_j, τ_i); max(x, t) is (x > t) ? x : t.
    const __m256d t = _mm256_max_pd(lanes(tauI), _mm256_max_pd(lanes(tauJ), vToi));
    const __m256d th = _mm256_mul_pd(t, vh);
    const __m256d thj = _mm256_mul_pd(th, vj[3]), thi = _mm256_mul_pd(th, vi[3]);
    __m256d sj[4], si[4];
    for (int k = 0; k < 4; ++k) {
      sj[k] = row(m.shift + std::size_t{r[k].j} * m.bodyStride);
      si[k] = collider[k] ? zero : row(m.shift + std::size_t{r[k].i} * m.bodyStride);
    }
    transpose4(sj);
    transpose4(si);
    for (int d = 0; d < 3; ++d) {
      const __m256d p = _mm256_sub_pd(_mm256_mul_pd(pn, n[d]), _mm256_mul_pd(along, ut[d]));
      vj[d] = _mm256_add_pd(vj[d], _mm256_mul_pd(vj[3], p));
      vi[d] = _mm256_sub_pd(vi[d], _mm256_mul_pd(vi[3], p));
      sj[d] = _mm256_sub_pd(sj[d], _mm256_mul_pd(thj, p));
      si[d] = _mm256_add_pd(si[d], _mm256_mul_pd(thi, p));
    }
    transpose4(vj);
    transpose4(vi);
    transpose4(sj);
    transpose4(si);
    double tk[4];
    _mm256_storeu_pd(tk, t);
    for (int k = 0; k < 4; ++k) {
      if (!(bounces >> k & 1)) continue;
      ++count;
      storeRow(J[k], vj[k]);
      storeRow(m.shift + std::size_t{r[k].j} * m.bodyStride, sj[k]);
      m.tau[std::size_t{r[k].j} * m.bodyStride] = tk[k];
      if (!I[k]) continue;
      storeRow(I[k], vi[k]);
      storeRow(m.shift + std::size_t{r[k].i} * m.bodyStride, si[k]);
      m.tau[std::size_t{r[k].i} * m.bodyStride] = tk[k];
    }
  }
  hits += count;
  return q;
}

// Lane by lane ParticleContacts::project. A collider: C = n·x_j − plane − r_j, x_j −= C n where
// C < −2 overlap r_j. A pair: d = x_j − x_i, |d| = len, C = len − R, along d/len (along n where
// len <= coincident·R), each moved by its share w/(w_i + w_j) of −C, where len² < ((1 −
// overlap) R)². Both are computed in every lane and the lane's kind picks one.
__attribute__((target("avx2"))) std::size_t projectContactsAvx2(const ProjectRow* c, std::size_t b,
                                                                std::size_t e, const SweepBodies& w,
                                                                long long& moved) {
  using namespace sweeps;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d surfaceSlack = _mm256_set1_pd(-w.overlap * 2.0);
  const __m256d pairLeast = _mm256_set1_pd(1.0 - w.overlap);
  const __m256d coincident = _mm256_set1_pd(w.coincident);
  long long count = 0;  // the lanes that moved a particle
  std::size_t q = b;
  for (; q + 4 <= e; q += 4) {
    const ProjectRow* r = c + q;
    if (q + 2 * kAhead + 4 <= e) prefetchBodies(r + kAhead, w.shape, w.staticBase);
    ContactShape *J[4], *I[4];
    bool collider[4];
    double wj[4], wi[4];
    __m256d n[4], xj[4], xi[4];  // rows, then lanes: (n, plane), (x_j, r_j), (x_i, r_i)
    for (int k = 0; k < 4; ++k) {
      collider[k] = r[k].i >= w.staticBase;
      J[k] = &w.shape[r[k].j];
      I[k] = collider[k] ? nullptr : &w.shape[r[k].i];
      n[k] = row(r[k].n);
      xj[k] = row(J[k]);
      xi[k] = I[k] ? row(I[k]) : zero;
    }
    transpose4(n);
    transpose4(xj);
    transpose4(xi);
    const __m256d isCollider = laneMask(collider);
    // A collider's lanes: off the tangent plane.
    const __m256d cs = _mm256_sub_pd(_mm256_sub_pd(dot3(n, xj), n[3]), xj[3]);
    const __m256d surfaceMoves = _mm256_cmp_pd(cs, _mm256_mul_pd(surfaceSlack, xj[3]), _CMP_NGE_UQ);
    // A pair's lanes: apart along the line of centres.
    __m256d d[3];
    for (int k = 0; k < 3; ++k) d[k] = _mm256_sub_pd(xj[k], xi[k]);
    const __m256d R = _mm256_add_pd(xi[3], xj[3]), len2 = dot3(d, d);
    const __m256d least = _mm256_mul_pd(pairLeast, R);
    const __m256d pairMoves = _mm256_cmp_pd(len2, _mm256_mul_pd(least, least), _CMP_NGE_UQ);
    const __m256d movesMask = _mm256_blendv_pd(pairMoves, surfaceMoves, isCollider);
    const int moves = _mm256_movemask_pd(movesMask);
    if (moves == 0) continue;
    for (int k = 0; k < 4; ++k) {  // the masses only where something moves
      wj[k] = w.motion[r[k].j].invMass;
      wi[k] = collider[k] ? 0.0 : w.motion[r[k].i].invMass;
    }
    const __m256d len = _mm256_sqrt_pd(len2), C = _mm256_sub_pd(len, R);
    const __m256d alongD = _mm256_cmp_pd(len, _mm256_mul_pd(coincident, R), _CMP_GT_OQ);
    const __m256d wJ = lanes(wj), wI = lanes(wi);
    const __m256d move =
        _mm256_mul_pd(_mm256_xor_pd(C, sign), _mm256_div_pd(one, _mm256_add_pd(wI, wJ)));
    const __m256d moveJ = _mm256_mul_pd(move, wJ), moveI = _mm256_mul_pd(move, wI);
    for (int k = 0; k < 3; ++k) {
      const __m256d dir = _mm256_blendv_pd(n[k], _mm256_div_pd(d[k], len), alongD);
      const __m256d pairJ = _mm256_add_pd(xj[k], _mm256_mul_pd(moveJ, dir));
      const __m256d surfaceJ = _mm256_sub_pd(xj[k], _mm256_mul_pd(cs, n[k]));
      xj[k] = _mm256_blendv_pd(pairJ, surfaceJ, isCollider);
      xi[k] = _mm256_sub_pd(xi[k], _mm256_mul_pd(moveI, dir));
    }
    transpose4(xj);
    transpose4(xi);
    for (int k = 0; k < 4; ++k) {
      if (!(moves >> k & 1)) continue;
      ++count;
      storeRow(J[k], xj[k]);
      if (I[k]) storeRow(I[k], xi[k]);
    }
  }
  moved += count;
  return q;
}

#else

bool contactSweepsAvailable() { return false; }
std::size_t solveContactsAvx2(ContactRow*, std::size_t b, std::size_t, const SweepBodies&, double) {
  return b;
}
std::size_t projectContactsAvx2(const ProjectRow*, std::size_t b, std::size_t, const SweepBodies&,
                                long long&) {
  return b;
}
std::size_t collideAvx2(const ContactRow*, std::size_t b, std::size_t, const SweepBodies&,
                        const ImpactRecords&, double, double, long long&) {
  return b;
}
std::size_t warmStartAvx2(ContactRow*, std::size_t b, std::size_t, const SweepBodies&,
                          const double*, std::size_t) {
  return b;
}

#endif

}  // namespace partsim::fast
