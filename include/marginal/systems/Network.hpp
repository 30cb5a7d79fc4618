// A spring network in a periodic cell (SPEC 2.2, FORMATS.md "Network").
//
// nodes: positions [D, N]; bonds (i, j, rest length l0, stiffness k, integer image
// offset n) with r_ij = x_j + h n - x_i; optional bending angles (i, j, k, kappa, theta0)
// with vertex j. Energy sum_b (k_b/2)(|r_b| - l0_b)^2 + sum_a (kappa_a/2)(theta_a - theta0_a)^2.
#pragma once

#include <array>
#include <vector>

#include "marginal/core/Cell.hpp"

namespace marginal {

template <int D>
struct Bond {
    Index i = 0, j = 0;
    double restLength = 1.0;
    double stiffness = 1.0;
    Eigen::Matrix<int, D, 1> image = Eigen::Matrix<int, D, 1>::Zero();  ///< cell offset of j
    bool explicitImage = false;  ///< false: minimum image at read time (FORMATS.md)
};

struct Angle {
    Index i = 0, j = 0, k = 0;  ///< vertex j, between bonds j-i and j-k
    double kappa = 0.0;
    double theta0 = 0.0;
};

template <int D>
struct Network {
    Cell<D> cell;
    Points<D> positions;  ///< [D, N]
    std::vector<Bond<D>> bonds;
    std::vector<Angle> angles;

    Index size() const { return positions.cols(); }

    /// Bond vector r_ij = x_j + h n - x_i of bond b (its stored image offset).
    Vec<D> bondVector(const Bond<D>& b) const {
        return positions.col(b.j) + cell.matrix() * b.image.template cast<double>() - positions.col(b.i);
    }

    /// Fix every bond's image offset to the minimum image of the current positions.
    void resolveImages() {
        for (auto& b : bonds) {
            if (b.explicitImage) continue;
            const Vec<D> raw = positions.col(b.j) - positions.col(b.i);
            const Vec<D> s = cell.inverse() * (cell.minimumImage(raw) - raw);
            for (int a = 0; a < D; ++a) b.image[a] = static_cast<int>(std::lround(s[a]));
            b.explicitImage = true;
        }
    }

    void affineDeform(const Mat<D>& F) {
        cell.deform(F);
        positions = F * positions;
    }
};

}  // namespace marginal
