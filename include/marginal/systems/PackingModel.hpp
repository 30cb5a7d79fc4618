// Energy, forces, stress and contacts of a soft-sphere packing (SPEC 2.1): the single
// loop over neighbour pairs, with the HarmonicContact evaluator.
//
// Parallel and deterministic: the neighbour list is full, each thread writes only the
// forces of its own particles, and per-particle energies and virials are summed in
// index order afterwards, so results are bit-identical for any thread count.
#pragma once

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
        m_energy.resize(n);
        m_virial.resize(n);
        if (forces) forces->setZero(D, n);
        const auto& off = m_list.offsets();
        const auto& nbr = m_list.neighbours();
        const auto& shift = m_list.shifts(cell);
        const double k = m_contact.k;
        // NOTE: threads only pay above a few thousand particles (per-step work ~ 10 us per
        // 1000 particles); below that the fork/join cost dominates.
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
        for (Index i = 0; i < n; ++i) {
            Vec<D> f = Vec<D>::Zero();
            Mat<D> w = Mat<D>::Zero();
            double e = 0.0;
            const Vec<D> xi = x.col(i);
            for (Index q = off[i]; q < off[i + 1]; ++q) {
                const Index j = nbr[q];
                const Vec<D> r = x.col(j) - xi + shift[q];  // the minimum image (NeighbourList)
                const double R = radii[i] + radii[j];
                // Branch-free: about half of the listed pairs overlap, in no predictable
                // order, so a test per pair costs more (mispredictions) than the arithmetic;
                // non-overlapping pairs contribute exact zeros.
                const double dist = std::sqrt(r.squaredNorm());
                const double delta = std::max(R - dist, 0.0);
                const double fmag = k * delta / dist;  // |F_ij| / |r|
                f -= fmag * r;                           // force on i from j
                e += 0.25 * k * delta * delta;           // half of (k/2) delta^2
                w += (0.5 * fmag) * (r * r.transpose()); // half of r F_ij^T
            }
            if (forces) forces->col(i) = f;
            m_energy[i] = e;
            m_virial[i] = w;
        }
        PackingState<D> s;
        for (Index i = 0; i < n; ++i) {
            s.energy += m_energy[i];
            s.stress -= m_virial[i];
        }
        s.stress /= cell.volume();
        return s;
    }

    PackingState<D> compute(const Packing<D>& p, Points<D>* forces) {
        return compute(p.cell, p.positions, p.radii, forces);
    }

    /// All overlapping pairs (i < j) of the configuration.
    std::vector<PairContact<D>> contacts(const Packing<D>& p) {
        m_list.update(p.cell, p.positions, p.radii);
        std::vector<PairContact<D>> out;
        const auto& off = m_list.offsets();
        const auto& nbr = m_list.neighbours();
        for (Index i = 0; i < p.size(); ++i)
            for (Index q = off[i]; q < off[i + 1]; ++q) {
                const Index j = nbr[q];
                if (j <= i) continue;
                const Vec<D> r = p.cell.minimumImage(p.positions.col(j) - p.positions.col(i));
                const double R = p.radii[i] + p.radii[j];
                if (r.squaredNorm() < R * R) out.push_back({i, j, r, R, m_contact.k});
            }
        return out;
    }

    NeighbourList<D>& neighbourList() { return m_list; }

private:
    NeighbourList<D> m_list;
    HarmonicContact m_contact;
    std::vector<double> m_energy;
    std::vector<Mat<D>, Eigen::aligned_allocator<Mat<D>>> m_virial;
};

}  // namespace marginal
