// Complex shear modulus, its limits and nonlinear drag: see rheology/ComplexModulus.hpp.
#include "marginal/rheology/ComplexModulus.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "marginal/linear/SparseCholesky.hpp"

namespace marginal {

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Blocks of a symmetric matrix given by its upper triangle: A[rows, rows] (upper) and
// A[rows, col] (dense column).
struct Blocks {
    SparseMat upper;  // principal submatrix, upper triangle
    VecX column;      // coupling to `col`
    double corner = 0.0;
};

Blocks blocksOf(const SparseMat& upper, const std::vector<Index>& rows, Index col) {
    std::vector<Index> pos(static_cast<size_t>(upper.rows()), -1);
    for (size_t k = 0; k < rows.size(); ++k) pos[static_cast<size_t>(rows[k])] = static_cast<Index>(k);
    Blocks b;
    b.column = VecX::Zero(static_cast<Index>(rows.size()));
    std::vector<Eigen::Triplet<double, int>> t;
    for (int c = 0; c < upper.outerSize(); ++c)
        for (SparseMat::InnerIterator it(upper, c); it; ++it) {
            const Index r = it.row();
            if (r == col && c == col) b.corner = it.value();
            const Index pr = pos[static_cast<size_t>(r)], pc = pos[static_cast<size_t>(c)];
            if (pr >= 0 && pc >= 0) t.emplace_back(static_cast<int>(pr), static_cast<int>(pc), it.value());
            else if (pr >= 0 && c == col) b.column[pr] += it.value();
            else if (pc >= 0 && r == col) b.column[pc] += it.value();
        }
    const Index m = static_cast<Index>(rows.size());
    for (Index d = 0; d < m; ++d) t.emplace_back(static_cast<int>(d), static_cast<int>(d), 0.0);
    b.upper.resize(m, m);
    b.upper.setFromTriplets(t.begin(), t.end());
    b.upper.makeCompressed();
    return b;
}

double quadratic(const SparseMat& upper, const VecX& x) {
    return x.dot(upper.selfadjointView<Eigen::Upper>() * x);
}

ComplexModulusResult fromSweep(const DampedSystem<2>& sys, TransferSweep sweep) {
    ComplexModulusResult r;
    const Index m = sweep.omega.size();
    r.omega = sweep.omega;
    r.Gp.resize(m);
    r.Gpp.resize(m);
    r.phase.resize(m);
    for (Index w = 0; w < m; ++w) {
        const std::complex<double> G = 1.0 / (sys.volume * sweep.H[w]);
        r.Gp[w] = G.real();
        r.Gpp[w] = G.imag();
        r.phase[w] = std::atan2(G.imag(), G.real());
    }
    r.estimate = sweep.estimate;
    r.method = sweep.method;
    r.sweep = std::move(sweep);
    return r;
}

VecX unitStrain(const DampedSystem<2>& sys) {
    VecX b = VecX::Zero(sys.nDofs);
    b[sys.gammaDof] = 1.0;
    return b;
}

}  // namespace

ModulusLimits modulusLimits(const DampedSystem<2>& sys) {
    ModulusLimits L;
    const Index n = sys.nDofs, g = sys.gammaDof;
    const double V = sys.volume;
    // Static: energy minimum over the translational DOFs (one node pinned if nothing is).
    std::vector<Index> uKeep;
    Index skip = -1;
    if (sys.pinned < 0)
        for (Index i = 0; i < sys.nNodes; ++i)
            if (sys.uDof[static_cast<size_t>(i)] >= 0) { skip = i; break; }
    for (Index i = 0; i < sys.nNodes; ++i) {
        const Index d = sys.uDof[static_cast<size_t>(i)];
        if (d < 0 || i == skip) continue;
        for (int a = 0; a < 2; ++a) uKeep.push_back(d + a);
    }
    L.Q0 = VecX::Zero(n);
    L.Q0[g] = 1.0;
    const Blocks ku = blocksOf(sys.K, uKeep, g);
    if (!uKeep.empty()) {
        SparseCholesky chol;
        chol.compute(ku.upper);
        if (!chol.ok() || !(chol.rcond() > 1e-14)) {
            L.rigid = false;
            L.stable = false;
            return L;
        }
        const VecX X = chol.solve(ku.column);
        L.G_static = (ku.corner - ku.column.dot(X)) / V;
        for (size_t k = 0; k < uKeep.size(); ++k) L.Q0[uKeep[k]] = -X[static_cast<Index>(k)];
    } else {
        L.G_static = ku.corner / V;
    }
    L.stable = L.G_static > 0.0;
    if (sys.pinned < 0) {
        // Stokes drag damps translations: the quasistatic motion has zero mean displacement
        for (int a = 0; a < 2; ++a) {
            double mean = 0.0;
            Index cnt = 0;
            for (Index i = 0; i < sys.nNodes; ++i)
                if (sys.uDof[static_cast<size_t>(i)] >= 0) { mean += L.Q0[sys.uDof[static_cast<size_t>(i)] + a]; ++cnt; }
            mean /= std::max<Index>(cnt, 1);
            for (Index i = 0; i < sys.nNodes; ++i)
                if (sys.uDof[static_cast<size_t>(i)] >= 0) L.Q0[sys.uDof[static_cast<size_t>(i)] + a] -= mean;
        }
    }
    const SparseMat Bfull = symmetricFromUpper(sys.B);
    if (sys.nTheta > 0) {
        // rotations follow the motion so as to dissipate least: B_tt theta = -B_t,rest Q
        std::vector<Index> tKeep;
        for (Index d = sys.nU; d < sys.nU + sys.nTheta; ++d) tKeep.push_back(d);
        const Blocks bt = blocksOf(sys.B, tKeep, g);
        const VecX y = Bfull * L.Q0;
        SparseCholesky chol;
        chol.compute(bt.upper);
        MARGINAL_CHECK(chol.ok(), "rotational damping matrix is singular (a contact network without odd cycles?)");
        VecX rhs(static_cast<Index>(tKeep.size()));
        for (size_t k = 0; k < tKeep.size(); ++k) rhs[static_cast<Index>(k)] = -y[tKeep[k]];
        const VecX th = chol.solve(rhs);
        for (size_t k = 0; k < tKeep.size(); ++k) L.Q0[tKeep[k]] = th[static_cast<Index>(k)];
    }
    L.eta0 = quadratic(sys.B, L.Q0) / V;

    // omega -> infinity: least dissipation over every DOF but gamma.
    std::vector<Index> xKeep;
    for (Index d = 0; d < n; ++d)
        if (d != g) xKeep.push_back(d);
    const Blocks bx = blocksOf(sys.B, xKeep, g);
    L.eta_affine = bx.corner / V;
    if (xKeep.empty()) {
        L.eta_inf = L.eta_affine;
        L.G_inf = ku.corner / V;
    } else {
        SparseCholesky chol;
        chol.compute(bx.upper);
        if (chol.ok()) {
            const VecX X = chol.solve(bx.column);
            L.eta_inf = (bx.corner - bx.column.dot(X)) / V;
            VecX Qi = VecX::Zero(n);
            Qi[g] = 1.0;
            for (size_t k = 0; k < xKeep.size(); ++k) Qi[xKeep[k]] = -X[static_cast<Index>(k)];
            L.G_inf = quadratic(sys.K, Qi) / V;
        } else {
            // some DOF is undamped (e.g. Stokes drag with no fluid term cannot be singular
            // here, but a law without sliding damping on a network can): no finite limit
            L.eta_inf = std::numeric_limits<double>::quiet_NaN();
            L.G_inf = std::numeric_limits<double>::quiet_NaN();
        }
    }
    return L;
}

namespace {

// Method of equivalent damping, one frequency: iterate the element coefficients.
std::complex<double> nonlinearPoint(const DampedSystem<2>& sys, double omega, const ModulusOptions& opt,
                                    const FullPattern& fp, const VecX& kv, ComplexLU& lu, VecX& weights,
                                    int& iterations) {
    const VecX b = unitStrain(sys);
    const VecXcd bc = b.cast<std::complex<double>>();
    const double tauScale = std::pow(sys.options.tau1, opt.alpha - 1.0);  // (tau1 / rho0)^(alpha - 1), rho0 = 1
    for (iterations = 1; iterations <= opt.alphaMaxIterations; ++iterations) {
        const SparseMat Bw = sys.dampingMatrix(weights);
        lu.factorize(kv, omega * fp.gather(Bw));
        const VecXcd x = lu.solve(bc);
        // motion at stress amplitude dsigma: Q* = V dsigma x; element velocity i omega J Q*
        const VecXcd Q = sys.volume * opt.stressAmplitude * x;
        double change = 0.0;
        for (size_t e = 0; e < sys.dampers.size(); ++e) {
            const Damper& d = sys.dampers[e];
            Eigen::Matrix<std::complex<double>, 2, 1> W = Eigen::Matrix<std::complex<double>, 2, 1>::Zero();
            for (int c = 0; c < d.size; ++c) W += d.J.col(c).cast<std::complex<double>>() * Q[d.dofs[c]];
            W *= std::complex<double>(0.0, omega);
            const double target = tauScale * equivalentDampingFactor(opt.alpha, W.real(), W.imag());
            // under-relaxed update in log space (the map contracts; see docs/theory-rheology.md)
            const double next = std::sqrt(weights[static_cast<Index>(e)] * target);
            change = std::max(change, std::abs(std::log(target / weights[static_cast<Index>(e)])));
            weights[static_cast<Index>(e)] = next;
        }
        if (change < opt.alphaTol) return bc.dot(x);  // b real: dot = b^T x
    }
    throw ConvergenceError(fmt::format(
        "equivalent damping (alpha = {}) did not converge at omega = {:.3e} in {} iterations", opt.alpha, omega,
        opt.alphaMaxIterations));
}

}  // namespace

ComplexModulusResult complexModulus(const DampedSystem<2>& sys, const VecX& omega, const ModulusOptions& opt) {
    const double t0 = now();
    MARGINAL_CHECK(opt.alpha > 0.0 && opt.alpha <= 2.0, "--alpha must be in (0, 2] (got {})", opt.alpha);
    const VecX b = unitStrain(sys);
    ComplexModulusResult r;
    if (opt.alpha != 1.0) {
        MARGINAL_CHECK(opt.stressAmplitude > 0.0, "--stress-amplitude must be positive (got {})", opt.stressAmplitude);
        TransferSweep s;
        s.method = "direct";
        s.omega = omega;
        s.H.resize(omega.size());
        s.estimate = VecX::Zero(omega.size());
        const FullPattern fp = FullPattern::of(sys.K);
        const VecX kv = fp.gather(sys.K);
        ComplexLU lu;
        lu.analyze(fp.full);
        VecX weights = VecX::Ones(static_cast<Index>(sys.dampers.size()));
        std::vector<int> its;
        for (Index w = 0; w < omega.size(); ++w) {
            int it = 0;
            s.H[w] = nonlinearPoint(sys, omega[w], opt, fp, kv, lu, weights, it);
            its.push_back(it);
            s.factorizations += it;
        }
        s.factorSeconds = lu.factorSeconds() + lu.analyzeSeconds();
        s.solveSeconds = lu.solveSeconds();
        s.nnzFactor = lu.nnzLU();
        s.ordering = "umfpack";
        r = fromSweep(sys, std::move(s));
        r.iterations = its;
        if (opt.method == ModulusOptions::Method::Fast)
            r.warning = "nonlinear drag (alpha != 1) changes B with every frequency: direct method used";
    } else if (opt.method == ModulusOptions::Method::Fast) {
        TransferSweep s = rationalKrylovTransfer(sys.K, sys.B, b, omega, opt.fast);
        if (s.indefinite) {
            r = fromSweep(sys, directTransfer(sys.K, sys.B, b, omega));
            r.warning = "K + omega B is not positive definite at the lowest frequency (the system is unstable "
                        "under simple shear stress): direct method used";
        } else {
            if (!s.converged) {
                Index w = 0;
                s.estimate.maxCoeff(&w);
                throw ConvergenceError(fmt::format(
                    "fast method: estimated relative error {:.2e} at omega = {:.3e} exceeds the tolerance {:.1e} "
                    "after {} shifts (basis {}, no further growth); use --method direct or a looser --tol",
                    s.maxEstimate, s.omega[w], opt.fast.tol, s.shifts.size(), s.basis));
            }
            r = fromSweep(sys, std::move(s));
        }
    } else {
        r = fromSweep(sys, directTransfer(sys.K, sys.B, b, omega));
    }
    r.seconds = now() - t0;
    return r;
}

MatXcd responseFields(const DampedSystem<2>& sys, const VecX& omega) {
    MatXcd X;
    directTransfer(sys.K, sys.B, unitStrain(sys), omega, &X);
    for (Index w = 0; w < X.cols(); ++w) X.col(w) /= X(sys.gammaDof, w);
    return X;
}

}  // namespace marginal
