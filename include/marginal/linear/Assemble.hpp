// Assemble the extended Hessian of a set of interaction terms (SPEC 4): rattlers are
// removed (iterative, fewer than D + 1 contacts) and one node is optionally pinned to
// remove the rigid translations.
#pragma once

#include "marginal/interactions/Bending.hpp"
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
};

template <int D>
ReducedHessian<D> assemble(const InteractionTerms<D>& terms, const StrainColumns<D>& strains,
                           const AssembleOptions& opt) {
    ReducedHessian<D> out;
    out.rattler = opt.removeRattlers ? findRattlers<D>(terms.nNodes, terms.pairs)
                                     : std::vector<bool>(terms.nNodes, false);
    for (bool r : out.rattler) out.nRattlers += r;
    if (opt.pin)
        for (Index i = 0; i < terms.nNodes; ++i)
            if (!out.rattler[i]) { out.pinned = i; break; }
    out.map = DofMap::build<D>(terms.nNodes, out.rattler, out.pinned);
    HessianAssembler<D> asmb(out.map, strains, terms.cell.volume());
    PairDerivatives<D> d;
    for (const auto& c : terms.pairs) {
        if (out.rattler[c.i] || out.rattler[c.j]) continue;
        ++out.nContacts;
        Spring{c.stiffness, c.restLength}.evaluate<D>(c.r, opt.prestress, d);
        if (!opt.prestress) d.gradient.setZero();  // an unstressed spring at its current length
        asmb.addPair(c.i, c.j, c.r, d.gradient, d.hessian, d.energy);
    }
    if constexpr (D == 2) {
        for (const auto& an : terms.angles) {
            if (out.rattler[an.i] || out.rattler[an.j] || out.rattler[an.k]) continue;
            const auto bd = Bending{an.kappa, an.theta0}.evaluate(an.a, an.b, opt.prestress);
            Eigen::Matrix<double, 2, 3> X;
            X.col(0) = an.a;
            X.col(1).setZero();
            X.col(2) = an.b;
            asmb.template add<3>({an.i, an.j, an.k}, X, bd.gradient, bd.hessian, bd.energy);
        }
    }
    out.blocks = asmb.finish();
    return out;
}

}  // namespace marginal
