// Shift-invert Lanczos for the lowest modes: see include/marginal/modes/ShiftInvert.hpp.
#include "marginal/modes/ShiftInvert.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include <Spectra/SymEigsShiftSolver.h>

#include "marginal/core/Rng.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Spectra's shift-solve operator concept: y = P (K - sigma 1)^-1 P x.
template <int D>
class ProjectedShiftSolve {
public:
    using Scalar = double;

    ProjectedShiftSolve(const ModeProblem<D>& p, double sigma, const PseudoInverse<D>* pinv) : m_n(p.dofs()) {
        if (sigma == 0.0) {
            if (!pinv) {
                m_ownPinv = std::make_unique<PseudoInverse<D>>(p);
                pinv = m_ownPinv.get();
            }
            m_pinv = pinv;
            MARGINAL_CHECK(m_pinv->ok(), "lowest modes: the Hessian is floppy (singular beyond the {} translations)",
                           D);
            m_stats = m_pinv->stats();
        } else {
            MARGINAL_CHECK(sigma < 0.0, "lowest modes: the shift sigma must be <= 0 (got {})", sigma);
            m_chol = std::make_unique<SparseCholesky>();
            m_chol->analyze(p.hessian.blocks.Kpp);
            m_chol->factorize(p.hessian.blocks.Kpp, -sigma);
            MARGINAL_CHECK(m_chol->ok(), "lowest modes: K - sigma 1 is not positive definite (sigma = {}): "
                                         "the configuration is unstable", sigma);
            m_stats = m_chol->stats();
        }
    }

    Eigen::Index rows() const { return m_n; }
    Eigen::Index cols() const { return m_n; }
    void set_shift(double) {}  // fixed at construction (the factorization)

    void perform_op(const double* xIn, double* yOut) const {
        VecX x = Eigen::Map<const VecX>(xIn, m_n);
        VecX y;
        if (m_pinv) {
            y = m_pinv->solve(x);
        } else {
            removeTranslations<D>(x);
            y = m_chol->solve(x);
            removeTranslations<D>(y);
        }
        Eigen::Map<VecX>(yOut, m_n) = y;
    }

    const CholeskyStats& stats() const { return m_stats; }

private:
    Index m_n;
    const PseudoInverse<D>* m_pinv = nullptr;
    std::unique_ptr<PseudoInverse<D>> m_ownPinv;
    std::unique_ptr<SparseCholesky> m_chol;
    CholeskyStats m_stats;
};
}  // namespace

template <int D>
LowestModes lowestModes(const ModeProblem<D>& p, const LowestModesOptions& opt, const PseudoInverse<D>* pinv) {
    const double t0 = now();
    const Index n = p.dofs();
    const Index M = p.modeCount();
    MARGINAL_CHECK(opt.k >= 1, "--k must be at least 1 (got {})", opt.k);
    MARGINAL_CHECK(opt.k < M, "--k = {} modes requested, but the system has only {} non-zero modes "
                              "(use the dense path)", opt.k, M);
    LowestModes out;
    ProjectedShiftSolve<D> op(p, opt.sigma, pinv);
    out.factorSeconds = now() - t0;
    out.cholesky = op.stats();
    Index ncv = opt.ncv > 0 ? opt.ncv : std::max(2 * opt.k + 1, opt.k + 20);
    ncv = std::min(ncv, M);
    MARGINAL_CHECK(ncv > opt.k, "lowest modes: Krylov dimension {} must exceed k = {}", ncv, opt.k);
    Spectra::SymEigsShiftSolver<ProjectedShiftSolve<D>> eigs(op, opt.k, ncv, opt.sigma);
    VecX start(n);
    Rng rng(12345, 7);
    for (Index i = 0; i < n; ++i) start[i] = rng.uniform(-1.0, 1.0);
    removeTranslations<D>(start);
    eigs.init(start.data());
    eigs.compute(Spectra::SortRule::LargestMagn, opt.maxRestarts, opt.tol);
    if (eigs.info() != Spectra::CompInfo::Successful)
        throw ConvergenceError(fmt::format("shift-invert Lanczos did not converge: {} modes, ncv = {}, "
                                           "{} restarts, {} solves (raise --ncv or lower --k)",
                                           opt.k, ncv, eigs.num_iterations(), eigs.num_operations()));
    const VecX ev = eigs.eigenvalues();
    const MatX vec = eigs.eigenvectors();
    // ascending order
    std::vector<Index> order(ev.size());
    for (Index i = 0; i < ev.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](Index a, Index b) { return ev[a] < ev[b]; });
    out.eigenvalues.resize(ev.size());
    out.vectors.resize(n, ev.size());
    for (Index i = 0; i < ev.size(); ++i) {
        out.eigenvalues[i] = ev[order[i]];
        out.vectors.col(i) = vec.col(order[i]).normalized();
    }
    for (Index i = 0; i < ev.size(); ++i) {
        const VecX r = p.K * out.vectors.col(i) - out.eigenvalues[i] * out.vectors.col(i);
        out.maxResidual = std::max(out.maxResidual, r.norm());
    }
    out.restarts = eigs.num_iterations();
    out.operations = eigs.num_operations();
    out.seconds = now() - t0;
    return out;
}

template LowestModes lowestModes<2>(const ModeProblem<2>&, const LowestModesOptions&, const PseudoInverse<2>*);
template LowestModes lowestModes<3>(const ModeProblem<3>&, const LowestModesOptions&, const PseudoInverse<3>*);

}  // namespace marginal
