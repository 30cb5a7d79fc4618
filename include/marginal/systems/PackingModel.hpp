// Energy, forces, stress and contacts of a soft-sphere packing (SPEC 2.1): the single
// loop over neighbour pairs, with the HarmonicContact evaluator.
//
// Two passes over the half neighbour list: (1) per pair, the pair force vector c = k
// delta / |r| r (zero when the disks do not overlap), in fixed chunks of pairs with the
// chunk's energy and virial; (2) per particle (in the list's spatial row order), the
// force as the sum of its pairs' c in the list's fixed order (NeighbourList). Chunk sums
// are added in chunk order. Each pair is computed once, and results are bit-identical
// for any thread count.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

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

    /// Energy, forces [D, N] (may be null) and stress at the given configuration.
    PackingState<D> compute(const Cell<D>& cell, const Points<D>& x, const VecX& radii,
                            Points<D>* forces) {
        m_list.update(cell, x, radii);
        const Index n = x.cols();
        const Index np = m_list.pairCount();
        const Index nChunks = (np + kChunk - 1) / kChunk;
        for (int a = 0; a < D; ++a) m_c[a].resize(np);
        m_chunkSums.resize(nChunks);
        if (forces) forces->resize(D, n);
        const auto& shift = m_list.shifts(cell);
        const auto* first = m_list.first().data();
        const auto* second = m_list.second().data();
        const auto* in = m_list.inPairs().data();
        const double* xd = x.data();
        const double* rad = radii.data();
        // raw pointers: stores through m_c[a][q] could otherwise alias the vectors' own
        // members and keep the compiler from holding the sums in registers
        std::array<double*, D> cp;
        std::array<const double*, D> sp;
        for (int a = 0; a < D; ++a) {
            cp[a] = m_c[a].data();
            sp[a] = shift[a].data();
        }
        const double k = m_contact.k;
        // NOTE: threads only pay above a few thousand particles (per-step work ~ 10 us per
        // 1000 particles); below that the fork/join cost dominates.
#pragma omp parallel if (n >= kParallelThreshold)
        {
#pragma omp for schedule(static)
            for (Index ch = 0; ch < nChunks; ++ch) {
                const Index q0 = ch * kChunk, q1 = std::min(np, q0 + kChunk);
                double deltaSq = 0.0;
                std::array<double, D * D> vir{};
                for (Index q = q0; q < q1; ++q) {
                    const Index i = first[q], j = second[q];
                    std::array<double, D> r;
                    double d2 = 0.0;
                    for (int a = 0; a < D; ++a) {
                        r[a] = xd[D * j + a] - xd[D * i + a] + sp[a][q];  // the minimum image
                        d2 += r[a] * r[a];
                    }
                    // Branch-free: about half of the listed pairs overlap, in no predictable
                    // order, so a test per pair costs more (mispredictions) than the
                    // arithmetic; non-overlapping pairs contribute exact zeros.
                    // (GCC turns std::max into a branch here; (g + |g|) / 2 is exactly
                    // max(g, 0) and branch-free, and 1 / dist does not depend on it)
                    const double dist = std::sqrt(d2);
                    const double invDist = 1.0 / dist;
                    const double gap = rad[i] + rad[j] - dist;
                    const double delta = 0.5 * (gap + std::abs(gap));
                    const double fmag = k * delta * invDist;  // |F_ij| / |r|
                    deltaSq += delta * delta;
                    for (int a = 0; a < D; ++a) {
                        const double c = fmag * r[a];  // force on j from i (minus that on i)
                        cp[a][q] = c;
                        for (int b = a; b < D; ++b) vir[a * D + b] += c * r[b];
                    }
                }
                m_chunkSums[ch].deltaSq = deltaSq;
                m_chunkSums[ch].virial = vir;
            }
            if (forces) {
                double* fd = forces->data();
                const Index* inStart = m_list.inStarts().data();
                const Index* pairStart = m_list.pairStarts().data();
                const auto* order = m_list.order().data();
#pragma omp for schedule(static)
                for (Index row = 0; row < n; ++row) {
                    std::array<double, D> f{};
                    for (Index t = inStart[row]; t < inStart[row + 1]; ++t)
                        for (int a = 0; a < D; ++a) f[a] += cp[a][in[t]];
                    for (Index q = pairStart[row]; q < pairStart[row + 1]; ++q)
                        for (int a = 0; a < D; ++a) f[a] -= cp[a][q];
                    const Index i = order[row];
                    for (int a = 0; a < D; ++a) fd[D * i + a] = f[a];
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
            const Index i = m_list.first()[q], j = m_list.second()[q];
            Vec<D> r = p.positions.col(j) - p.positions.col(i);
            for (int a = 0; a < D; ++a) r[a] += shift[a][q];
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
    std::array<std::vector<double>, D> m_c;   // pair force vectors, per direction
    std::vector<ChunkSum> m_chunkSums;
};

}  // namespace marginal
