// A packing of soft spheres (disks in 2D) in a periodic cell (SPEC 2.1).
//
// Structure-of-arrays storage: positions [D, N] (column i = particle i, so the flat
// DOF vector is (x0, y0, x1, y1, ...)), radii [N]. Units: small diameter d = 1, so the
// standard bidisperse mixture has radii 0.5 and 0.7 (1:1.4).
#pragma once

#include <cmath>
#include <numbers>

#include "marginal/core/Cell.hpp"
#include "marginal/core/Rng.hpp"

namespace marginal {

template <int D>
struct Packing {
    Cell<D> cell;
    Points<D> positions;  ///< [D, N], Cartesian; may lie in any periodic image
    VecX radii;           ///< [N]

    Index size() const { return positions.cols(); }

    /// Volume of a D-sphere of radius R.
    static double sphereVolume(double R) {
        if constexpr (D == 2) return std::numbers::pi * R * R;
        else return 4.0 / 3.0 * std::numbers::pi * R * R * R;
    }

    /// Total particle volume / cell volume (overlaps not subtracted).
    double packingFraction() const {
        double vp = 0.0;
        for (Index i = 0; i < size(); ++i) vp += sphereVolume(radii[i]);
        return vp / cell.volume();
    }

    /// Map cell and positions affinely by F (x <- F x, h <- F h).
    void affineDeform(const Mat<D>& F) {
        cell.deform(F);
        positions = F * positions;
    }

    /// Scale the cell isotropically so that the packing fraction becomes phi.
    void setPackingFraction(double phi) {
        const double s = std::pow(packingFraction() / phi, 1.0 / D);
        affineDeform(Mat<D>::Identity() * s);
    }

    /// Wrap every position into the primary cell.
    void wrapPositions() {
        for (Index i = 0; i < size(); ++i) positions.col(i) = cell.wrap(positions.col(i));
    }
};

/// The standard bidisperse mixture: the first N/2 particles (rounded down) have radius
/// 0.5, the others 0.7; uniform random positions in a cubic cell at packing fraction phi.
/// Random numbers come from Rng(seed, stream 1) so that the layout is platform-independent.
template <int D>
Packing<D> randomBidisperse(Index n, double phi, std::uint64_t seed) {
    MARGINAL_CHECK(n >= 2, "--n must be at least 2 (got {})", n);
    MARGINAL_CHECK(phi > 0.0 && std::isfinite(phi), "packing fraction must be > 0 (got {})", phi);
    Packing<D> p;
    p.radii.resize(n);
    for (Index i = 0; i < n; ++i) p.radii[i] = (i < n / 2) ? 0.5 : 0.7;
    double vp = 0.0;
    for (Index i = 0; i < n; ++i) vp += Packing<D>::sphereVolume(p.radii[i]);
    const double L = std::pow(vp / phi, 1.0 / D);
    p.cell = Cell<D>::cube(L);
    p.positions.resize(D, n);
    Rng rng(seed, 1);
    for (Index i = 0; i < n; ++i)
        for (int a = 0; a < D; ++a) p.positions(a, i) = rng.uniform() * L;
    return p;
}

}  // namespace marginal
