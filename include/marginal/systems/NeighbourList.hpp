// Verlet neighbour list built with cell lists, valid for any cell shape and for
// polydisperse radii (SPEC 3, "contact detection").
//
// Pair (i, j) is listed when |r_ij| < R_i + R_j + skin. The list is *full* (each pair
// appears in the rows of both particles): force and energy loops then write only to the
// row's own particle, which parallelises without atomics and gives bit-identical results
// for any number of threads.
//
// Binning is done in fractional coordinates: along lattice direction a the cell is cut
// into n_a = floor(w_a / (2 R_max + skin)) bins, w_a the perpendicular width, so two
// particles closer than the largest cutoff always sit in neighbouring bins, tilted cell
// or not. Building is O(N).
//
// Rebuild criterion: with A = h h_build^-1 (the affine part of the cell change since the
// build) and d_i = x_i - A x_i,build, a pair that was farther than r_c + skin is now
// farther than r_c as long as 2 max|d_i| + ||A - 1||_F (r_c + skin) < skin. So the list is
// rebuilt only when some particle has moved more than (about) half the skin, or the cell
// changed enough.
//
// Each entry also keeps its periodic image: the lattice vector n (integer coordinates)
// with r_ij = x_j - x_i + h n the minimum image at the build. While the list is valid an
// overlapping pair keeps that image (any other image is farther than the cutoff, because
// the interaction range is below half the cell width), so the force loop adds the cached
// shift h n instead of rounding fractional coordinates for every pair.
#pragma once

#include <algorithm>
#include <vector>

#include "marginal/core/Cell.hpp"

namespace marginal {

template <int D>
class NeighbourList {
public:
    explicit NeighbourList(double skin = 0.3) : m_skin(skin) {
        MARGINAL_CHECK(skin > 0.0, "neighbour skin must be positive (got {})", skin);
    }

    /// Rebuild if needed; returns true when a rebuild happened.
    bool update(const Cell<D>& cell, const Points<D>& x, const VecX& radii) {
        if (!m_built || x.cols() != m_xBuild.cols() || needsRebuild(cell, x)) {
            build(cell, x, radii);
            return true;
        }
        return false;
    }

    /// Force a rebuild now.
    void build(const Cell<D>& cell, const Points<D>& x, const VecX& radii);

    /// Row i of the list: neighbours()[offsets()[i] .. offsets()[i+1]).
    const std::vector<Index>& offsets() const { return m_offsets; }
    const std::vector<Index>& neighbours() const { return m_neighbours; }
    /// Per entry, the shift h n to add to x_j - x_i (h the given, current cell matrix).
    const std::vector<Vec<D>>& shifts(const Cell<D>& cell) {
        if (!m_shiftsValid || cell.matrix() != m_hShift) {
            m_shifts.resize(m_images.size());
            const Mat<D> h = cell.matrix();
            for (std::size_t q = 0; q < m_images.size(); ++q) m_shifts[q] = h * m_images[q];
            m_hShift = h;
            m_shiftsValid = true;
        }
        return m_shifts;
    }
    Index rebuilds() const { return m_rebuilds; }
    double skin() const { return m_skin; }
    void invalidate() { m_built = false; }

private:
    bool needsRebuild(const Cell<D>& cell, const Points<D>& x) const {
        const Mat<D> A = cell.matrix() * m_hBuildInv;
        const double affine = (A - Mat<D>::Identity()).norm() * (m_rcMax + m_skin);
        if (affine >= m_skin) return true;
        double dmax2 = 0.0;
        const Index n = x.cols();
        for (Index i = 0; i < n; ++i) {
            const Vec<D> d = x.col(i) - A * m_xBuild.col(i);
            dmax2 = std::max(dmax2, d.squaredNorm());
        }
        return 2.0 * std::sqrt(dmax2) + affine >= m_skin;
    }

    double m_skin;
    bool m_built = false;
    double m_rcMax = 0.0;
    Points<D> m_xBuild;
    Mat<D> m_hBuildInv;
    std::vector<Index> m_offsets, m_neighbours;
    std::vector<Vec<D>> m_images, m_shifts;  // integer lattice coordinates n; h n for m_hShift
    Mat<D> m_hShift;
    bool m_shiftsValid = false;
    Index m_rebuilds = 0;
};

template <int D>
void NeighbourList<D>::build(const Cell<D>& cell, const Points<D>& x, const VecX& radii) {
    const Index n = x.cols();
    MARGINAL_CHECK(radii.size() == n, "radii [{}] do not match positions [{}]", radii.size(), n);
    const double rmax = n > 0 ? radii.maxCoeff() : 0.0;
    m_rcMax = 2.0 * rmax;
    const double range = m_rcMax + m_skin;
    MARGINAL_CHECK(range < 0.5 * cell.minWidth(),
                   "cell too small: the interaction range 2 R_max + skin = {} must be less than "
                   "half the cell width {} (use more particles)",
                   range, cell.minWidth());

    // Bin counts per lattice direction and the bin of every particle.
    std::array<Index, D> nb{};
    Index nbins = 1;
    for (int a = 0; a < D; ++a) {
        nb[a] = std::max<Index>(1, static_cast<Index>(std::floor(cell.width(a) / range)));
        nbins *= nb[a];
    }
    std::vector<Index> binOf(n), binStart(nbins + 1, 0), binItems(n);
    std::vector<std::array<Index, D>> coord(n);
    for (Index i = 0; i < n; ++i) {
        const Vec<D> s = cell.wrappedFractional(x.col(i));
        Index b = 0;
        for (int a = D - 1; a >= 0; --a) {
            coord[i][a] = std::min<Index>(nb[a] - 1, static_cast<Index>(s[a] * nb[a]));
            b = b * nb[a] + coord[i][a];
        }
        binOf[i] = b;
        ++binStart[b + 1];
    }
    for (Index b = 0; b < nbins; ++b) binStart[b + 1] += binStart[b];
    {
        std::vector<Index> fill(binStart.begin(), binStart.end() - 1);
        for (Index i = 0; i < n; ++i) binItems[fill[binOf[i]]++] = i;  // ascending within a bin
    }

    // Distinct neighbour-bin offsets per direction (fewer than 3 bins: no duplicates).
    std::array<std::vector<Index>, D> shifts;
    for (int a = 0; a < D; ++a) {
        if (nb[a] >= 3) shifts[a] = {-1, 0, 1};
        else if (nb[a] == 2) shifts[a] = {0, 1};
        else shifts[a] = {0};
    }

    auto visit = [&](Index i, auto&& emit) {
        std::array<Index, D> k{};
        // iterate over the Cartesian product of shifts
        std::array<std::size_t, D> idx{};
        while (true) {
            Index b = 0;
            for (int a = D - 1; a >= 0; --a) {
                k[a] = (coord[i][a] + shifts[a][idx[a]] + nb[a]) % nb[a];
                b = b * nb[a] + k[a];
            }
            for (Index q = binStart[b]; q < binStart[b + 1]; ++q) {
                const Index j = binItems[q];
                if (j == i) continue;
                const Vec<D> r = cell.minimumImage(x.col(j) - x.col(i));
                const double cut = radii[i] + radii[j] + m_skin;
                if (r.squaredNorm() < cut * cut) emit(j);
            }
            int a = 0;
            for (; a < D; ++a) {
                if (++idx[a] < shifts[a].size()) break;
                idx[a] = 0;
            }
            if (a == D) break;
        }
    };

    m_offsets.assign(n + 1, 0);
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < n; ++i) {
        Index c = 0;
        visit(i, [&](Index) { ++c; });
        m_offsets[i + 1] = c;
    }
    for (Index i = 0; i < n; ++i) m_offsets[i + 1] += m_offsets[i];
    m_neighbours.resize(m_offsets[n]);
    m_images.resize(m_offsets[n]);
    const Mat<D> hinv = cell.inverse();
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < n; ++i) {
        Index p = m_offsets[i];
        visit(i, [&](Index j) { m_neighbours[p++] = j; });
        std::sort(m_neighbours.begin() + m_offsets[i], m_neighbours.begin() + m_offsets[i + 1]);
        for (Index q = m_offsets[i]; q < m_offsets[i + 1]; ++q) {
            const Vec<D> s = hinv * (x.col(m_neighbours[q]) - x.col(i));
            for (int a = 0; a < D; ++a) m_images[q][a] = -std::nearbyint(s[a]);
        }
    }
    m_shiftsValid = false;

    m_xBuild = x;
    m_hBuildInv = cell.inverse();
    m_built = true;
    ++m_rebuilds;
}

}  // namespace marginal
