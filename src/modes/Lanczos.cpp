// Lanczos quadrature: see include/marginal/modes/Lanczos.hpp.
#include "marginal/modes/Lanczos.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>
#include <lapacke.h>

#include "marginal/core/Check.hpp"
#include "marginal/modes/ModeProblem.hpp"

namespace marginal {

namespace {
void project(VecX& x, int d) {
    if (d == 2) removeTranslations<2>(x);
    else if (d == 3) removeTranslations<3>(x);
}

// Eigen-decomposition of the symmetric tridiagonal matrix (diag, off).
// Eigen's implicit QR has a fixed iteration budget, which a Jacobi matrix from Lanczos
// without reorthogonalization can exhaust: its Ritz values come in tight clusters (the
// spurious copies of converged eigenvalues). LAPACK's dstedc (divide and conquer, with
// deflation of such clusters) then takes over.
Quadrature tridiagonalQuadrature(const VecX& diag, const VecX& off, double mass) {
    Quadrature q;
    const Index m = diag.size();
    if (m == 0) return q;
    Eigen::SelfAdjointEigenSolver<MatX> es;
    VecX sub = off.head(m - 1);
    es.computeFromTridiagonal(diag, sub, Eigen::ComputeEigenvectors);
    if (es.info() == Eigen::Success) {
        q.nodes = es.eigenvalues();
        q.weights = mass * es.eigenvectors().row(0).transpose().cwiseAbs2();
        return q;
    }
    VecX d = diag, e = sub;
    MatX Z(m, m);
    const lapack_int info = LAPACKE_dstevd(LAPACK_COL_MAJOR, 'V', static_cast<lapack_int>(m), d.data(), e.data(),
                                           Z.data(), static_cast<lapack_int>(m));
    MARGINAL_CHECK(info == 0, "Gauss quadrature: eigenvalues of the {} x {} Jacobi matrix did not converge (Eigen QR "
                              "and LAPACK dstevd, info {})", m, m, info);
    q.nodes = d;
    q.weights = mass * Z.row(0).transpose().cwiseAbs2();
    return q;
}
}  // namespace

LanczosResult lanczos(const LinearOperator& K, const VecX& start, const LanczosOptions& opt) {
    const Index n = start.size();
    MARGINAL_CHECK(opt.steps >= 1, "Lanczos needs at least one step (got {})", opt.steps);
    LanczosResult res;
    VecX q = start;
    if (opt.projectTranslations) project(q, opt.projectTranslations);
    res.startNorm2 = q.squaredNorm();
    MARGINAL_CHECK(res.startNorm2 > 0.0, "Lanczos: the start vector is zero (after removing translations)");
    const Index m = std::min<Index>(opt.steps, n);
    q /= std::sqrt(res.startNorm2);
    MatX Q;
    if (opt.reorthogonalize) Q.resize(n, m);
    VecX qPrev = VecX::Zero(n), w(n);
    std::vector<double> alpha, beta;
    double betaPrev = 0.0, scale = 0.0;
    for (Index k = 0; k < m; ++k) {
        if (opt.reorthogonalize) Q.col(k) = q;
        K(q, w);
        const double a = q.dot(w);
        w.noalias() -= a * q;
        if (k > 0) w.noalias() -= betaPrev * qPrev;
        if (opt.reorthogonalize) {
            for (int pass = 0; pass < 2; ++pass) {
                const VecX h = Q.leftCols(k + 1).transpose() * w;
                w.noalias() -= Q.leftCols(k + 1) * h;
            }
        }
        if (opt.projectTranslations) project(w, opt.projectTranslations);
        const double b = w.norm();
        alpha.push_back(a);
        beta.push_back(b);
        scale = std::max(scale, std::abs(a));
        if (b <= opt.breakdownTol * scale) {
            res.breakdown = true;
            break;
        }
        qPrev.swap(q);
        q = w / b;
        betaPrev = b;
    }
    res.alpha = Eigen::Map<const VecX>(alpha.data(), static_cast<Index>(alpha.size()));
    res.beta = Eigen::Map<const VecX>(beta.data(), static_cast<Index>(beta.size()));
    return res;
}

std::vector<LanczosResult> lanczosLockstep(const BlockOperator& K, const MatX& starts, const LanczosOptions& opt) {
    const Index n = starts.rows(), nr = starts.cols();
    MARGINAL_CHECK(opt.steps >= 1, "Lanczos needs at least one step (got {})", opt.steps);
    MARGINAL_CHECK(nr >= 1, "lockstep Lanczos needs at least one start vector");
    std::vector<LanczosResult> res(static_cast<size_t>(nr));
    MatX Qk = starts;  // current Lanczos vector of every run
    std::vector<double> betaPrev(nr, 0.0), scale(nr, 0.0);
    std::vector<bool> active(nr, true);
    std::vector<std::vector<double>> alpha(nr), beta(nr);
    VecX q;
    for (Index r = 0; r < nr; ++r) {
        q = Qk.col(r);
        if (opt.projectTranslations) project(q, opt.projectTranslations);
        res[r].startNorm2 = q.squaredNorm();
        MARGINAL_CHECK(res[r].startNorm2 > 0.0, "Lanczos: start vector {} is zero (after removing translations)", r);
        Qk.col(r) = q / std::sqrt(res[r].startNorm2);
    }
    const Index m = std::min<Index>(opt.steps, n);
    std::vector<MatX> basis(opt.reorthogonalize ? nr : 0);
    for (auto& B : basis) B.resize(n, m);
    MatX Qprev = MatX::Zero(n, nr), W(n, nr);
    VecX w;
    for (Index k = 0; k < m; ++k) {
        K(Qk, W);
        Index running = 0;
        for (Index r = 0; r < nr; ++r) {
            if (!active[r]) continue;
            if (opt.reorthogonalize) basis[r].col(k) = Qk.col(r);
            w = W.col(r);
            const double a = Qk.col(r).dot(w);
            w.noalias() -= a * Qk.col(r);
            if (k > 0) w.noalias() -= betaPrev[r] * Qprev.col(r);
            if (opt.reorthogonalize) {
                for (int pass = 0; pass < 2; ++pass) {
                    const VecX h = basis[r].leftCols(k + 1).transpose() * w;
                    w.noalias() -= basis[r].leftCols(k + 1) * h;
                }
            }
            if (opt.projectTranslations) project(w, opt.projectTranslations);
            const double b = w.norm();
            alpha[r].push_back(a);
            beta[r].push_back(b);
            scale[r] = std::max(scale[r], std::abs(a));
            if (b <= opt.breakdownTol * scale[r]) {
                res[r].breakdown = true;
                active[r] = false;
                continue;
            }
            Qprev.col(r) = Qk.col(r);
            Qk.col(r) = w / b;
            betaPrev[r] = b;
            ++running;
        }
        if (running == 0) break;
    }
    for (Index r = 0; r < nr; ++r) {
        res[r].alpha = Eigen::Map<const VecX>(alpha[r].data(), static_cast<Index>(alpha[r].size()));
        res[r].beta = Eigen::Map<const VecX>(beta[r].data(), static_cast<Index>(beta[r].size()));
    }
    return res;
}

LanczosResult truncated(const LanczosResult& l, Index steps) {
    if (steps >= l.steps()) return l;
    MARGINAL_CHECK(steps >= 1, "truncated Lanczos run needs at least one step");
    LanczosResult t;
    t.alpha = l.alpha.head(steps);
    t.beta = l.beta.head(steps);
    t.startNorm2 = l.startNorm2;
    return t;
}

Quadrature gaussQuadrature(const LanczosResult& l) { return tridiagonalQuadrature(l.alpha, l.beta, l.startNorm2); }

Quadrature gaussRadauQuadrature(const LanczosResult& l, double a) {
    const Index m = l.steps();
    if (l.breakdown) return gaussQuadrature(l);  // the Gauss rule is already exact
    // (T_m - a I) delta = beta_m^2 e_m, alpha_{m+1} = a + delta_m: T_{m+1} has eigenvalue a.
    const double bm = l.beta[m - 1];
    VecX diag = l.alpha.array() - a;
    VecX rhs = VecX::Zero(m);
    rhs[m - 1] = bm * bm;
    // tridiagonal solve (Thomas algorithm; T_m - a I is positive definite for a < theta_min)
    VecX c(m), d(m);
    double denom = diag[0];
    MARGINAL_CHECK(denom != 0.0, "Gauss-Radau: singular shifted Jacobi matrix");
    c[0] = m > 1 ? l.beta[0] / denom : 0.0;
    d[0] = rhs[0] / denom;
    for (Index k = 1; k < m; ++k) {
        denom = diag[k] - l.beta[k - 1] * c[k - 1];
        MARGINAL_CHECK(denom != 0.0, "Gauss-Radau: singular shifted Jacobi matrix");
        c[k] = k + 1 < m ? l.beta[k] / denom : 0.0;
        d[k] = (rhs[k] - l.beta[k - 1] * d[k - 1]) / denom;
    }
    double delta = d[m - 1];  // last component of the solution (back substitution not needed)
    VecX alpha(m + 1), beta(m + 1);
    alpha.head(m) = l.alpha;
    alpha[m] = a + delta;
    beta.head(m) = l.beta;
    beta[m] = 0.0;
    return tridiagonalQuadrature(alpha, beta, l.startNorm2);
}

InverseBounds inverseMomentBounds(const LanczosResult& l, double a) {
    MARGINAL_CHECK(a > 0.0, "Gauss-Radau bound needs a positive lower spectral bound (got {})", a);
    InverseBounds b;
    const Quadrature g = gaussQuadrature(l);
    b.lower = (g.weights.array() / g.nodes.array()).sum();
    const Quadrature r = gaussRadauQuadrature(l, a);
    b.upper = (r.weights.array() / r.nodes.array()).sum();
    return b;
}

}  // namespace marginal
