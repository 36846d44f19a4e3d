// block3.h — the symmetric 3×3 blocks of the implicit step matrix (per particle on its
// diagonal, per spring between two particles) as Eigen matrices. They are stored packed,
// 6 doubles each in the order xx yy zz xy xz yz (ImplicitSystem::systemDiagonal, SystemEdge);
// unpacked() and packed() convert, copying only (the bits of every entry are kept).
#pragma once

#include <Eigen/Core>

namespace partsim::block3 {

using Packed = Eigen::Matrix<double, 6, 1>;

inline Eigen::Matrix3d unpacked(const double* b) {
  Eigen::Matrix3d m;
  m << b[0], b[3], b[4], b[3], b[1], b[5], b[4], b[5], b[2];
  return m;
}

inline Packed packed(const Eigen::Matrix3d& m) {
  return (Packed() << m(0, 0), m(1, 1), m(2, 2), m(0, 1), m(0, 2), m(1, 2)).finished();
}

// The packed block at b, as a writable 6-vector.
inline Eigen::Map<Packed> at(double* b) { return Eigen::Map<Packed>(b); }

}  // namespace partsim::block3
