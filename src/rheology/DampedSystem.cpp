// Assembly of the stiffness and damping matrices: see rheology/DampedSystem.hpp.
#include "marginal/rheology/DampedSystem.hpp"

#include <algorithm>

namespace marginal {

SparseMat symmetricFromUpper(const SparseMat& upper) {
    SparseMat full = upper.selfadjointView<Eigen::Upper>();
    full.makeCompressed();
    return full;
}

namespace {

// Position of entry (row, col) in the value array of a compressed column-major matrix.
int slotOf(const SparseMat& A, Index row, Index col) {
    const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
    const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
    const int* it = std::lower_bound(begin, end, static_cast<int>(row));
    MARGINAL_ASSERT(it != end && *it == row);
    return static_cast<int>(it - A.innerIndexPtr());
}

}  // namespace

template <int D>
SparseMat DampedSystem<D>::dampingMatrix(const VecX& weights) const {
    MARGINAL_CHECK(weights.size() == static_cast<Index>(dampers.size()),
                   "damping weights: {} values for {} elements", weights.size(), dampers.size());
    SparseMat out = B;
    Eigen::Map<VecX> v(out.valuePtr(), out.nonZeros());
    v.setZero();
    constexpr int m = Damper::kMaxDofs;
    for (size_t e = 0; e < dampers.size(); ++e) {
        const Damper& d = dampers[e];
        const Eigen::Matrix<double, m, m> local = d.J.transpose() * d.P * d.J;
        const int* s = slots.data() + e * m * m;
        for (int a = 0; a < d.size; ++a)
            for (int b = 0; b < d.size; ++b)
                if (s[a * m + b] >= 0) v[s[a * m + b]] += weights[static_cast<Index>(e)] * local(a, b);
    }
    if (fluidSlot >= 0) v[fluidSlot] += fluidCoefficient;
    return out;
}

template <int D>
DampedSystem<D> buildDampedSystem(const InteractionTerms<D>& terms, const Points<D>& positions,
                                  const DampingOptions& opt) {
    static_assert(D == 2, "damping laws with rotations are written for D = 2");
    MARGINAL_CHECK(opt.beta >= 0.0, "--beta must be >= 0 (got {})", opt.beta);
    MARGINAL_CHECK(opt.etaF >= 0.0, "--eta-f must be >= 0 (got {})", opt.etaF);
    MARGINAL_CHECK(opt.tau1 > 0.0, "tau1 must be positive (got {})", opt.tau1);
    MARGINAL_CHECK(positions.cols() == terms.nNodes, "positions: {} columns for {} nodes", positions.cols(),
                   terms.nNodes);
    DampedSystem<D> s;
    s.options = opt;
    s.nNodes = terms.nNodes;
    s.positions = positions;
    s.cell = terms.cell.matrix();
    if (terms.isPacking) s.radii = Eigen::Map<const VecX>(terms.radii.data(), static_cast<Index>(terms.radii.size()));
    const bool contact = opt.law == DampingLawKind::Contact;

    AssembleOptions ao;
    ao.prestress = opt.prestress;
    ao.removeRattlers = opt.removeRattlers;
    ao.pin = contact;  // Stokes drag damps translations: nothing pinned (SPEC 6)
    const auto strains = StrainColumns<D>::simpleShear();
    const ReducedHessian<D> h = assemble<D>(terms, strains, ao);
    s.rattler = h.rattler;
    s.nRattlers = h.nRattlers;
    s.nContacts = h.nContacts;
    s.pinned = h.pinned;
    s.volume = h.blocks.volume;
    s.uDof = h.map.dof;
    for (const auto& c : terms.pairs)
        if (!s.rattler[c.i] && !s.rattler[c.j]) s.pairs.push_back(c);
    s.nU = h.map.nDofs;

    // Rotations: contact damping with sliding friction on a packing (radii known).
    const bool rotations = contact && opt.rotations && opt.beta > 0.0 && terms.isPacking;
    s.thetaDof.assign(terms.nNodes, -1);
    Index n = s.nU;
    if (rotations)
        for (Index i = 0; i < terms.nNodes; ++i)
            if (!s.rattler[i]) s.thetaDof[i] = n++;
    s.nTheta = n - s.nU;
    s.gammaDof = n++;
    s.nDofs = n;
    const Index g = s.gammaDof;

    // Dissipative elements.
    const double ktau = opt.tau1;  // k = 1
    if (contact) {
        const ContactDamping law{ktau, opt.beta};
        const Mat<D> M = simpleShearGenerator<D>();
        for (const auto& c : terms.pairs) {
            if (s.rattler[c.i] || s.rattler[c.j]) continue;
            Damper d;
            d.i = c.i;
            d.j = c.j;
            d.r = c.r;
            d.P = law.tensor(c.r);
            int col = 0;
            auto addDof = [&](Index dof, const Vec<2>& column) {
                d.dofs[col] = dof;
                d.J.col(col) = column;
                ++col;
            };
            for (int a = 0; a < D; ++a) {
                const Vec<2> ea = Vec<2>::Unit(a);
                if (s.uDof[c.i] >= 0) addDof(s.uDof[c.i] + a, -ea);
                if (s.uDof[c.j] >= 0) addDof(s.uDof[c.j] + a, ea);
            }
            if (rotations) {
                const Vec<2> t = ContactDamping::tangent(c.r);
                addDof(s.thetaDof[c.i], terms.radii[c.i] * t);
                addDof(s.thetaDof[c.j], terms.radii[c.j] * t);
            }
            addDof(g, M * c.r);
            d.size = col;
            s.dampers.push_back(d);
        }
    } else {
        const StokesDrag law{ktau, opt.etaF};
        for (Index i = 0; i < terms.nNodes; ++i) {
            if (s.uDof[i] < 0) continue;
            Damper d;
            d.i = i;
            d.P = law.tensor();
            for (int a = 0; a < D; ++a) {
                d.dofs[a] = s.uDof[i] + a;
                d.J.col(a) = Vec<2>::Unit(a);
            }
            d.size = D;
            s.dampers.push_back(d);
        }
        s.fluidCoefficient = opt.etaF * s.volume;
    }

    // Common pattern: K's entries, every element's entries, the full diagonal.
    using Triplet = Eigen::Triplet<double, int>;
    std::vector<Triplet> kt, bt;
    const auto& Kpp = h.blocks.Kpp;
    kt.reserve(Kpp.nonZeros() + s.nU + n);
    for (int col = 0; col < Kpp.outerSize(); ++col)
        for (SparseMat::InnerIterator it(Kpp, col); it; ++it) kt.emplace_back(it.row(), it.col(), it.value());
    for (Index r = 0; r < s.nU; ++r)
        if (h.blocks.Kpe(r, 0) != 0.0) kt.emplace_back(static_cast<int>(r), static_cast<int>(g), h.blocks.Kpe(r, 0));
    kt.emplace_back(static_cast<int>(g), static_cast<int>(g), h.blocks.Kee(0, 0));
    constexpr int m = Damper::kMaxDofs;
    for (const auto& d : s.dampers) {
        const Eigen::Matrix<double, m, m> local = d.J.transpose() * d.P * d.J;
        for (int a = 0; a < d.size; ++a)
            for (int b = 0; b < d.size; ++b)
                if (d.dofs[a] <= d.dofs[b])
                    bt.emplace_back(static_cast<int>(d.dofs[a]), static_cast<int>(d.dofs[b]), local(a, b));
    }
    if (!contact) bt.emplace_back(static_cast<int>(g), static_cast<int>(g), s.fluidCoefficient);
    // pattern = union: add each matrix's entries to the other as explicit zeros
    std::vector<Triplet> kAll = kt, bAll = bt;
    for (const auto& t : bt) kAll.emplace_back(t.row(), t.col(), 0.0);
    for (const auto& t : kt) bAll.emplace_back(t.row(), t.col(), 0.0);
    for (Index d = 0; d < n; ++d) {
        kAll.emplace_back(static_cast<int>(d), static_cast<int>(d), 0.0);
        bAll.emplace_back(static_cast<int>(d), static_cast<int>(d), 0.0);
    }
    s.K.resize(n, n);
    s.B.resize(n, n);
    s.K.setFromTriplets(kAll.begin(), kAll.end());
    s.B.setFromTriplets(bAll.begin(), bAll.end());
    s.K.makeCompressed();
    s.B.makeCompressed();
    MARGINAL_ASSERT(s.K.nonZeros() == s.B.nonZeros());

    // Slots for the weighted rebuild of B.
    s.slots.assign(s.dampers.size() * m * m, -1);
    for (size_t e = 0; e < s.dampers.size(); ++e) {
        const Damper& d = s.dampers[e];
        for (int a = 0; a < d.size; ++a)
            for (int b = 0; b < d.size; ++b)
                if (d.dofs[a] <= d.dofs[b]) s.slots[e * m * m + a * m + b] = slotOf(s.B, d.dofs[a], d.dofs[b]);
    }
    if (!contact) s.fluidSlot = slotOf(s.B, g, g);
    return s;
}

template struct DampedSystem<2>;
template DampedSystem<2> buildDampedSystem<2>(const InteractionTerms<2>&, const Points<2>&, const DampingOptions&);

}  // namespace marginal
