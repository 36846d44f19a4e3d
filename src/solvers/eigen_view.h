// eigen_view.h — the integrators' buffers as Eigen vectors, without copies, and vector
// assignments run over fixed ranges on the thread pool (core/parallel.h).
// What: view(buffer) is an Eigen::Map over a std::vector<double> or a raw array, so an update
// reads as its equation (`x = x0 + h * k`); perParticle(a, n) the same array as a 3×n matrix
// (column i = particle i), for the updates scaled by a mass per particle.
// Limits: only coefficient-wise expressions keep the bits of the element loops they replace
// (each element's operations in the same order; no reductions: Eigen's dot and sum associate
// by its packet size, so the CG's inner products stay in cg_reductions.h).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "core/parallel.h"

namespace partsim::eig {

inline Eigen::Map<Eigen::VectorXd> view(std::vector<double>& a) {
  return {a.data(), static_cast<Eigen::Index>(a.size())};
}
inline Eigen::Map<const Eigen::VectorXd> view(const std::vector<double>& a) {
  return {a.data(), static_cast<Eigen::Index>(a.size())};
}
inline Eigen::Map<Eigen::VectorXd> view(double* a, std::size_t n) {
  return {a, static_cast<Eigen::Index>(n)};
}
inline Eigen::Map<const Eigen::VectorXd> view(const double* a, std::size_t n) {
  return {a, static_cast<Eigen::Index>(n)};
}

// The 3n doubles of a per-particle quantity (x, v, f of n particles) as a 3×n matrix.
inline Eigen::Map<Eigen::Matrix3Xd> perParticle(double* a, std::size_t n) {
  return {a, 3, static_cast<Eigen::Index>(n)};
}
inline Eigen::Map<const Eigen::Matrix3Xd> perParticle(const double* a, std::size_t n) {
  return {a, 3, static_cast<Eigen::Index>(n)};
}

// body(i, len) over [0, n) in the ranges of parallel::forRange(n, grain): a range's Eigen
// segments are segment(i, len).
template <typename Body>
void forSegments(std::size_t n, std::size_t grain, Body&& body) {
  parallel::forRange(n, grain, [&](std::size_t b, std::size_t e) {
    body(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(e - b));
  });
}

// dst = expr, element by element over ranges in parallel: the same operations on every
// element as the whole-vector assignment.
template <typename Dst, typename Expr>
void assignParallel(Dst&& dst, const Expr& expr, std::size_t grain = parallel::kGrainDoubles) {
  forSegments(static_cast<std::size_t>(dst.size()), grain, [&](Eigen::Index i, Eigen::Index len) {
    dst.segment(i, len) = expr.segment(i, len);
  });
}

}  // namespace partsim::eig
