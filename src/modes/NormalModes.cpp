// Normal-mode analysis, dense and Lanczos routes: see include/marginal/modes/NormalModes.hpp.
#include "marginal/modes/NormalModes.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "marginal/linear/Elasticity.hpp"
#include "marginal/modes/Gruneisen.hpp"
#include "marginal/modes/ModeProperties.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Observables of the listed modes V [n, k] with eigenvalues lambda [k].
template <int D>
void describeModes(const ModeProblem<D>& p, const MatX& V, const VecX& lambda, const ModesOptions& opt,
                   const PseudoInverse<D>* pinv, ModesAnalysis<D>& a) {
    a.eigenvalues = lambda;
    a.omega = lambda.cwiseMax(0.0).cwiseSqrt();
    a.couplings = modeCouplings(p, V);
    a.participation = participationRatios<D>(V);
    a.normalFraction = contactNormalFractions(p, V);
    a.maxResidual = maxResidual(p, V, lambda);
    if (opt.gruneisen && !p.hasAngles && !a.floppy) {
        a.gruneisen = gruneisenFromDerivatives(
            eigenvalueStrainDerivatives(p, V, volumetricPairRates(p, true, pinv)), lambda);
        a.gruneisenAffine = gruneisenFromDerivatives(
            eigenvalueStrainDerivatives(p, V, volumetricPairRates(p, false, pinv)), lambda);
    }
    if (opt.keepVectors) a.vectors = V;
}

// Sum rule (2): 1/G = V sum_m psi_m,g^2 / lambda_m over the non-zero modes of the extended
// Hessian on (u, gamma).
template <int D>
double extendedModesModulus(const ModeProblem<D>& p, const ModesOptions& opt, ModesAnalysis<D>& a) {
    const Index n = p.dofs();
    MatX E = MatX::Zero(n + 1, n + 1);
    E.topLeftCorner(n, n) = MatX(p.K);
    const VecX b = p.coupling(ModeProblem<D>::kSimpleShear);
    E.col(n).head(n) = b;
    E.row(n).head(n) = b.transpose();
    E(n, n) = p.bornTerm(ModeProblem<D>::kSimpleShear);
    DenseEigenStats st;
    const VecX w = symmetricEigen(E, opt.driver, &st);
    a.extendedSeconds = st.seconds;
    const double scale = w.cwiseAbs().maxCoeff();
    double s = 0.0;
    Index dropped = 0;
    for (Index m = 0; m <= n; ++m) {
        if (w[m] <= opt.zeroTol * scale) {
            ++dropped;
            continue;
        }
        s += E(n, m) * E(n, m) / w[m];
    }
    if (dropped != D) return kNaN;  // not the D translations alone: the rule does not apply
    return 1.0 / (p.volume * s);
}

template <int D>
void denseRoute(const ModeProblem<D>& p, const ModesOptions& opt, ModesAnalysis<D>& a) {
    const Index n = p.dofs();
    a.method = "dense";
    a.denseBytes = denseEigenBytes(n, opt.driver) + (opt.extended ? denseEigenBytes(n + 1, opt.driver) : 0.0);
    MatX A = MatX(p.K);
    DenseEigenStats st;
    const VecX w = symmetricEigen(A, opt.driver, &st);
    a.eigenSeconds = st.seconds;
    a.driver = st.driver;
    const double scale = w.cwiseAbs().maxCoeff();
    Index first = 0;  // first eigenvalue above zero
    while (first < n && w[first] <= opt.zeroTol * scale) {
        if (w[first] < -opt.zeroTol * scale) ++a.nNegative;
        ++first;
    }
    a.droppedEigenvalues = w.head(first);
    const Index M = n - first;
    a.nModes = M;
    a.nZeroModes = std::max<Index>(0, first - a.nNegative - D);
    a.floppy = a.nNegative > 0 || a.nZeroModes > 0;
    const MatX V = A.rightCols(M);
    const VecX lambda = w.tail(M);
    std::unique_ptr<PseudoInverse<D>> pinv;
    if (!a.floppy && opt.gruneisen && !p.hasAngles) pinv = std::make_unique<PseudoInverse<D>>(p);
    if (pinv && !pinv->ok()) a.floppy = true;  // rcond says singular although the spectrum did not
    describeModes(p, V, lambda, opt, pinv.get(), a);
    if (n <= 4096) a.orthonormality = orthonormalityDefect(V);
    a.dosExact = Quadrature{lambda, VecX::Constant(M, 1.0 / M)};
    a.dlambda2Exact = Quadrature{lambda, a.couplings.col(0).array().square() / M};
    a.omegaMin = a.omega[0];
    a.omegaMax = a.omega[M - 1];
    if (a.floppy) return;
    const double V0 = p.volume;
    a.G.fromModes = schurFromModes(p.bornTerm(0), a.couplings.col(0), lambda) / V0;
    a.Gpure.fromModes = schurFromModes(p.bornTerm(1), a.couplings.col(1), lambda) / (4.0 * V0);
    a.K.fromModes = schurFromModes(p.bornTerm(2), a.couplings.col(2), lambda) / (D * D * V0);
    for (auto* r : {&a.G, &a.Gpure, &a.K}) r->fromModesLower = r->fromModesUpper = r->fromModes;
    a.G.fromExtendedModes = opt.extended ? extendedModesModulus(p, opt, a) : kNaN;
}

template <int D>
void lanczosRoute(const ModeProblem<D>& p, const ModesOptions& opt, ModesAnalysis<D>& a) {
    const Index n = p.dofs();
    a.method = "lanczos";
    a.exactMeasures = false;
    a.nModes = p.modeCount();
    double t = now();
    PseudoInverse<D> pinv(p);
    if (!pinv.ok()) {
        a.floppy = true;
        a.nZeroModes = -1;  // singular beyond the translations; not resolved iteratively
        return;
    }
    a.lowest = lowestModes(p, opt.lowest, &pinv);
    a.lowestSeconds = now() - t;
    describeModes(p, a.lowest.vectors, a.lowest.eigenvalues, opt, &pinv, a);
    a.orthonormality = orthonormalityDefect(a.lowest.vectors);
    if (!opt.keepVectors) a.lowest.vectors.resize(0, 0);
    const double lambda1 = a.lowest.eigenvalues[0];
    MARGINAL_CHECK(lambda1 > 0.0, "lowest modes: non-positive lowest eigenvalue {} (unstable configuration)",
                   lambda1);

    // NOTE: column-major K, so Eigen does not parallelize the product with OpenMP: the
    // product is memory bound, and on an oversubscribed machine an OpenMP region per
    // Lanczos step was measured 15x slower than one thread (N = 16384, load 19 on 2 cores).
    const SparseMat& Kc = p.K;
    const LinearOperator K = [&Kc](const VecX& x, VecX& y) { y.noalias() = Kc * x; };

    // D Lambda^2 measure from the simple-shear coupling vector
    t = now();
    LanczosOptions lo;
    lo.steps = opt.measureSteps;
    lo.reorthogonalize = opt.measureReorth < 0 ? static_cast<double>(n) * opt.measureSteps <= 1e7
                                               : opt.measureReorth == 1;
    lo.projectTranslations = D;
    const LanczosResult l = lanczos(K, p.coupling(ModeProblem<D>::kSimpleShear), lo);
    a.measureStepsDone = l.steps();
    a.measureReorthogonalized = lo.reorthogonalize;
    a.lanczosBytes = lo.reorthogonalize ? 8.0 * n * l.steps() : 8.0 * 4 * n;
    const Quadrature q = gaussQuadrature(l);
    // lower spectral bound for Gauss-Radau: the lowest eigenvalue, less its uncertainty
    const InverseBounds ib = inverseMomentBounds(l, lambda1 * (1.0 - 1e-9));
    const double born = p.bornTerm(ModeProblem<D>::kSimpleShear);
    a.G.fromModes = (born - ib.lower) / p.volume;        // Gauss
    a.G.fromModesUpper = (born - ib.lower) / p.volume;
    a.G.fromModesLower = (born - ib.upper) / p.volume;   // Gauss-Radau
    a.G.fromExtendedModes = kNaN;
    a.Gpure.fromModes = a.Gpure.fromModesLower = a.Gpure.fromModesUpper = a.Gpure.fromExtendedModes = kNaN;
    a.K.fromModes = a.K.fromModesLower = a.K.fromModesUpper = a.K.fromExtendedModes = kNaN;
    a.dlambda2Run = l;
    a.measureSeconds = now() - t;

    // the same measure on K^+ (low frequencies)
    const LinearOperator Kinv = [&pinv](const VecX& x, VecX& y) { y = pinv.solve(x); };
    const BlockOperator KinvBlock = [&pinv](const MatX& X, MatX& Y) { Y = pinv.solve(X); };
    if (opt.inverseSteps > 0) {
        t = now();
        LanczosOptions li = lo;
        li.steps = opt.inverseSteps;
        li.reorthogonalize = opt.measureReorth < 0 ? static_cast<double>(n) * opt.inverseSteps <= 1e7
                                                   : opt.measureReorth == 1;
        a.dlambda2InverseRun = lanczos(Kinv, p.coupling(ModeProblem<D>::kSimpleShear), li);
        if (li.reorthogonalize) a.lanczosBytes = std::max(a.lanczosBytes, 8.0 * n * opt.inverseSteps);
        a.measureInverseSeconds = now() - t;
    }

    // DOS by stochastic Lanczos quadrature, on K and on K^+ with the same random vectors.
    // On K^+ the n_v runs advance in lockstep: one multi-right-hand-side solve per step
    // reads the Cholesky factor once for all of them (N = 65536: 0.14 s for 10 right-hand
    // sides against 0.31 s for 10 single solves). On K the runs go one after the other:
    // a single sparse product with its three vectors stays in cache, and was measured as
    // fast per vector as a block product (1.7 ms against 2.1-2.4 ms per vector).
    t = now();
    const double nv = static_cast<double>(opt.slq.vectors);
    const SlqResult slq = stochasticLanczosQuadrature(K, n, D, opt.slq);
    a.dosRuns = slq.runs;
    a.slqMatvecs = slq.matvecs;
    if (opt.slq.reorthogonalize) a.lanczosBytes = std::max(a.lanczosBytes, 8.0 * n * opt.slq.steps * nv);
    a.dosSeconds = now() - t;
    if (opt.slqInverseSteps > 0) {
        t = now();
        SlqOptions si = opt.slq;
        si.steps = opt.slqInverseSteps;
        // full reorthogonalization up to n m = 1e7 per run and 5e7 doubles (400 MB) in all
        const double basis = static_cast<double>(n) * si.steps;
        si.reorthogonalize = opt.measureReorth < 0 ? basis <= 1e7 && basis * nv <= 5e7 : opt.measureReorth == 1;
        if (si.reorthogonalize) a.lanczosBytes = std::max(a.lanczosBytes, 8.0 * basis * nv);
        const SlqResult slqi = stochasticLanczosQuadrature(KinvBlock, n, D, si);
        a.dosInverseRuns = slqi.runs;
        a.slqSolves = slqi.matvecs;
        a.dosInverseSeconds = now() - t;
    }
    a.omegaMin = std::sqrt(lambda1);
    a.omegaMax = std::sqrt(std::max(slq.lambdaMax, q.nodes.maxCoeff()));
}

}  // namespace

template <int D>
ModesAnalysis<D> analyzeModes(const InteractionTerms<D>& terms, const ModesOptions& opt) {
    const double t0 = now();
    ModesAnalysis<D> a;
    a.prestress = opt.prestress;
    const ModeProblem<D> p = buildModeProblem<D>(terms, opt.prestress);
    a.nNodes = p.nNodes;
    a.nActive = p.nActive;
    a.nRattlers = p.hessian.nRattlers;
    a.nContacts = p.hessian.nContacts;
    a.nDofs = p.dofs();
    a.volume = p.volume;
    a.activeNodes = p.activeNodes();
    MARGINAL_CHECK(a.nActive >= 2, "no vibrational modes: {} of {} nodes are rattlers", a.nRattlers, a.nNodes);
    const double V0 = p.volume;
    a.G.affine = p.bornTerm(ModeProblem<D>::kSimpleShear) / V0;
    a.Gpure.affine = p.bornTerm(ModeProblem<D>::kPureShear) / (4.0 * V0);
    a.K.affine = p.bornTerm(ModeProblem<D>::kVolumetric) / (D * D * V0);
    const bool dense =
        opt.method == ModesMethod::Dense || (opt.method == ModesMethod::Auto && p.dofs() <= opt.denseMaxDofs);
    if (dense) denseRoute(p, opt, a);
    else lanczosRoute(p, opt, a);

    for (auto* r : {&a.G, &a.Gpure, &a.K}) r->direct = kNaN;
    if (!a.floppy) {
        const double t = now();
        ElasticityOptions eo;
        eo.assemble.prestress = opt.prestress;
        eo.assemble.removeRattlers = true;
        eo.assemble.pin = true;
        eo.computeCompliance = false;
        const auto el = elasticity<D>(terms, eo);
        if (!el.floppy) {
            a.G.direct = el.G_simple_shear;
            a.Gpure.direct = 0.25 * (el.C(0, 0) + el.C(1, 1) - 2.0 * el.C(0, 1));
            a.K.direct = el.C.topLeftCorner(D, D).sum() / (D * D);
        }
        a.directSeconds = now() - t;
    }
    a.seconds = now() - t0;
    return a;
}

template <int D>
SpectralCurves spectralCurves(const ModesAnalysis<D>& a, const VecX& edges) {
    SpectralCurves c;
    if (a.exactMeasures) {
        c.dos = binExactMeasure(a.dosExact, edges);
        c.dlambda2 = binExactMeasure(a.dlambda2Exact, edges);
    } else {
        const double w = 1.0 / static_cast<double>(a.nModes);
        c.dos = binLanczosMeasures(a.dosRuns, w, edges);
        c.dlambda2 = binLanczosMeasures({a.dlambda2Run}, w, edges);
        if (!a.dosInverseRuns.empty())
            c.dos = combineEstimates(c.dos, binLanczosMeasures(a.dosInverseRuns, w, edges, true));
        if (a.dlambda2InverseRun.steps() > 0)
            c.dlambda2 = combineEstimates(c.dlambda2, binLanczosMeasures({a.dlambda2InverseRun}, w, edges, true));
    }
    return c;
}

template SpectralCurves spectralCurves<2>(const ModesAnalysis<2>&, const VecX&);
template SpectralCurves spectralCurves<3>(const ModesAnalysis<3>&, const VecX&);
template ModesAnalysis<2> analyzeModes<2>(const InteractionTerms<2>&, const ModesOptions&);
template ModesAnalysis<3> analyzeModes<3>(const InteractionTerms<3>&, const ModesOptions&);

}  // namespace marginal
