// Derivatives of a central pair energy U(|r|) with respect to the relative vector r.
//
// For U = U(r), r = |r|, n = r / r:
//   dU/dr_vec   = U'(r) n
//   d2U/dr_vec2 = U''(r) n n^T + (U'(r) / r) (1 - n n^T)
// The second term is the "pre-stress" (tension) part; dropping it leaves only the
// stiffness along the bond ("without pre-stress", SPEC 1).
#pragma once

#include "marginal/core/Types.hpp"

namespace marginal {

/// Result of a pair evaluation in relative coordinates r = r_j - r_i.
template <int D>
struct PairDerivatives {
    double energy = 0.0;
    Vec<D> gradient = Vec<D>::Zero();  ///< dU/dr (the force on j is -gradient)
    Mat<D> hessian = Mat<D>::Zero();   ///< d2U/dr2
};

template <int D>
inline void centralDerivatives(const Vec<D>& r, double dist, double U, double dU, double d2U,
                               bool prestress, PairDerivatives<D>& out) {
    const Vec<D> n = r / dist;
    out.energy = U;
    out.gradient = dU * n;
    const Mat<D> nn = n * n.transpose();
    out.hessian = d2U * nn;
    if (prestress) out.hessian += (dU / dist) * (Mat<D>::Identity() - nn);
}

}  // namespace marginal
