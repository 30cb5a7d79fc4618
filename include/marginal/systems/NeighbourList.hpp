// Verlet neighbour list built with cell lists, valid for any cell shape and for
// polydisperse radii (SPEC 3, "contact detection").
//
// Pair (i, j) is listed when |r_ij| < R_i + R_j + skin. The list is a *half* list: each
// pair once, in structure-of-arrays form, so the force loop computes each pair once over
// contiguous arrays. Rows (the pairs (i, j) listed with particle i first) follow the
// spatial order of the bins (order(): particles bin by bin), so consecutive
// pairs touch nearby particles and the position gathers hit the cache even when the
// particle numbering is spatially random. For the forces it also keeps, per particle, the
// pairs (k, i) with k < i (in list order), so that all pairs of a particle can be visited
// in ascending pair order q: the force on i is then the sum, over its pairs in ascending
// q, of -c_(i,j) or +c_(k,i), c the pair force vector. A serial loop over pairs that adds
// each c to both members (a scatter) visits every particle's pairs in exactly this order,
// so the scatter (one thread) and the per-particle gather after a pair pass (several
// threads, no atomics) give bit-identical results.
//
// Binning is done in fractional coordinates: along lattice direction a the cell is cut
// into n_a = floor(w_a / (2 R_max + skin)) bins, w_a the perpendicular width, so two
// particles closer than the largest cutoff always sit in neighbouring bins, tilted cell
// or not. Building is O(N). The periodic image of a candidate follows from the wrap of
// its bin (no rounding per candidate) where a direction has three or more bins.
//
// Rebuild criterion: with A = h h_build^-1 (the affine part of the cell change since the
// build) and d_i = x_i - A x_i,build, a pair that was farther than r_c + skin is now
// farther than r_c as long as 2 max|d_i| + ||A - 1||_F (r_c + skin) < skin. So the list is
// rebuilt only when some particle has moved more than (about) half the skin, or the cell
// changed enough.
//
// Each pair also keeps its periodic image: the lattice vector n (integer coordinates)
// with r_ij = x_j - x_i + h n the minimum image at the build. While the list is valid an
// overlapping pair keeps that image (any other image is farther than the cutoff, because
// the interaction range is below half the cell width), so the force loop adds the cached
// shift h n instead of rounding fractional coordinates for every pair.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "marginal/core/Cell.hpp"

namespace marginal {

template <int D>
class NeighbourList {
public:
    using Int = std::int32_t;

    explicit NeighbourList(double skin = 0.3) : m_skin(skin) {
        MARGINAL_CHECK(skin > 0.0, "neighbour skin must be positive (got {})", skin);
    }

    /// Rebuild if needed; returns true when a rebuild happened.
    /// Positions [D, N] as a matrix or a map of a flat DOF vector (no copy).
    using PointsRef = Eigen::Ref<const Points<D>>;

    bool update(const Cell<D>& cell, const PointsRef& x, const VecX& radii) {
        if (!m_built || x.cols() != m_xBuild.cols() || needsRebuild(cell, x)) {
            build(cell, x, radii);
            return true;
        }
        return false;
    }

    /// Force a rebuild now.
    void build(const Cell<D>& cell, const PointsRef& x, const VecX& radii);

    /// The half list: pair q = (first()[q], second()[q]), each pair once, in either
    /// order of the indices.
    Index pairCount() const { return static_cast<Index>(m_first.size()); }
    const std::vector<Int>& first() const { return m_first; }
    const std::vector<Int>& second() const { return m_second; }
    /// The particles in the list's (spatial) order: row s belongs to particle order()[s].
    const std::vector<Int>& order() const { return m_order; }
    /// Row s: the pairs (i, j) of particle i = order()[s] as first member, q in
    /// [pairStarts()[s], pairStarts()[s + 1]); its pairs (k, i) as second member, the
    /// pair indices inPairs()[inStarts()[s] .. inStarts()[s + 1]) (ascending q). All
    /// pairs of particle i in ascending q: the in-pairs below pairStarts()[s], the row's
    /// own range, then the remaining in-pairs.
    const std::vector<Index>& pairStarts() const { return m_pairStart; }
    /// (Built on demand, by prepareInPairs(), which must be called, outside any parallel
    /// region, before these are read: only the threaded force gather needs them.)
    const std::vector<Index>& inStarts() const {
        MARGINAL_CHECK(m_inValid, "neighbour list: inStarts() read before prepareInPairs()");
        return m_inStart;
    }
    const std::vector<Int>& inPairs() const {
        MARGINAL_CHECK(m_inValid, "neighbour list: inPairs() read before prepareInPairs()");
        return m_inPairs;
    }
    /// The pairs (k, i) per row of particle i, ascending q: a counting sort of the pairs by
    /// the row of their second member, stable in the pair order. Not thread-safe.
    void prepareInPairs() {
        if (m_inValid) return;
        const Index n = static_cast<Index>(m_order.size());
        const Index np = pairCount();
        std::vector<Index> rowOf(n);
        for (Index row = 0; row < n; ++row) rowOf[m_order[row]] = row;
        m_inStart.assign(n + 1, 0);
        for (Index q = 0; q < np; ++q) ++m_inStart[rowOf[m_second[q]] + 1];
        for (Index row = 0; row < n; ++row) m_inStart[row + 1] += m_inStart[row];
        m_inPairs.resize(np);
        std::vector<Index> fill(m_inStart.begin(), m_inStart.end() - 1);
        for (Index q = 0; q < np; ++q) m_inPairs[fill[rowOf[m_second[q]]]++] = static_cast<Int>(q);
        m_inValid = true;
    }
    /// Per pair and direction a, the shift (h n)_a to add to x_j - x_i (h the given,
    /// current cell matrix): shifts(cell)[a][q].
    const std::array<std::vector<double>, D>& shifts(const Cell<D>& cell) {
        if (!m_shiftsValid || cell.matrix() != m_hShift) {
            const Mat<D> h = cell.matrix();
            const std::size_t np = m_first.size();
            for (int a = 0; a < D; ++a) {
                m_shifts[a].resize(np);
                for (std::size_t q = 0; q < np; ++q) {
                    double v = 0.0;
                    for (int b = 0; b < D; ++b) v += h(a, b) * m_images[b][q];
                    m_shifts[a][q] = v;
                }
            }
            m_hShift = h;
            m_shiftsValid = true;
        }
        return m_shifts;
    }
    Index rebuilds() const { return m_rebuilds; }
    double skin() const { return m_skin; }
    void invalidate() { m_built = false; }

private:
    bool needsRebuild(const Cell<D>& cell, const PointsRef& x) const {
        const Mat<D> A = cell.matrix() * m_hBuildInv;
        const double affine = (A - Mat<D>::Identity()).norm() * (m_rcMax + m_skin);
        if (affine >= m_skin) return true;
        double dmax2 = 0.0;
        const Index n = x.cols();
        if (affine == 0.0) {  // the cell of the build (fixed-cell minimization)
            // a maximum is exact in any order: four independent maxima (one is bound by the
            // latency of the max), in a loop that may be vectorized
            const double* xp = x.data();
            const double* bp = m_xBuild.data();
            auto d2 = [&](Index i) {
                double s2 = 0.0;
                for (int a = 0; a < D; ++a) {
                    const double d = xp[D * i + a] - bp[D * i + a];
                    s2 += d * d;
                }
                return s2;
            };
            auto larger = [](double a, double b) { return a > b ? a : b; };
            std::array<double, 4> m{};
            const Index whole = n - n % 4;
            for (Index i = 0; i < whole; i += 4)
                for (int l = 0; l < 4; ++l) m[l] = larger(m[l], d2(i + l));
            for (Index i = whole; i < n; ++i) m[0] = larger(m[0], d2(i));
            dmax2 = larger(larger(m[0], m[1]), larger(m[2], m[3]));
        } else {
            for (Index i = 0; i < n; ++i) {
                const Vec<D> d = x.col(i) - A * m_xBuild.col(i);
                dmax2 = std::max(dmax2, d.squaredNorm());
            }
        }
        return 2.0 * std::sqrt(dmax2) + affine >= m_skin;
    }

    double m_skin;
    bool m_built = false;
    double m_rcMax = 0.0;
    Points<D> m_xBuild;
    Mat<D> m_hBuildInv;
    std::vector<Int> m_first, m_second, m_inPairs, m_order;
    std::vector<Index> m_pairStart, m_inStart;
    bool m_inValid = false;
    std::array<std::vector<double>, D> m_images, m_shifts;  // integer lattice coordinates n; h n for m_hShift
    Mat<D> m_hShift;
    bool m_shiftsValid = false;
    Index m_rebuilds = 0;

    // Working arrays of build(), kept between builds so that a rebuild allocates nothing
    // once the sizes have settled (a FIRE run rebuilds the list a few hundred times).
    struct Entry {
        Int j;
        std::array<double, D> image;
    };
    struct Scratch {
        Points<D> s, w, sb, xb, wb;
        VecX rb;
        std::vector<Index> binOf, binStart, binItems, fill, rowCount, blockBegin;
        std::vector<std::array<Index, D>> coord;
        std::vector<std::vector<Entry>> buffers;  // per thread, used up to `used`
        std::vector<std::size_t> used;
    };
    Scratch m_scratch;
};

template <int D>
void NeighbourList<D>::build(const Cell<D>& cell, const PointsRef& x, const VecX& radii) {
    const Index n = x.cols();
    MARGINAL_CHECK(radii.size() == n, "radii [{}] do not match positions [{}]", radii.size(), n);
    MARGINAL_CHECK(n < (Index{1} << 30), "neighbour list: {} particles are too many (at most 2^30)", n);
    const double rmax = n > 0 ? radii.maxCoeff() : 0.0;
    m_rcMax = 2.0 * rmax;
    const double range = m_rcMax + m_skin;
    MARGINAL_CHECK(range < 0.5 * cell.minWidth(),
                   "cell too small: the interaction range 2 R_max + skin = {} must be less than "
                   "half the cell width {} (use more particles)",
                   range, cell.minWidth());

    // Bin counts per lattice direction; wrapped fractional coordinates s (in [0, 1)) with
    // the integer parts w (u = h^-1 x = s + w), and the bin of every particle.
    std::array<Index, D> nb{};
    Index nbins = 1;
    for (int a = 0; a < D; ++a) {
        nb[a] = std::max<Index>(1, static_cast<Index>(std::floor(cell.width(a) / range)));
        nbins *= nb[a];
    }
    const Mat<D> h = cell.matrix();
    const Mat<D> hinv = cell.inverse();
    Scratch& S = m_scratch;
    Points<D>& s = S.s;
    Points<D>& w = S.w;
    s.resize(D, n);
    w.resize(D, n);
    std::vector<Index>& binOf = S.binOf;
    std::vector<Index>& binStart = S.binStart;
    std::vector<Index>& binItems = S.binItems;
    std::vector<std::array<Index, D>>& coord = S.coord;
    binOf.resize(n);
    binStart.assign(nbins + 1, 0);
    binItems.resize(n);
    coord.resize(n);
    for (Index i = 0; i < n; ++i) {
        const Vec<D> u = hinv * x.col(i);
        Index b = 0;
        for (int a = D - 1; a >= 0; --a) {
            double wa = std::floor(u[a]), sa = u[a] - wa;
            if (sa >= 1.0) {  // rounding of a tiny negative u
                sa = 0.0;
                wa += 1.0;
            }
            s(a, i) = sa;
            w(a, i) = wa;
            coord[i][a] = std::min<Index>(nb[a] - 1, static_cast<Index>(sa * nb[a]));
            b = b * nb[a] + coord[i][a];
        }
        binOf[i] = b;
        ++binStart[b + 1];
    }
    for (Index b = 0; b < nbins; ++b) binStart[b + 1] += binStart[b];
    {
        std::vector<Index>& fill = S.fill;
        fill.assign(binStart.begin(), binStart.end() - 1);
        for (Index i = 0; i < n; ++i) binItems[fill[binOf[i]]++] = i;  // ascending within a bin
    }

    // Positions (fractional, wrapped) and radii in bin order: candidates are read from
    // contiguous memory.
    Points<D>& sb = S.sb;
    Points<D>& xb = S.xb;
    Points<D>& wb = S.wb;
    VecX& rb = S.rb;
    sb.resize(D, n);
    xb.resize(D, n);
    wb.resize(D, n);
    rb.resize(n);
    for (Index k = 0; k < n; ++k) {
        sb.col(k) = s.col(binItems[k]);
        xb.col(k) = h * sb.col(k);  // Cartesian, wrapped
        wb.col(k) = w.col(binItems[k]);
        rb[k] = radii[binItems[k]];
    }
    // Every direction with three or more bins (any cell of a system of a few hundred
    // particles or more): a half stencil, each pair of neighbouring bins visited once (the
    // bin itself, and the offsets whose last non-zero component is +1), so that each pair
    // is met once, from the particle whose row lists it; first() < second() does not
    // hold then. Otherwise all distinct offsets per direction, the image found by
    // rounding, and each pair taken from its lower index (j > i).
    bool half = true;
    for (int a = 0; a < D; ++a) half = half && nb[a] >= 3;
    std::vector<std::array<Index, D>> stencil;
    {
        std::array<Index, D> o;
        o.fill(-1);
        while (true) {
            int last = D - 1;
            while (last >= 0 && o[last] == 0) --last;
            bool keep = true;
            for (int a = 0; a < D && keep; ++a) {
                if (nb[a] == 2 && o[a] == -1) keep = false;  // one neighbour bin, not two
                if (nb[a] == 1 && o[a] != 0) keep = false;
            }
            if (half && (last < 0 || o[last] != 1)) keep = false;  // the bin itself: below
            if (keep) stencil.push_back(o);
            int a = 0;
            for (; a < D; ++a) {
                if (++o[a] <= 1) break;
                o[a] = -1;
            }
            if (a == D) break;
        }
    }

    // Rows (the pairs of particle i = binItems[k] found from its row k) in contiguous
    // blocks of k per thread, each thread its own buffer (entries [0, used)); the content
    // of a row does not depend on the thread count.
    std::vector<Index>& rowCount = S.rowCount;
    rowCount.assign(n + 1, 0);
    std::vector<std::vector<Entry>>& buffers = S.buffers;
    std::vector<Index>& blockBegin = S.blockBegin;
#pragma omp parallel
    {
#ifdef _OPENMP
        const int T = omp_get_num_threads(), t = omp_get_thread_num();
#else
        const int T = 1, t = 0;
#endif
#pragma omp single
        {
            if (static_cast<int>(buffers.size()) < T) buffers.resize(T);
            S.used.assign(T, 0);
            blockBegin.resize(T + 1);
            for (int k = 0; k <= T; ++k) blockBegin[k] = n * k / T;
        }
        auto& buf = buffers[t];
        std::size_t used = 0;
        Index lastBin = -1;
        constexpr std::size_t kMaxStencil = D == 1 ? 3 : D == 2 ? 9 : 27;  // at most 3^D offsets
        std::array<Index, kMaxStencil> nbrBin{};
        std::array<Vec<D>, kMaxStencil> nbrImage{};
        // room for `more` entries past `used` (grows only while the sizes settle)
        auto room = [&](std::size_t more) {
            if (used + more > buf.size()) buf.resize(std::max(2 * buf.size(), used + more + 1024));
        };
        for (Index row = blockBegin[t]; row < blockBegin[t + 1]; ++row) {
            const Index i = binItems[row];
            const std::size_t rowStart = used;
            const Vec<D> si = sb.col(row), xi = xb.col(row), wi = wb.col(row);
            const double ri = rb[row] + m_skin;
            // candidates k in [k0, k1) of one bin, with the bin's periodic image m. A pair
            // is x_j - x_i + h n = h du with du = s_j - s_i + m_j and u = s + w, so its
            // image is n = m_j - w_j + w_i, exact in integers.
            auto scan = [&](Index k0, Index k1, const Vec<D>& m) {
                if (half) {
                    // every candidate is written, and kept (used advances) only if it is
                    // within the cutoff: no branch on the outcome, which is a coin toss
                    room(static_cast<std::size_t>(k1 - k0));
                    Entry* out = buf.data();
                    const Vec<D> base = h * m - xi;
                    for (Index k = k0; k < k1; ++k) {
                        const Vec<D> r = xb.col(k) + base;
                        const double cut = ri + rb[k];
                        Entry& e = out[used];
                        e.j = static_cast<Int>(binItems[k]);
                        for (int a = 0; a < D; ++a) e.image[a] = m[a] - wb(a, k) + wi[a];
                        used += r.squaredNorm() < cut * cut;
                    }
                    return;
                }
                for (Index k = k0; k < k1; ++k) {
                    Vec<D> du = sb.col(k) - si + m, mj = m;
                    for (int a = 0; a < D; ++a)
                        if (nb[a] < 3) {
                            const double tr = std::nearbyint(du[a]);
                            du[a] -= tr;
                            mj[a] -= tr;
                        }
                    const Vec<D> r = h * du;
                    const double cut = ri + rb[k];
                    const Index j = binItems[k];
                    if (j > i && r.squaredNorm() < cut * cut) {
                        room(1);
                        Entry& e = buf[used++];
                        e.j = static_cast<Int>(j);
                        for (int a = 0; a < D; ++a) e.image[a] = mj[a] - wb(a, k) + wi[a];
                    }
                }
            };
            if (half) scan(row + 1, binStart[binOf[i] + 1], Vec<D>::Zero());
            // the stencil's bins and their periodic images, once per bin (rows go bin by bin)
            if (binOf[i] != lastBin) {
                lastBin = binOf[i];
                for (std::size_t o = 0; o < stencil.size(); ++o) {
                    Index b = 0;
                    Vec<D>& m = nbrImage[o];
                    for (int a = D - 1; a >= 0; --a) {
                        Index ka = coord[i][a] + stencil[o][a];
                        m[a] = 0.0;
                        if (ka < 0) {
                            ka += nb[a];
                            m[a] = -1.0;
                        } else if (ka >= nb[a]) {
                            ka -= nb[a];
                            m[a] = 1.0;
                        }
                        b = b * nb[a] + ka;
                    }
                    nbrBin[o] = b;
                }
            }
            for (std::size_t o = 0; o < stencil.size(); ++o)
                scan(binStart[nbrBin[o]], binStart[nbrBin[o] + 1], nbrImage[o]);
            rowCount[row + 1] = static_cast<Index>(used - rowStart);
        }
        S.used[t] = used;
    }
    m_pairStart.assign(n + 1, 0);
    for (Index i = 0; i < n; ++i) m_pairStart[i + 1] = m_pairStart[i] + rowCount[i + 1];
    const Index np = m_pairStart[n];
    MARGINAL_CHECK(np < (Index{1} << 31) - 1, "neighbour list: {} pairs are too many", np);
    m_first.resize(np);
    m_second.resize(np);
    for (int a = 0; a < D; ++a) m_images[a].resize(np);
    {
        Index q = 0;
        for (std::size_t t = 0; t < S.used.size(); ++t)
            for (std::size_t u = 0; u < S.used[t]; ++u) {
                const Entry& e = buffers[t][u];
                m_second[q] = e.j;
                for (int a = 0; a < D; ++a) m_images[a][q] = e.image[a];
                ++q;
            }
    }
    m_order.resize(n);
    for (Index row = 0; row < n; ++row) {
        m_order[row] = static_cast<Int>(binItems[row]);
        for (Index p = m_pairStart[row]; p < m_pairStart[row + 1]; ++p) m_first[p] = m_order[row];
    }
    m_inValid = false;  // the in-pairs on demand (prepareInPairs)
    m_shiftsValid = false;

    m_xBuild = x;
    m_hBuildInv = hinv;
    m_built = true;
    ++m_rebuilds;
}

}  // namespace marginal
