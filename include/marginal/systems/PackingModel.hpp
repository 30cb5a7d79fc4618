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
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

    /// Energy, gradient dU/dx (flat, D * N entries as (x0, y0, x1, ...), may be null) and,
    /// if `stress`, the stress (else the returned stress is zero: a fixed-cell minimization
    /// needs none per step). x may map a flat DOF vector (no copy).
    PackingState<D> computeGradient(const Cell<D>& cell, const PointsRef& x, const VecX& radii, double* grad,
                                    bool stress = true) {
        MARGINAL_CHECK(x.outerStride() == D, "positions must be stored contiguously (outer stride {}, expected {})",
                       x.outerStride(), D);
        m_list.update(cell, x, radii);
        const Index n = x.cols();
        const Index np = m_list.pairCount();
        const Index nChunks = (np + kChunk - 1) / kChunk;
        m_chunkSums.resize(nChunks);
        const auto& shift = m_list.shifts(cell);
        Kernel kern{m_list.first().data(), m_list.second().data(), x.data(), radii.data(), {}, m_contact.k};
        for (int a = 0; a < D; ++a) kern.shift[a] = shift[a].data();
#ifdef _OPENMP
        const bool parallel = n >= kParallelThreshold && omp_get_max_threads() > 1;
#else
        const bool parallel = false;
#endif
        // chunk ch of pairs, its c added to the gradient (scatter) or stored (out), or neither
        auto chunk = [&](Index ch, double* scatter, double* out) {
            const Index q0 = ch * kChunk, q1 = std::min(np, q0 + kChunk);
            auto& sum = m_chunkSums[ch];
            auto run = [&](auto stressTag) {
                constexpr bool S = decltype(stressTag)::value;
                if (scatter)
                    kern.template run<S, true, false>(q0, q1, scatter, nullptr, sum);
                else if (out)
                    kern.template run<S, false, true>(q0, q1, nullptr, out, sum);
                else
                    kern.template run<S, false, false>(q0, q1, nullptr, nullptr, sum);
            };
            stress ? run(std::true_type{}) : run(std::false_type{});
        };
        if (!parallel) {
            // One thread: each pair's c added to both members as it is computed (the
            // scatter); the same order of additions per particle as the gather below.
            if (grad) std::fill(grad, grad + D * n, 0.0);
            for (Index ch = 0; ch < nChunks; ++ch) chunk(ch, grad, nullptr);
        } else {
            // Several threads: (1) the chunks store every pair's c (zero where the disks do
            // not overlap); (2) per particle (rows in the list's spatial order), its pairs'
            // c in ascending q.
            m_c.resize(static_cast<std::size_t>(D * np));
            double* cp = m_c.data();  // raw pointer: stores through it cannot alias the sums
            if (grad) m_list.prepareInPairs();  // before the parallel region
#pragma omp parallel
            {
#pragma omp for schedule(static)
                for (Index ch = 0; ch < nChunks; ++ch) chunk(ch, nullptr, grad ? cp : nullptr);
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
        s.energy = 0.5 * m_contact.k * deltaSq;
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
    struct ChunkSum {
        double deltaSq = 0.0;                 // sum of delta^2
        std::array<double, D * D> virial{};   // upper triangle of sum c r^T
    };
    // One chunk of pairs [q0, q1) in pair order: the separation r of each listed pair (the
    // minimum image from the cached shift) and, if the disks overlap (|r|^2 < (R_i + R_j)^2),
    // the pair force vector c = k delta / |r| r (force on j from i, minus that on i), added
    // to the chunk's sums (delta^2 and, if Stress, the virial c r^T) and then to the gradient
    // of both particles (scatter) or stored per pair (out: every pair's slot is written).
    // The sums have two lanes, pair q in lane (q - q0) mod 2, added at the end. In 2D with
    // SSE2 (every x86-64) two pairs are computed at once with packed square root and
    // division and no branch per pair (a pair that does not overlap gets c = 0); elsewhere,
    // and for an odd last pair, the same operations one pair at a time skip the pairs that
    // do not overlap. Both give the same bits. Measured (docs/bench-fire.md): on AMD Zen 3
    // the paired loop is ~1.5x faster than one pair at a time at N = 16384 and within 15 %
    // at N = 4096, where a branch-free compaction of the overlapping pairs was 2x slower.
    struct Kernel {
        const NeighbourList<D>::Int* first;
        const NeighbourList<D>::Int* second;
        const double* x;
        const double* rad;
        std::array<const double*, D> shift;
        double k;

        using Lanes = std::array<double, 2>;

        template <bool Stress, bool Scatter, bool Out>
        void run(Index q0, Index q1, double* scatter, double* out, ChunkSum& sum) const {
            Lanes deltaSq{};
            std::array<Lanes, D * D> vir{};
            Index q = q0;
#if defined(__SSE2__)
            if constexpr (D == 2) q = pairs2<Stress, Scatter, Out>(q0, q1, scatter, out, deltaSq, vir);
#endif
            // locals, so that the loop keeps them in registers
            const auto* const fi = first;
            const auto* const se = second;
            const double* const xp = x;
            const double* const rp = rad;
            const std::array<const double*, D> sh = shift;
            for (; q < q1; ++q) {
                const int lane = static_cast<int>((q - q0) & 1);
                const Index i = fi[q], j = se[q];
                std::array<double, D> r;
                for (int a = 0; a < D; ++a) r[a] = xp[D * j + a] - xp[D * i + a] + sh[a][q];
                double dd = r[0] * r[0];
                for (int a = 1; a < D; ++a) dd += r[a] * r[a];
                const double R = rp[i] + rp[j];
                if (dd < R * R) {
                    const double dist = std::sqrt(dd);
                    // |r|^2 < R^2 was tested with R^2 rounded: clamp the rare gap of an ulp below 0
                    const double delta = std::max(R - dist, 0.0);
                    const double fmag = k * delta / dist;  // |F_ij| / |r|
                    deltaSq[lane] += delta * delta;
                    std::array<double, D> c;
                    for (int a = 0; a < D; ++a) c[a] = fmag * r[a];
                    if constexpr (Stress)
                        for (int a = 0; a < D; ++a)
                            for (int b = a; b < D; ++b) vir[a * D + b][lane] += c[a] * r[b];
                    if constexpr (Scatter)
                        for (int a = 0; a < D; ++a) {
                            scatter[D * i + a] += c[a];
                            scatter[D * j + a] -= c[a];
                        }
                    if constexpr (Out)
                        for (int a = 0; a < D; ++a) out[D * q + a] = c[a];
                } else if constexpr (Out) {
                    for (int a = 0; a < D; ++a) out[D * q + a] = 0.0;
                }
            }
            sum.deltaSq = deltaSq[0] + deltaSq[1];
            for (int a = 0; a < D * D; ++a) sum.virial[a] = vir[a][0] + vir[a][1];
        }

#if defined(__SSE2__)
        // 2D, pairs (q, q + 1) in the two lanes of SSE2 registers; returns the first pair
        // not done (q1 or q1 - 1).
        template <bool Stress, bool Scatter, bool Out>
        Index pairs2(Index q0, Index q1, double* scatter, double* out, Lanes& deltaSqOut,
                     std::array<Lanes, D * D>& virOut) const {
            const auto* const fi = first;
            const auto* const se = second;
            const double* const xp = x;
            const double* const rp = rad;
            const double* const s0 = shift[0];
            const double* const s1 = shift[1];
            const __m128d zero = _mm_setzero_pd(), kv = _mm_set1_pd(k);
            __m128d dsq = _mm_setzero_pd(), v00 = dsq, v01 = dsq, v11 = dsq;
            auto pair = [](const double* p, Index a, Index b) { return _mm_loadh_pd(_mm_load_sd(p + a), p + b); };
            Index q = q0;
            for (; q + 2 <= q1; q += 2) {
                const Index i0 = fi[q], i1 = fi[q + 1], j0 = se[q], j1 = se[q + 1];
                const __m128d r0 = _mm_add_pd(_mm_sub_pd(pair(xp, 2 * j0, 2 * j1), pair(xp, 2 * i0, 2 * i1)),
                                              _mm_loadu_pd(s0 + q));
                const __m128d r1 = _mm_add_pd(_mm_sub_pd(pair(xp, 2 * j0 + 1, 2 * j1 + 1), pair(xp, 2 * i0 + 1, 2 * i1 + 1)),
                                              _mm_loadu_pd(s1 + q));
                const __m128d dd = _mm_add_pd(_mm_mul_pd(r0, r0), _mm_mul_pd(r1, r1));
                const __m128d R = _mm_add_pd(pair(rp, i0, i1), pair(rp, j0, j1));
                const __m128d overlap = _mm_cmplt_pd(dd, _mm_mul_pd(R, R));
                __m128d c0 = zero, c1 = zero;
                if (_mm_movemask_pd(overlap)) {  // rarely false: no branch per pair
                    const __m128d dist = _mm_sqrt_pd(dd);
                    const __m128d delta = _mm_and_pd(_mm_max_pd(_mm_sub_pd(R, dist), zero), overlap);
                    const __m128d fmag = _mm_div_pd(_mm_mul_pd(kv, delta), dist);
                    dsq = _mm_add_pd(dsq, _mm_mul_pd(delta, delta));
                    c0 = _mm_mul_pd(fmag, r0);
                    c1 = _mm_mul_pd(fmag, r1);
                    if constexpr (Stress) {
                        v00 = _mm_add_pd(v00, _mm_mul_pd(c0, r0));
                        v01 = _mm_add_pd(v01, _mm_mul_pd(c0, r1));
                        v11 = _mm_add_pd(v11, _mm_mul_pd(c1, r1));
                    }
                }
                if constexpr (Scatter) {
                    alignas(16) double a0[2], a1[2];
                    _mm_store_pd(a0, c0);
                    _mm_store_pd(a1, c1);
                    scatter[2 * i0] += a0[0];
                    scatter[2 * i0 + 1] += a1[0];
                    scatter[2 * j0] -= a0[0];
                    scatter[2 * j0 + 1] -= a1[0];
                    scatter[2 * i1] += a0[1];
                    scatter[2 * i1 + 1] += a1[1];
                    scatter[2 * j1] -= a0[1];
                    scatter[2 * j1 + 1] -= a1[1];
                }
                if constexpr (Out) {
                    _mm_storeu_pd(out + 2 * q, _mm_unpacklo_pd(c0, c1));
                    _mm_storeu_pd(out + 2 * q + 2, _mm_unpackhi_pd(c0, c1));
                }
            }
            _mm_storeu_pd(deltaSqOut.data(), dsq);
            _mm_storeu_pd(virOut[0].data(), v00);
            _mm_storeu_pd(virOut[1].data(), v01);
            _mm_storeu_pd(virOut[3].data(), v11);
            return q;
        }
#endif
    };
    std::vector<double> m_c;                  // pair force vectors (c_q)_a at D q + a (threaded pass)
    std::vector<ChunkSum> m_chunkSums;
};

}  // namespace marginal
