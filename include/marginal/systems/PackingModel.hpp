// Energy, forces, stress and contacts of a soft-sphere packing (SPEC 2.1): the single
// loop over neighbour pairs, with the HarmonicContact evaluator.
//
// Per pair of the half neighbour list, the pair force vector c = k delta / |r| r (zero
// when the disks do not overlap), in fixed chunks of pairs with the chunk's energy and
// virial (chunk sums added in chunk order). On one thread each c is added to both
// particles as it is computed; on several, a pair pass stores the c and a second pass
// sums, per particle, its pairs' c in ascending pair order, the order in which the
// one-thread scatter adds them (NeighbourList). Each pair is computed once, and results
// are bit-identical for any thread count.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "marginal/interactions/HarmonicContact.hpp"
#include "marginal/systems/Contacts.hpp"
#include "marginal/systems/NeighbourList.hpp"
#include "marginal/systems/Packing.hpp"

namespace marginal {

template <int D>
struct PackingState {
    double energy = 0.0;
    Mat<D> stress = Mat<D>::Zero();  ///< Cauchy stress, tension positive (SPEC 1)
    double pressure() const { return -stress.trace() / D; }
};

template <int D>
class PackingModel {
public:
    static constexpr Index kParallelThreshold = 2048;

    explicit PackingModel(double skin = 0.3, HarmonicContact contact = {})
        : m_list(skin), m_contact(contact) {}

    using PointsRef = typename NeighbourList<D>::PointsRef;

    /// Energy, forces [D, N] (may be null) and stress at the given configuration.
    PackingState<D> compute(const Cell<D>& cell, const PointsRef& x, const VecX& radii, Points<D>* forces) {
        if (!forces) return computeGradient(cell, x, radii, nullptr);
        forces->resize(D, x.cols());
        const auto s = computeGradient(cell, x, radii, forces->data());
        *forces = -*forces;  // exact
        return s;
    }

    /// Energy, gradient dU/dx (flat, D * N entries as (x0, y0, x1, ...), may be null) and
    /// stress. x may map a flat DOF vector (no copy).
    PackingState<D> computeGradient(const Cell<D>& cell, const PointsRef& x, const VecX& radii, double* grad) {
        MARGINAL_CHECK(x.outerStride() == D, "positions must be stored contiguously (outer stride {}, expected {})",
                       x.outerStride(), D);
        m_list.update(cell, x, radii);
        const Index n = x.cols();
        const Index np = m_list.pairCount();
        const Index nChunks = (np + kChunk - 1) / kChunk;
        m_chunkSums.resize(nChunks);
        const auto& shift = m_list.shifts(cell);
        const auto* first = m_list.first().data();
        const auto* second = m_list.second().data();
        const double* xd = x.data();
        const double* rad = radii.data();
        std::array<const double*, D> sp;
        for (int a = 0; a < D; ++a) sp[a] = shift[a].data();
        const double k = m_contact.k;
#ifdef _OPENMP
        const bool parallel = n >= kParallelThreshold && omp_get_max_threads() > 1;
#else
        const bool parallel = false;
#endif
        // One chunk of pairs [q0, q1), in blocks of kBlock: (1) every listed pair's
        // separation r (the minimum image from the cached shift) and |r|^2, kept only if
        // the disks overlap (|r| < R_i + R_j), without a branch: the slot is always
        // written and the count advances by the test's outcome (about half of the listed
        // pairs overlap, in no predictable order); (2) for the overlapping ones only, the
        // element-wise square root, division and pair force vector c = k delta / |r| r
        // (force on j from i, minus that on i), a loop without reductions that the
        // compiler may vectorize, every element computed the same way; (3) in pair order,
        // the chunk's sums and c added to the gradient of both particles (scatter) or
        // stored per pair (out).
        auto chunk = [&](Index q0, Index q1, double* scatter, double* out, ChunkSum& sum) {
            alignas(64) std::array<std::array<double, kBlock>, D> r, c;
            alignas(64) std::array<double, kBlock> d2, R, dsq;
            alignas(64) std::array<Index, kBlock> qs;
            // the chunk's sums in kLanes fixed lanes (overlap e of a block in lane e mod
            // kLanes), combined in a fixed order at the end: independent chains of additions
            constexpr int kLanes = 4;
            std::array<double, kLanes> deltaSqL{};
            std::array<std::array<double, kLanes>, D * D> virL{};
            for (Index b0 = q0; b0 < q1; b0 += kBlock) {
                const Index b1 = std::min(q1, b0 + kBlock);
                Index m = 0;
                for (Index q = b0; q < b1; ++q) {
                    const Index i = first[q], j = second[q];
                    double dd = 0.0;
                    for (int a = 0; a < D; ++a) {
                        const double ra = xd[D * j + a] - xd[D * i + a] + sp[a][q];
                        r[a][m] = ra;
                        dd += ra * ra;
                    }
                    const double Rij = rad[i] + rad[j];
                    d2[m] = dd;
                    R[m] = Rij;
                    qs[m] = q;
                    m += dd < Rij * Rij ? 1 : 0;
                }
                for (Index e = 0; e < m; ++e) {
                    const double dist = std::sqrt(d2[e]);
                    // |r|^2 < R^2 was tested with R^2 rounded: clamp at 0 the rare gap of an ulp
                    // below it ((g + |g|) / 2 is exactly max(g, 0), without a branch)
                    const double gap = R[e] - dist;
                    const double delta = 0.5 * (gap + std::abs(gap));
                    const double fmag = k * delta * (1.0 / dist);  // |F_ij| / |r|
                    dsq[e] = delta * delta;
                    for (int a = 0; a < D; ++a) c[a][e] = fmag * r[a][e];
                }
                for (Index e = m; e < (m + kLanes - 1) / kLanes * kLanes; ++e) {  // zero padding
                    dsq[e] = 0.0;
                    for (int a = 0; a < D; ++a) c[a][e] = r[a][e] = 0.0;
                }
                for (Index e = 0; e < m; e += kLanes)
                    for (int l = 0; l < kLanes; ++l) {
                        deltaSqL[l] += dsq[e + l];
                        for (int a = 0; a < D; ++a)
                            for (int b = a; b < D; ++b) virL[a * D + b][l] += c[a][e + l] * r[b][e + l];
                    }
                for (Index e = 0; e < m; ++e) {
                    const Index q = qs[e];
                    if (scatter) {
                        const Index i = first[q], j = second[q];
                        for (int a = 0; a < D; ++a) {
                            scatter[D * i + a] += c[a][e];
                            scatter[D * j + a] -= c[a][e];
                        }
                    }
                    if (out)
                        for (int a = 0; a < D; ++a) out[D * q + a] = c[a][e];
                }
            }
            auto combine = [](const std::array<double, kLanes>& l) { return (l[0] + l[1]) + (l[2] + l[3]); };
            sum.deltaSq = combine(deltaSqL);
            for (int a = 0; a < D * D; ++a) sum.virial[a] = combine(virL[a]);
        };
        if (!parallel) {
            // One thread: each pair's c added to both members as it is computed (the
            // scatter); the same order of additions per particle as the gather below.
            if (grad) std::fill(grad, grad + D * n, 0.0);
            for (Index ch = 0; ch < nChunks; ++ch)
                chunk(ch * kChunk, std::min(np, (ch + 1) * kChunk), grad, nullptr, m_chunkSums[ch]);
        } else {
            // Several threads: (1) the chunks store every pair's c (zero where the disks do
            // not overlap); (2) per particle (rows in the list's spatial order), its pairs'
            // c in ascending q.
            m_c.resize(static_cast<std::size_t>(D * np));
            double* cp = m_c.data();  // raw pointer: stores through it cannot alias the sums
#pragma omp parallel
            {
#pragma omp for schedule(static)
                for (Index ch = 0; ch < nChunks; ++ch) {
                    const Index q0 = ch * kChunk, q1 = std::min(np, q0 + kChunk);
                    if (grad) {
                        std::fill(cp + D * q0, cp + D * q1, 0.0);
                        chunk(q0, q1, nullptr, cp, m_chunkSums[ch]);
                    } else {
                        chunk(q0, q1, nullptr, nullptr, m_chunkSums[ch]);
                    }
                }
                if (grad) {
                    const Index* inStart = m_list.inStarts().data();
                    const Index* pairStart = m_list.pairStarts().data();
                    const auto* in = m_list.inPairs().data();
                    const auto* order = m_list.order().data();
#pragma omp for schedule(static)
                    for (Index row = 0; row < n; ++row) {
                        std::array<double, D> g{};
                        const Index own0 = pairStart[row], own1 = pairStart[row + 1];
                        Index t = inStart[row];
                        const Index t1 = inStart[row + 1];
                        for (; t < t1 && in[t] < own0; ++t)
                            for (int a = 0; a < D; ++a) g[a] -= cp[D * in[t] + a];
                        for (Index q = own0; q < own1; ++q)
                            for (int a = 0; a < D; ++a) g[a] += cp[D * q + a];
                        for (; t < t1; ++t)
                            for (int a = 0; a < D; ++a) g[a] -= cp[D * in[t] + a];
                        const Index i = order[row];
                        for (int a = 0; a < D; ++a) grad[D * i + a] = g[a];
                    }
                }
            }
        }
        PackingState<D> s;
        double deltaSq = 0.0;
        Mat<D> W = Mat<D>::Zero();
        for (const auto& c : m_chunkSums) {
            deltaSq += c.deltaSq;
            for (int a = 0; a < D; ++a)
                for (int b = a; b < D; ++b) W(a, b) += c.virial[a * D + b];
        }
        for (int a = 0; a < D; ++a)
            for (int b = 0; b < a; ++b) W(a, b) = W(b, a);
        s.energy = 0.5 * k * deltaSq;
        s.stress = -W / cell.volume();
        return s;
    }

    PackingState<D> compute(const Packing<D>& p, Points<D>* forces) {
        return compute(p.cell, p.positions, p.radii, forces);
    }

    /// All overlapping pairs (i < j) of the configuration, sorted by (i, j).
    std::vector<PairContact<D>> contacts(const Packing<D>& p) {
        m_list.update(p.cell, p.positions, p.radii);
        std::vector<PairContact<D>> out;
        const auto& shift = m_list.shifts(p.cell);
        for (Index q = 0; q < m_list.pairCount(); ++q) {
            Index i = m_list.first()[q], j = m_list.second()[q];
            Vec<D> r = p.positions.col(j) - p.positions.col(i);
            for (int a = 0; a < D; ++a) r[a] += shift[a][q];
            if (i > j) {  // reported as (i < j), r from i to j
                std::swap(i, j);
                r = -r;
            }
            const double R = p.radii[i] + p.radii[j];
            if (r.squaredNorm() < R * R) out.push_back({i, j, r, R, m_contact.k});
        }
        std::sort(out.begin(), out.end(), [](const PairContact<D>& a, const PairContact<D>& b) {
            return a.i != b.i ? a.i < b.i : a.j < b.j;
        });
        return out;
    }

    NeighbourList<D>& neighbourList() { return m_list; }

private:
    NeighbourList<D> m_list;
    HarmonicContact m_contact;
    static constexpr Index kChunk = 4096;  // pairs per chunk of the deterministic sums
    static constexpr Index kBlock = 256;   // pairs per block of the overlap compaction
    struct ChunkSum {
        double deltaSq = 0.0;                 // sum of delta^2
        std::array<double, D * D> virial{};   // upper triangle of sum c r^T
    };
    std::vector<double> m_c;                  // pair force vectors (c_q)_a at D q + a (threaded pass)
    std::vector<ChunkSum> m_chunkSums;
};

}  // namespace marginal
