// Assemble the extended Hessian of a set of interaction terms (SPEC 4): rattlers are
// removed (iterative, fewer than D + 1 contacts), one node is optionally pinned to
// remove the rigid translations, and every term goes through HessianAssembler with the
// evaluator of its kind:
//   packing contacts -> HarmonicContact (U = (k/2) delta^2 while overlapping),
//   network bonds    -> Spring (U = (k/2)(|r| - l0)^2),
//   bending angles   -> Bending (U = (kappa/2)(theta - theta0)^2, 2D).
//
// "Without pre-stress" (SPEC 1) replaces every term by its unstressed twin at the current
// configuration: each contact or bond a spring at its current length, each angle an angle
// spring at its current angle. Their energy is stationary here, so the gradient is zero
// and only the stiffness parts of the Hessians remain (k n n^T, kappa dtheta dtheta^T).
// The configuration's own stress is still reported (ReducedHessian::stress).
#pragma once

#include <chrono>

#include "marginal/interactions/Bending.hpp"
#include "marginal/interactions/HarmonicContact.hpp"
#include "marginal/interactions/Spring.hpp"
#include "marginal/linear/HessianAssembly.hpp"
#include "marginal/linear/InteractionTerms.hpp"

namespace marginal {

struct AssembleOptions {
    bool prestress = true;     ///< false: each contact a spring at its current length
    bool removeRattlers = true;
    bool pin = true;           ///< pin the first non-rattler (removes D translations)
};

/// The reduced problem: DOF map, rattler mask and Hessian blocks.
template <int D>
struct ReducedHessian {
    std::vector<bool> rattler;  ///< [N]
    Index nRattlers = 0;
    Index pinned = -1;
    DofMap map;
    HessianBlocks blocks;
    Index nContacts = 0;  ///< pairs between non-rattlers
    Index nAngles = 0;    ///< angles between non-rattlers
    /// Cauchy stress of the configuration from the terms between non-rattlers, with
    /// their real forces whatever `prestress` says: (1/V) sum_terms sum_k X_k g_k^T,
    /// tension positive (SPEC 1).
    Mat<D> stress = Mat<D>::Zero();
    double seconds = 0.0;  ///< wall time of the assembly
};

template <int D>
ReducedHessian<D> assemble(const InteractionTerms<D>& terms, const StrainColumns<D>& strains,
                           const AssembleOptions& opt) {
    const auto t0 = std::chrono::steady_clock::now();
    ReducedHessian<D> out;
    out.rattler = opt.removeRattlers ? findRattlers<D>(terms.nNodes, terms.pairs)
                                     : std::vector<bool>(terms.nNodes, false);
    for (bool r : out.rattler) out.nRattlers += r;
    if (opt.pin)
        for (Index i = 0; i < terms.nNodes; ++i)
            if (!out.rattler[i]) { out.pinned = i; break; }
    out.map = DofMap::build<D>(terms.nNodes, out.rattler, out.pinned);
    const auto couplings = NodeCouplings::build(out.map, [&](auto&& emit) {
        for (const auto& c : terms.pairs) emit(c.i, c.j);
        for (const auto& an : terms.angles) {
            emit(an.i, an.j);
            emit(an.j, an.k);
            emit(an.i, an.k);
        }
    });
    const double volume = terms.cell.volume();
    HessianAssembler<D> asmb(out.map, strains, volume, couplings);
    PairDerivatives<D> d;
    for (const auto& c : terms.pairs) {
        if (out.rattler[c.i] || out.rattler[c.j]) continue;
        ++out.nContacts;
        if (terms.isPacking) {
            const bool touching = HarmonicContact{c.stiffness}.evaluate<D>(c.r, c.restLength, opt.prestress, d);
            MARGINAL_CHECK(touching, "contact {}-{} listed but not overlapping (|r| = {}, R_i + R_j = {})", c.i,
                           c.j, c.r.norm(), c.restLength);
        } else {
            Spring{c.stiffness, c.restLength}.evaluate<D>(c.r, opt.prestress, d);
        }
        out.stress += c.r * d.gradient.transpose();
        if (!opt.prestress) {  // an unstressed spring at its current length
            d.gradient.setZero();
            d.energy = 0.0;
        }
        asmb.addPair(c.i, c.j, c.r, d.gradient, d.hessian, d.energy);
    }
    if constexpr (D == 2) {
        for (const auto& an : terms.angles) {
            if (out.rattler[an.i] || out.rattler[an.j] || out.rattler[an.k]) continue;
            ++out.nAngles;
            auto bd = Bending{an.kappa, an.theta0}.evaluate(an.a, an.b, opt.prestress);
            out.stress += an.a * bd.gradient.template segment<2>(0).transpose() +
                          an.b * bd.gradient.template segment<2>(4).transpose();
            if (!opt.prestress) {  // an angle spring at its current angle
                bd.gradient.setZero();
                bd.energy = 0.0;
            }
            Eigen::Matrix<double, 2, 3> X;
            X.col(0) = an.a;
            X.col(1).setZero();
            X.col(2) = an.b;
            asmb.template add<3>({an.i, an.j, an.k}, X, bd.gradient, bd.hessian, bd.energy);
        }
    } else {
        MARGINAL_CHECK(terms.angles.empty(), "bending angles are implemented in 2D only");
    }
    // A rotation-invariant energy has a symmetric virial; symmetrize the rounding.
    out.stress = (0.5 / volume) * (out.stress + out.stress.transpose()).eval();
    out.blocks = asmb.finish();
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace marginal
