// Assembly of the normal-mode eigenproblem: see include/marginal/modes/ModeProblem.hpp.
#include "marginal/modes/ModeProblem.hpp"

namespace marginal {

template <int D>
StrainColumns<D> modeStrainColumns() {
    StrainColumns<D> s;
    s.generators.push_back(simpleShearGenerator<D>());
    s.names.push_back("gamma");
    Mat<D> pure = Mat<D>::Zero();
    pure(0, 0) = 1.0;
    pure(1, 1) = -1.0;
    s.generators.push_back(pure);
    s.names.push_back("pure_shear");
    s.generators.push_back(Mat<D>::Identity());
    s.names.push_back("volumetric");
    return s;
}

template <int D>
ModeProblem<D> buildModeProblem(const InteractionTerms<D>& terms, bool prestress) {
    ModeProblem<D> p;
    p.prestress = prestress;
    p.nNodes = terms.nNodes;
    p.hasAngles = !terms.angles.empty();
    AssembleOptions opt;
    opt.prestress = prestress;
    opt.removeRattlers = true;
    opt.pin = false;  // SPEC 5: pinning changes the spectrum
    p.hessian = assemble<D>(terms, modeStrainColumns<D>(), opt);
    p.K = p.hessian.blocks.fullKpp();
    p.nActive = terms.nNodes - p.hessian.nRattlers;
    p.volume = p.hessian.blocks.volume;
    const auto& dof = p.hessian.map.dof;
    p.pairs.reserve(terms.pairs.size());
    for (const auto& c : terms.pairs) {
        if (dof[c.i] < 0 || dof[c.j] < 0) continue;
        p.pairs.push_back({c.i, c.j, dof[c.i], dof[c.j], c.r, c.stiffness, c.restLength});
    }
    return p;
}

template <int D>
std::vector<Index> ModeProblem<D>::activeNodes() const {
    std::vector<Index> nodes(dofs() / D, -1);
    const auto& dof = hessian.map.dof;
    for (Index i = 0; i < static_cast<Index>(dof.size()); ++i)
        if (dof[i] >= 0) nodes[dof[i] / D] = i;
    return nodes;
}

template <int D>
void removeTranslations(VecX& x) {
    const Index nb = x.size() / D;
    if (nb == 0) return;
    auto blocks = x.reshaped(D, nb);
    const Vec<D> mean = blocks.rowwise().mean();
    blocks.colwise() -= mean;
}

template StrainColumns<2> modeStrainColumns<2>();
template StrainColumns<3> modeStrainColumns<3>();
template ModeProblem<2> buildModeProblem<2>(const InteractionTerms<2>&, bool);
template ModeProblem<3> buildModeProblem<3>(const InteractionTerms<3>&, bool);
template struct ModeProblem<2>;
template struct ModeProblem<3>;
template void removeTranslations<2>(VecX&);
template void removeTranslations<3>(VecX&);

}  // namespace marginal
