// Harmonic spring bond (SPEC 2.2): U = (k/2)(|r| - l0)^2, acting in tension and
// compression. Same derivatives as the contact (Central.hpp) with U' = k(|r| - l0):
// a stretched spring has positive tension and stiffens the transverse direction.
#pragma once

#include <cmath>

#include "marginal/interactions/Central.hpp"

namespace marginal {

struct Spring {
    double k = 1.0;
    double restLength = 1.0;

    template <int D>
    void evaluate(const Vec<D>& r, bool prestress, PairDerivatives<D>& out) const {
        const double dist = r.norm();
        const double ext = dist - restLength;
        centralDerivatives<D>(r, dist, 0.5 * k * ext * ext, k * ext, k, prestress, out);
    }
};

}  // namespace marginal
