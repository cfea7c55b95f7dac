// 6 x 6 solves that report an exactly singular matrix as LAPACK's gesv does (numpy.linalg.solve
// raises LinAlgError "Singular matrix" when a pivot of the LU factorization is exactly zero).
#pragma once

#include <Eigen/LU>

#include "types.hpp"

namespace stewart {

// x = A^-1 b by partial-pivoting LU; false (x untouched) if a pivot is exactly zero.
inline bool solve6(const Mat6& A, const Vec6& b, Vec6& x) {
  const Eigen::PartialPivLU<Mat6> lu(A);
  for (int i = 0; i < 6; ++i)
    if (lu.matrixLU()(i, i) == 0.0) return false;
  x = lu.solve(b);
  return true;
}

}  // namespace stewart
