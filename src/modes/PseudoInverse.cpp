// Pseudo-inverse solves through a pinned factorization: see
// include/marginal/modes/PseudoInverse.hpp.
#include "marginal/modes/PseudoInverse.hpp"

namespace marginal {

template <int D>
PseudoInverse<D>::PseudoInverse(const ModeProblem<D>& p, double rcondFloppy) : m_n(p.dofs()) {
    if (m_n <= D) return;
    const SparseMat& upper = p.hessian.blocks.Kpp;
    const SparseMat pinned = upper.bottomRightCorner(m_n - D, m_n - D);
    m_chol.compute(pinned);
    m_ok = m_chol.ok() && m_chol.rcond() >= rcondFloppy;
}

template <int D>
MatX PseudoInverse<D>::solve(const MatX& B) const {
    MARGINAL_CHECK(m_ok, "PseudoInverse: the Hessian is singular beyond its translations (floppy)");
    MARGINAL_CHECK(B.rows() == m_n, "PseudoInverse: right-hand side has {} rows, expected {}", B.rows(), m_n);
    MatX rhs = B;
    VecX col;
    for (Index c = 0; c < rhs.cols(); ++c) {
        col = rhs.col(c);
        removeTranslations<D>(col);
        rhs.col(c) = col;
    }
    MatX Y = MatX::Zero(m_n, B.cols());
    Y.bottomRows(m_n - D) = m_chol.solve(MatX(rhs.bottomRows(m_n - D)));
    for (Index c = 0; c < Y.cols(); ++c) {
        col = Y.col(c);
        removeTranslations<D>(col);
        Y.col(c) = col;
    }
    return Y;
}

template <int D>
VecX PseudoInverse<D>::solve(const VecX& b) const {
    return solve(MatX(b)).col(0);
}

template class PseudoInverse<2>;
template class PseudoInverse<3>;

}  // namespace marginal
