// Common vector and matrix types. Conventions (docs/conventions.md):
//   positions [D, N] (column i is particle i), cell h [D, D] (columns = lattice vectors),
//   flat DOF vectors are positions.reshaped() = (x0, y0, x1, y1, ...).
#pragma once

#include <Eigen/Core>

namespace marginal {

using Index = Eigen::Index;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
template <int D> using Vec = Eigen::Matrix<double, D, 1>;
template <int D> using Mat = Eigen::Matrix<double, D, D>;
template <int D> using Points = Eigen::Matrix<double, D, Eigen::Dynamic>;

/// Number of independent components of a symmetric D x D tensor (Voigt length).
template <int D> inline constexpr int kVoigt = D * (D + 1) / 2;

}  // namespace marginal
