// Zero-mode counting: see include/marginal/linear/ZeroModes.hpp.
#include "marginal/linear/ZeroModes.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Eigenvalues>
#include <Spectra/SymEigsShiftSolver.h>

#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

namespace {

// Spectra's shift-solve operator y = (A - sigma I)^-1 x, through one CHOLMOD factorization.
class ShiftSolve {
public:
    using Scalar = double;
    ShiftSolve(const SparseMat& upper) : m_upper(upper) {}
    Index rows() const { return m_upper.rows(); }
    Index cols() const { return m_upper.rows(); }
    void set_shift(double sigma) {
        if (m_chol && sigma == m_sigma) return;  // same shift: keep the factorization
        m_sigma = sigma;
        // try LL^T first (K - sigma I positive definite for a semidefinite K), else LDL^T
        m_chol = std::make_unique<SparseCholesky>(SparseCholesky::Kind::Cholesky);
        m_chol->analyze(m_upper);
        m_below = 0;
        if (m_chol->factorize(m_upper, -sigma)) return;
        m_chol = std::make_unique<SparseCholesky>(SparseCholesky::Kind::LDLT);
        m_chol->analyze(m_upper);
        MARGINAL_CHECK(m_chol->factorize(m_upper, -sigma),
                       "zero-mode count: K - sigma I (sigma = {}) has a zero pivot", sigma);
        m_below = m_chol->inertia().negative;  // Sylvester: eigenvalues of K below sigma
    }
    /// Number of eigenvalues below the shift (from the inertia of K - sigma I).
    Index below() const { return m_below; }
    void perform_op(const double* x, double* y) const {
        const VecX in = Eigen::Map<const VecX>(x, rows());
        Eigen::Map<VecX>(y, rows()) = m_chol->solve(in);
    }

private:
    const SparseMat& m_upper;
    std::unique_ptr<SparseCholesky> m_chol;
    Index m_below = 0;
    double m_sigma = 0.0;
};

double gershgorin(const SparseMat& upper) {
    VecX row = VecX::Zero(upper.rows());
    for (int c = 0; c < upper.outerSize(); ++c)
        for (SparseMat::InnerIterator it(upper, c); it; ++it) {
            row[it.row()] += std::abs(it.value());
            if (it.row() != it.col()) row[it.col()] += std::abs(it.value());
        }
    return row.size() ? row.maxCoeff() : 0.0;
}

}  // namespace

ZeroModeCount countZeroModes(const SparseMat& upper, const ZeroModeOptions& opt) {
    ZeroModeCount out;
    const Index n = upper.rows();
    if (n == 0) return out;
    if (n <= opt.denseLimit) {
        const SparseMat full = upper.selfadjointView<Eigen::Upper>();
        Eigen::SelfAdjointEigenSolver<MatX> es(MatX(full), Eigen::EigenvaluesOnly);
        const VecX& ev = es.eigenvalues();
        out.scale = std::max(ev.cwiseAbs().maxCoeff(), 1e-300);
        for (Index i = 0; i < n; ++i) {
            if (std::abs(ev[i]) <= opt.tol * out.scale) ++out.zero;
            else if (ev[i] < 0.0) ++out.negative;
        }
        out.lowest = ev.head(std::min<Index>(n, std::max<Index>(out.zero + out.negative + 4, 8)));
        out.method = "dense eigenvalues";
        return out;
    }
    out.scale = std::max(gershgorin(upper), 1e-300);
    const double sigma = -opt.shift * out.scale;
    const double cut = opt.tol * out.scale;
    ShiftSolve op(upper);
    for (Index nev = std::min<Index>(16, n - 2);; nev = std::min<Index>(4 * nev, std::min(opt.maxModes, n - 2))) {
        const Index ncv = std::min<Index>(n, std::max<Index>(2 * nev + 1, nev + 20));
        Spectra::SymEigsShiftSolver<ShiftSolve> eigs(op, nev, ncv, sigma);
        eigs.init();
        eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge);
        MARGINAL_CHECK(eigs.info() == Spectra::CompInfo::Successful,
                       "zero-mode count: shift-invert Lanczos did not converge ({} eigenvalues near {})", nev,
                       sigma);
        VecX ev = eigs.eigenvalues();
        std::sort(ev.data(), ev.data() + ev.size());
        // negatives: all those below sigma (inertia), plus those found in [sigma, -cut)
        out.zero = 0;
        out.negative = op.below();
        for (Index i = 0; i < ev.size(); ++i) {
            if (std::abs(ev[i]) <= cut) ++out.zero;
            else if (ev[i] < 0.0 && ev[i] >= sigma) ++out.negative;
        }
        out.lowest = ev;
        out.method = "shift-invert Lanczos (Spectra), nev = " + std::to_string(nev);
        // done once the largest eigenvalue found is a clearly positive, non-zero one
        if (ev[ev.size() - 1] > cut) break;
        if (nev >= std::min(opt.maxModes, n - 2)) {
            out.complete = false;
            break;
        }
    }
    return out;
}

}  // namespace marginal
