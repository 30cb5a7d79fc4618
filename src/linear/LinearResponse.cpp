// Linear response to body forces and strains: see include/marginal/linear/LinearResponse.hpp.
#include "marginal/linear/LinearResponse.hpp"

namespace marginal {

template <int D>
NodeCoordinates nodeCoordinates(const InteractionTerms<D>& terms, const DofMap& map) {
    NodeCoordinates c;
    if (terms.positions.cols() != terms.nNodes) return c;
    c.fractional.resize(D, map.nDofs / D);
    for (Index i = 0; i < terms.nNodes; ++i)
        if (map.dof[i] >= 0) c.fractional.col(map.dof[i] / D) = terms.cell.wrappedFractional(terms.positions.col(i));
    c.widths.resize(D);
    for (int a = 0; a < D; ++a) c.widths[a] = terms.cell.width(a);
    return c;
}

template <int D>
LinearResponse<D>::LinearResponse(const InteractionTerms<D>& terms, const StrainColumns<D>& strains,
                                  const AssembleOptions& opt, SparseCholesky::Ordering ordering,
                                  double rcondFloppy, bool deferFactor)
    : m_hessian(assemble<D>(terms, strains, opt)),
      m_strains(strains),
      m_chol(std::make_unique<SparseCholesky>(SparseCholesky::Kind::Cholesky)),
      m_coords(nodeCoordinates(terms, m_hessian.map)),
      m_ordering(ordering),
      m_rcondFloppy(rcondFloppy) {
    if (!deferFactor) factorize();
}

template <int D>
void LinearResponse<D>::factorize() {
    if (m_factored) return;
    m_factored = true;
    const SparseMat& K = m_hessian.blocks.Kpp;
    if (K.rows() == 0) return;
    // orderings on the node graph; with node positions, the geometric nested dissection
    m_chol->analyze(K, m_ordering, D, m_coords.fractional.cols() > 0 ? &m_coords : nullptr);
    m_rigid = m_chol->factorize(K) && m_chol->rcond() >= m_rcondFloppy;
}

template <int D>
MatX LinearResponse<D>::solveReduced(const MatX& B) const {
    MARGINAL_CHECK(m_rigid, "linear response: K_pp is not positive definite (floppy system)");
    return m_chol->solve(B);
}

template <int D>
const MatX& LinearResponse<D>::strainSolution() const {
    if (!m_haveStrainSolution) {
        m_strainSolution = solveReduced(m_hessian.blocks.Kpe);
        m_haveStrainSolution = true;
    }
    return m_strainSolution;
}

template <int D>
MatX LinearResponse<D>::strainQuadraticForm() const {
    MARGINAL_CHECK(m_rigid, "linear response: K_pp is not positive definite (floppy system)");
    const MatX& Kpe = m_hessian.blocks.Kpe;
    if (m_haveStrainSolution) return Kpe.transpose() * m_strainSolution;
    const MatX Y = m_chol->solveForward(Kpe);
    return Y.transpose() * Y;
}

template <int D>
Points<D> LinearResponse<D>::expand(const VecX& reduced) const {
    MARGINAL_CHECK(reduced.size() == m_hessian.map.nDofs, "linear response: reduced vector has {} entries, expected {}",
                   reduced.size(), m_hessian.map.nDofs);
    const Index n = nodes();
    Points<D> field = Points<D>::Zero(D, n);
    Vec<D> mean = Vec<D>::Zero();
    Index active = 0;
    for (Index i = 0; i < n; ++i) {
        if (m_hessian.rattler[i]) continue;
        const Index d = m_hessian.map.dof[i];
        if (d >= 0) field.col(i) = reduced.template segment<D>(d);
        mean += field.col(i);
        ++active;
    }
    if (active > 0) mean /= static_cast<double>(active);
    for (Index i = 0; i < n; ++i)
        if (!m_hessian.rattler[i]) field.col(i) -= mean;
    return field;
}

template <int D>
VecX LinearResponse<D>::reduce(const Points<D>& field) const {
    MARGINAL_CHECK(field.cols() == nodes(), "linear response: field has {} nodes, the system {}", field.cols(),
                   nodes());
    VecX out(m_hessian.map.nDofs);
    for (Index i = 0; i < nodes(); ++i) {
        const Index d = m_hessian.map.dof[i];
        if (d >= 0) out.template segment<D>(d) = field.col(i);
    }
    return out;
}

template <int D>
Points<D> LinearResponse<D>::displacement(const Points<D>& force, Vec<D>* netForce) const {
    MARGINAL_CHECK(force.cols() == nodes(), "body force field has {} nodes, the system {}", force.cols(), nodes());
    MARGINAL_CHECK(force.allFinite(), "body force field has non-finite entries");
    Vec<D> mean = Vec<D>::Zero();
    Index active = 0;
    for (Index i = 0; i < nodes(); ++i)
        if (!m_hessian.rattler[i]) {
            mean += force.col(i);
            ++active;
        }
    if (active > 0) mean /= static_cast<double>(active);
    if (netForce) *netForce = mean * static_cast<double>(active);
    Points<D> balanced = force;
    for (Index i = 0; i < nodes(); ++i) balanced.col(i) -= mean;
    const VecX u = solveReduced(MatX(reduce(balanced))).col(0);
    return expand(u);
}

template <int D>
Points<D> LinearResponse<D>::nonAffine(Index a) const {
    MARGINAL_CHECK(a >= 0 && a < m_strains.size(), "strain column {} out of range (0..{})", a, m_strains.size() - 1);
    return expand(-strainSolution().col(a));
}

template class LinearResponse<2>;
template class LinearResponse<3>;
template NodeCoordinates nodeCoordinates<2>(const InteractionTerms<2>&, const DofMap&);
template NodeCoordinates nodeCoordinates<3>(const InteractionTerms<3>&, const DofMap&);

}  // namespace marginal
