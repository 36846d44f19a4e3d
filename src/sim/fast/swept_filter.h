// swept_filter.h — the particle contacts' detection (sim/particle_contacts.h) on a run of grid
// candidates at once: of the bodies q in [begin, end), those that a body ("the probe") must
// pass to its pair test (ParticleContacts::pairContact), because they
//   1. lie within its reach, |x_q − x|² <= reach² (computed as the reference's reach test),
//      a slow candidate within the probe's reach for slow ones,
//   2. are partners it looks for (the slow/fast scheme of ParticleContacts::gatherBodies: a
//      slow body looks for slow partners only, a fast one for slow ones and for fast ones at
//      later sorted positions), and
//   3. pass the pair test's swept test at the contact distance D = (1 + margin)(r + r_q): the
//      centres' offset d(s) = d0 + s·dv, d0 = x_q − x, dv = h(v_q − v), comes within D for
//      some s in [0, 1] — |d0|² − D² <= 0, or the first root of |d(s)|² = D² is at s <= 1 —
//      computed with the same operations, in the same order, as the pair test. The pair test
//      has d0 and dv with the opposite sign when the probe is the later body of the pair; a
//      negation is exact and the test uses only their products, so the bits are the same.
// Every candidate the pair test keeps passes all three, and those that pass go through the
// pair test, which decides them as before: the same contacts in the same order. What is left
// to the pair test: the pinned pairs and a cloth's own pairs.
// Two copies: plain C++ (swept_filter.cpp) and AVX2 intrinsics (swept_filter_avx2.cpp: four
// candidates at a time, lane by lane the same operations; no FMA under -ffp-contract=off).
#pragma once

#include <cstddef>
#include <cstdint>

namespace partsim::fast {

// The candidates' data, in the grid's sorted order: four doubles per body in each array.
struct SweptBodies {
  const double* shape;   // x0 (the positions at the step's start) and the radius
  const double* motion;  // the integrator's velocity (and a fourth value, unread)
  const double* rank;    // one per body: +∞ for a slow body; q for a fast one at position q
};

// The body looking for partners, and the step.
struct SweptProbe {
  double x[3], v[3], radius;
  double reach2;      // its reach, squared
  double reach2Slow;  // its reach for slow candidates (rank +∞), squared
  double rankLimit;   // candidates with rank > rankLimit are its partners (kSlowProbe or q)
  double h;           // the step (0: the touching pairs only)
  double nearFactor;  // 1 + margin: the contact distance is nearFactor·(r + r_q)
};
// A slow probe's rankLimit: above every sorted position, below +∞ (slow partners only).
inline constexpr double kSlowProbe = 0x1p62;

// Consecutive sorted positions [begin, end) of the grid (ContactGrid::forEachRunFrom).
struct Run {
  std::uint32_t begin, end;
};
// The most candidates in one call (the runs' lengths summed).
inline constexpr std::size_t kSweptBatch = 256;

// Writes the passing candidates of runs[0 .. count) (at most kSweptBatch of them in all), in
// the runs' order, to out (room for kSweptBatch + 4); returns how many. In two passes: the reach
// and the choice of partners over the runs, then the swept test over those that passed.
std::size_t sweptCandidates(const SweptBodies& b, const SweptProbe& p, const Run* runs,
                            std::size_t count, std::uint32_t* out);

namespace detail {
std::size_t sweptCandidatesPortable(const SweptBodies& b, const SweptProbe& p, const Run* runs,
                                    std::size_t count, std::uint32_t* out);
std::size_t sweptCandidatesAvx2(const SweptBodies& b, const SweptProbe& p, const Run* runs,
                                std::size_t count, std::uint32_t* out);
}  // namespace detail

// For tests: the plain C++ copy even where AVX2 runs.
void usePortableSweptFilter(bool on);

}  // namespace partsim::fast
