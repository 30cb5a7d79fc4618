// The prototypical interaction: a harmonic repulsive contact between soft spheres
// (SPEC 2.1; thesis eqs. 2.1-2.2 and 2.25).
//
// Two spheres i, j with radii R_i, R_j and separation r = r_j - r_i (minimum image)
// overlap by delta = R_i + R_j - |r|. They interact only while they overlap:
//
//     U(r) = (k/2) delta^2      for delta > 0,      U = 0 otherwise.
//
// Everything the rest of the code needs follows from U(|r|) (see Central.hpp):
//   gradient  dU/dr = -k delta n                    (n = r/|r|)
//   force     F_ij = -dU/dr = k delta n = f n,  f = k delta > 0: the force i exerts on j
//   Hessian   d2U/dr2 = k n n^T - (k delta / |r|) (1 - n n^T)
// The second Hessian term is negative for a compressed contact: pre-stress softens the
// transverse direction (thesis 2.25 is this expression written out for D = 2:
// k [1 - ((R_i+R_j)/r^3) (y^2, -xy; -xy, x^2)] + ... after collecting terms).
// "Without pre-stress" keeps k n n^T only: each contact becomes a spring at its current
// length (SPEC 1).
//
// Stress (SPEC 1, tension positive): a contact contributes -(1/V) r F_ij^T
// = -(1/V) k delta r n^T, negative for compression, so a jammed packing has p > 0.
//
// The evaluator is a small value type: no loops, no allocation. The loop over contacts
// is written once (PackingEnergy for forces, linear/HessianAssembly for Hessians).
#pragma once

#include <cmath>

#include "marginal/interactions/Central.hpp"

namespace marginal {

struct HarmonicContact {
    double k = 1.0;  ///< contact stiffness (units: k = 1)

    /// Overlap test and derivatives. `contactDistance` = R_i + R_j.
    /// Returns false (and leaves `out` untouched) when the spheres do not overlap.
    template <int D>
    bool evaluate(const Vec<D>& r, double contactDistance, bool prestress,
                  PairDerivatives<D>& out) const {
        const double d2 = r.squaredNorm();
        if (d2 >= contactDistance * contactDistance) return false;
        const double dist = std::sqrt(d2);
        const double delta = contactDistance - dist;
        // U = (k/2) delta^2, U' = dU/d|r| = -k delta, U'' = k.
        centralDerivatives<D>(r, dist, 0.5 * k * delta * delta, -k * delta, k, prestress, out);
        return true;
    }

    /// Energy and scalar force only (the hot path of FIRE): returns delta > 0 if in contact.
    static double overlap(double dist, double contactDistance) { return contactDistance - dist; }
};

}  // namespace marginal
