// A system reduced to its interaction terms at the current configuration: the input of
// every linear-response computation (Hessians, damping matrices, modes).
//
// Packings contribute one harmonic pair per contact (rest length R_i + R_j, active
// because it overlaps), networks one per bond (rest length l0); both are springs
// U = (k/2)(|r| - l0)^2 at this configuration, so one code path serves both.
// Bending angles (three-body) carry the two arm vectors from the vertex.
//
// Arrays and units: pair vectors r = r_j - r_i [D] in units of d; stiffness k; rest
// lengths l0; angles in radians.
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "marginal/systems/Contacts.hpp"
#include "marginal/systems/Network.hpp"
#include "marginal/systems/Packing.hpp"
#include "marginal/systems/PackingModel.hpp"

namespace marginal {

template <int D>
struct AngleTerm {
    Index i = 0, j = 0, k = 0;  ///< vertex j
    Vec<D> a = Vec<D>::Zero();  ///< X_i - X_j (periodic image resolved)
    Vec<D> b = Vec<D>::Zero();  ///< X_k - X_j
    double kappa = 0.0, theta0 = 0.0;
};

template <int D>
struct InteractionTerms {
    Cell<D> cell;
    Index nNodes = 0;
    std::vector<PairContact<D>> pairs;
    std::vector<AngleTerm<D>> angles;
    std::vector<double> radii;  ///< [N] for packings (empty for networks)
    bool isPacking = false;
    /// [D, N] node positions: only for the geometric fill-reducing ordering (may be empty;
    /// the response itself depends on the relative vectors of the terms alone)
    Points<D> positions;
};

template <int D>
InteractionTerms<D> termsOf(const Packing<D>& p, PackingModel<D>& model) {
    InteractionTerms<D> t;
    t.cell = p.cell;
    t.nNodes = p.size();
    t.pairs = model.contacts(p);
    t.radii.assign(p.radii.data(), p.radii.data() + p.size());
    t.isPacking = true;
    t.positions = p.positions;
    return t;
}

template <int D>
InteractionTerms<D> termsOf(const Packing<D>& p) {
    PackingModel<D> model;
    return termsOf(p, model);
}

template <int D>
InteractionTerms<D> termsOf(const Network<D>& net) {
    InteractionTerms<D> t;
    t.cell = net.cell;
    t.nNodes = net.size();
    t.positions = net.positions;
    t.pairs.reserve(net.bonds.size());
    for (const auto& b : net.bonds) t.pairs.push_back({b.i, b.j, net.bondVector(b), b.restLength, b.stiffness});
    // Angles: the arm vectors follow the bond that joins the vertex to each arm node (so
    // bonds across the periodic boundary, even longer than half the cell, are resolved);
    // an arm with no such bond falls back to the minimum image. If several bonds join the
    // same two nodes the first one listed is used.
    if (!net.angles.empty()) {
        std::map<std::pair<Index, Index>, Index> bondOf;
        for (Index b = 0; b < static_cast<Index>(net.bonds.size()); ++b)
            bondOf.emplace(std::make_pair(net.bonds[b].i, net.bonds[b].j), b);
        auto arm = [&](Index vertex, Index end) -> Vec<D> {
            if (auto it = bondOf.find({vertex, end}); it != bondOf.end()) return t.pairs[it->second].r;
            if (auto it = bondOf.find({end, vertex}); it != bondOf.end()) return -t.pairs[it->second].r;
            return net.cell.minimumImage(net.positions.col(end) - net.positions.col(vertex));
        };
        for (const auto& an : net.angles) {
            AngleTerm<D> at;
            at.i = an.i; at.j = an.j; at.k = an.k; at.kappa = an.kappa; at.theta0 = an.theta0;
            at.a = arm(an.j, an.i);
            at.b = arm(an.j, an.k);
            t.angles.push_back(at);
        }
    }
    return t;
}

}  // namespace marginal
