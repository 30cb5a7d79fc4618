// The iterative routes against the dense decomposition (second, independent routes):
//  - Lanczos quadrature: the first 2m moments of the Gauss rule equal b^T K^j b from the
//    dense eigenpairs, and Gauss / Gauss-Radau bracket b^T K^+ b;
//  - shift-invert Lanczos: the lowest modes equal the dense ones to 1e-9 (N = 1024,
//    sigma = 0 through the pinned factorization and sigma < 0 with projection);
//  - stochastic Lanczos quadrature: the DOS within its stated error estimate;
//  - the Lanczos route of analyzeModes: G bracket contains the Schur complement;
//  - lockstep Lanczos (the SLQ runs advanced together) reproduces the sequential runs.
#include <cmath>

#include <gtest/gtest.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/modes/Modes.hpp"
#include "marginal/protocols/Relax.hpp"

using namespace marginal;

namespace {

InteractionTerms<2> loadTerms(const std::string& name) {
    const auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}

struct Dense {
    VecX lambda;
    MatX V;
};

Dense denseModes(const ModeProblem<2>& p) {
    MatX A = MatX(p.K);
    const VecX w = symmetricEigen(A);
    const Index M = p.modeCount();
    return {w.tail(M), A.rightCols(M)};
}

LinearOperator opOf(const ModeProblem<2>& p) {
    return [&p](const VecX& x, VecX& y) { y.noalias() = p.K * x; };
}

}  // namespace

TEST(ModesLanczos, GaussRuleMomentsEqualDenseMoments) {
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N128-p1e-3.txt"), true);
    const Dense d = denseModes(p);
    const VecX b = p.coupling(ModeProblem<2>::kSimpleShear);
    const VecX Lam2 = (d.V.transpose() * b).array().square();
    for (bool reorth : {true, false}) {
        LanczosOptions lo;
        lo.steps = 12;
        lo.reorthogonalize = reorth;
        lo.projectTranslations = 2;
        const LanczosResult l = lanczos(opOf(p), b, lo);
        ASSERT_EQ(l.steps(), 12);
        const Quadrature q = gaussQuadrature(l);
        EXPECT_NEAR(q.weights.sum(), b.squaredNorm(), 1e-12 * b.squaredNorm());
        for (int j = 0; j < 2 * lo.steps; ++j) {
            const double exact = (Lam2.array() * d.lambda.array().pow(j)).sum();
            const double gauss = (q.weights.array() * q.nodes.array().pow(j)).sum();
            EXPECT_NEAR(gauss, exact, 1e-10 * std::abs(exact)) << "moment " << j << " reorth " << reorth;
        }
        // Gauss (lower) and Gauss-Radau (upper) bracket b^T K^+ b
        const double inv = (Lam2.array() / d.lambda.array()).sum();
        const InverseBounds ib = inverseMomentBounds(l, d.lambda[0] * (1.0 - 1e-9));
        EXPECT_LE(ib.lower, inv * (1 + 1e-12));
        EXPECT_GE(ib.upper, inv * (1 - 1e-12));
        EXPECT_LT(ib.lower, inv * (1 - 1e-6));  // 12 steps do not converge the inverse moment
        EXPECT_LT(ib.lower, ib.upper);
    }
}

TEST(ModesLanczos, FullLanczosReproducesTheMeasure) {
    // with reorthogonalization and m = n - 2 steps the quadrature is the measure itself
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N64-p1e-2.txt"), false);
    const Dense d = denseModes(p);
    const VecX b = p.coupling(ModeProblem<2>::kSimpleShear);
    LanczosOptions lo;
    lo.steps = p.modeCount();
    lo.projectTranslations = 2;
    const Quadrature q = gaussQuadrature(lanczos(opOf(p), b, lo));
    ASSERT_EQ(q.nodes.size(), d.lambda.size());
    for (Index n = 0; n < q.nodes.size(); ++n) EXPECT_NEAR(q.nodes[n], d.lambda[n], 1e-10);
    const double inv = ((d.V.transpose() * b).array().square() / d.lambda.array()).sum();
    EXPECT_NEAR((q.weights.array() / q.nodes.array()).sum(), inv, 1e-9 * inv);
}

TEST(ModesLanczos, SlqDosWithinErrorEstimate) {
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N128-p1e-3.txt"), true);
    const Dense d = denseModes(p);
    const Index M = d.lambda.size();
    const VecX omega = d.lambda.cwiseSqrt();
    const VecX edges = binEdges(omega[0], omega[M - 1], 20, BinScale::Log);
    const VecX exact = binDensity({omega, VecX::Constant(M, 1.0 / M)}, edges);
    SlqOptions so;
    so.vectors = 40;
    so.steps = 80;
    so.reorthogonalize = true;
    const SlqResult r = stochasticLanczosQuadrature(opOf(p), p.dofs(), 2, so);
    EXPECT_EQ(r.matvecs, 40 * 80);
    const BinnedEstimate e = binLanczosMeasures(r.runs, 1.0 / M, edges);
    Index within = 0, resolved = 0;
    double errMass = 0.0, mass = 0.0;
    EXPECT_NEAR(e.resolution, 0.5 * 3.141592653589793 * omega[M - 1] / 80, 1e-6);
    for (Index b = 0; b < exact.size(); ++b) {
        mass += exact[b] * (edges[b + 1] - edges[b]);
        if (!e.resolved[b]) continue;
        ++resolved;
        const double diff = std::abs(e.density[b] - exact[b]);
        within += diff <= e.error[b];
        EXPECT_LE(diff, 2.0 * e.error[b]) << "bin " << b;  // never far outside
        EXPECT_GT(e.error[b], 0.0);
        errMass += e.error[b] * (edges[b + 1] - edges[b]);
    }
    EXPECT_GE(resolved, 10);
    EXPECT_GE(within, resolved * 9 / 10) << "fewer than 90% of the resolved bins within the stated error";
    // the error estimate is not vacuous
    EXPECT_LT(errMass, 0.3 * mass);
    EXPECT_NEAR(mass, 1.0, 1e-12);

    // the same random vectors on K^+ resolve the low-frequency bins
    const PseudoInverse<2> pinv(p);
    ASSERT_TRUE(pinv.ok());
    const LinearOperator Kinv = [&pinv](const VecX& x, VecX& y) { y = pinv.solve(x); };
    so.steps = 30;
    const SlqResult ri = stochasticLanczosQuadrature(Kinv, p.dofs(), 2, so);
    const BinnedEstimate c = combineEstimates(e, binLanczosMeasures(ri.runs, 1.0 / M, edges, true));
    Index withinC = 0, resolvedC = 0, fromInverse = 0;
    for (Index b = 0; b < exact.size(); ++b) {
        fromInverse += c.source[b];
        if (!c.resolved[b]) continue;
        ++resolvedC;
        withinC += std::abs(c.density[b] - exact[b]) <= c.error[b];
    }
    EXPECT_GE(fromInverse, 3);
    EXPECT_EQ(c.source[0], 1);
    EXPECT_EQ(c.source[exact.size() - 1], 0);
    EXPECT_GE(resolvedC, resolved + 4);
    EXPECT_GE(withinC, resolvedC * 9 / 10);
}

// The Chebyshev-Markov-Stieltjes bound holds for each vector's own spectral measure.
TEST(ModesLanczos, QuadratureBinBoundIsRigorous) {
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N128-p1e-3.txt"), false);
    const Dense d = denseModes(p);
    const VecX omega = d.lambda.cwiseSqrt();
    const VecX edges = binEdges(omega[0] * 0.99, omega[omega.size() - 1] * 1.01, 30, BinScale::Log);
    VecX z = p.coupling(ModeProblem<2>::kPureShear);
    for (Index steps : {8, 25}) {
        LanczosOptions lo;
        lo.steps = steps;
        lo.projectTranslations = 2;
        const Quadrature q = gaussQuadrature(lanczos(opOf(p), z, lo));
        const VecX approx = binMass({q.nodes.cwiseSqrt(), q.weights}, edges);
        const VecX exact = binMass({omega, (d.V.transpose() * z).array().square()}, edges);
        const VecX bound = quadratureBinBound(q.nodes, q.weights, edges);
        for (Index b = 0; b < exact.size(); ++b)
            EXPECT_LE(std::abs(approx[b] - exact[b]), bound[b] * (1 + 1e-9) + 1e-12) << "bin " << b;
    }
}

TEST(ModesLanczos, LanczosRouteBracketsSchurComplement) {
    const auto terms = loadTerms("packing-N128-p1e-3.txt");
    ModesOptions o;
    o.method = ModesMethod::Lanczos;
    o.lowest.k = 8;
    o.measureSteps = 60;
    o.slq.vectors = 4;
    o.slq.steps = 40;
    const auto a = analyzeModes<2>(terms, o);
    ASSERT_FALSE(a.floppy);
    EXPECT_EQ(a.method, "lanczos");
    EXPECT_LE(a.G.fromModesLower, a.G.direct * (1 + 1e-10));
    EXPECT_GE(a.G.fromModesUpper, a.G.direct * (1 - 1e-10));
    o.method = ModesMethod::Dense;
    const auto dn = analyzeModes<2>(terms, o);
    for (Index n = 0; n < 8; ++n) {
        EXPECT_NEAR(a.omega[n], dn.omega[n], 1e-10 * dn.omega[n]);
        EXPECT_NEAR(std::abs(a.couplings(n, 0)), std::abs(dn.couplings(n, 0)), 1e-8);
        EXPECT_NEAR(a.participation[n], dn.participation[n], 1e-8);
        EXPECT_NEAR(a.gruneisen[n], dn.gruneisen[n], 1e-7 * std::max(1.0, std::abs(dn.gruneisen[n])));
    }
}

// N = 1024: the PD network (springs at rest, SPEC 5 without pre-stress) of the N = 64,
// p = 1e-2 reference packing tiled 4 x 4; no minimization, so the test does not depend on
// the packing protocol. (With pre-stress the tiling is unstable: 9 negative modes at
// wavevectors the tile's own cell excludes.) Its modes are Bloch waves of the tile at the
// 16 wavevectors of the supercell, degenerate in +-k pairs, which the overlap check below
// skips. The lowest 12 modes from shift-invert Lanczos equal the dense ones to 1e-9.
TEST(ModesLanczos, ShiftInvertLowestModesEqualDenseN1024Slow) {
    auto tile = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/packing-N64-p1e-2.txt").packing();
    const Mat<2> h = tile.cell.matrix();
    const Index n0 = tile.size();
    for (Index i = 0; i < n0; ++i) tile.positions.col(i) = tile.cell.wrap(tile.positions.col(i));  // one image each
    const int k = 4;
    Packing<2> pk;
    pk.cell = Cell<2>(k * h);
    pk.positions.resize(2, k * k * n0);
    pk.radii.resize(k * k * n0);
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
            const Index t = k * j + i;
            pk.positions.middleCols(t * n0, n0) = tile.positions.colwise() + (i * h.col(0) + j * h.col(1));
            pk.radii.segment(t * n0, n0) = tile.radii;
        }
    ASSERT_EQ(pk.size(), 1024);
    const ModeProblem<2> p = buildModeProblem<2>(termsOf(pk), false);
    const Dense d = denseModes(p);
    for (double sigma : {0.0, -1e-3}) {
        LowestModesOptions lo;
        lo.k = 12;
        lo.sigma = sigma;
        const LowestModes l = lowestModes(p, lo);
        ASSERT_EQ(l.eigenvalues.size(), 12);
        Index separated = 0;
        EXPECT_LT(l.maxResidual, 1e-10);
        for (Index n = 0; n < 12; ++n) {
            EXPECT_NEAR(l.eigenvalues[n], d.lambda[n], 1e-9 * d.lambda[n]) << "sigma " << sigma << " mode " << n;
            const double gapBelow = n > 0 ? d.lambda[n] - d.lambda[n - 1] : d.lambda[n];
            const double gapAbove = d.lambda[n + 1] - d.lambda[n];
            if (std::min(gapBelow, gapAbove) > 1e-4 * d.lambda[n]) {
                EXPECT_GT(std::abs(l.vectors.col(n).dot(d.V.col(n))), 1.0 - 1e-9) << "mode " << n;
                ++separated;
            } else {
                // a degenerate pair: the Lanczos vector lies in the dense pair's plane
                const Index m = gapBelow <= 1e-4 * d.lambda[n] ? n - 1 : n + 1;
                const double a = l.vectors.col(n).dot(d.V.col(n)), b = l.vectors.col(n).dot(d.V.col(m));
                EXPECT_GT(a * a + b * b, 1.0 - 1e-9) << "mode " << n;
            }
        }
        EXPECT_GE(separated, 2) << "sigma " << sigma;
    }
}

// The lockstep runs are the sequential recurrences: from the same random vectors (block
// product on K, multi-right-hand-side solves on K^+) the same Jacobi matrices with
// reorthogonalization, and without it the same first steps and the same Gauss-rule moments
// (later coefficients amplify rounding once Ritz values converge, in both variants alike).
// A run that breaks down early stops without stopping the others.
TEST(ModesLanczos, LockstepRunsEqualSequentialRuns) {
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N128-p1e-3.txt"), true);
    const PseudoInverse<2> pinv(p);
    ASSERT_TRUE(pinv.ok());
    const LinearOperator Kinv = [&pinv](const VecX& x, VecX& y) { y = pinv.solve(x); };
    const BlockOperator Kb = [&p](const MatX& X, MatX& Y) { Y.noalias() = p.K * X; };
    const BlockOperator KinvB = [&pinv](const MatX& X, MatX& Y) { Y = pinv.solve(X); };
    for (bool reorth : {true, false}) {
        SlqOptions so;
        so.vectors = 5;
        so.steps = 40;
        so.reorthogonalize = reorth;
        for (int inverse = 0; inverse < 2; ++inverse) {
            const SlqResult s = stochasticLanczosQuadrature(inverse ? Kinv : opOf(p), p.dofs(), 2, so);
            const SlqResult b = stochasticLanczosQuadrature(inverse ? KinvB : Kb, p.dofs(), 2, so);
            ASSERT_EQ(b.runs.size(), 5u);
            EXPECT_EQ(b.matvecs, s.matvecs);
            for (size_t r = 0; r < 5; ++r) {
                const auto& ls = s.runs[r];
                const auto& lb = b.runs[r];
                ASSERT_EQ(lb.steps(), ls.steps());
                EXPECT_NEAR(lb.startNorm2, ls.startNorm2, 1e-12 * ls.startNorm2);
                const Index k = reorth ? ls.steps() : 6;
                const double a = ls.alpha.cwiseAbs().maxCoeff();
                EXPECT_LT((lb.alpha.head(k) - ls.alpha.head(k)).cwiseAbs().maxCoeff(), 1e-10 * a)
                    << "run " << r << " reorth " << reorth << " inverse " << inverse;
                EXPECT_LT((lb.beta.head(k) - ls.beta.head(k)).cwiseAbs().maxCoeff(), 1e-10 * a)
                    << "run " << r << " reorth " << reorth << " inverse " << inverse;
                const Quadrature qs = gaussQuadrature(ls), qb = gaussQuadrature(lb);
                for (int j = 0; j < 2 * so.steps; ++j) {
                    const double ms = (qs.weights.array() * qs.nodes.array().pow(j)).sum();
                    const double mb = (qb.weights.array() * qb.nodes.array().pow(j)).sum();
                    EXPECT_NEAR(mb, ms, 1e-10 * std::abs(ms)) << "moment " << j << " inverse " << inverse;
                }
            }
        }
    }
    // breakdown: a diagonal operator with a start vector on 2 of its eigenvectors stops
    // after 2 steps (exact invariant subspace); the other run goes on
    const Index n = 50;
    VecX diag(n);
    for (Index i = 0; i < n; ++i) diag[i] = 1.0 + i;
    const BlockOperator Dop = [&diag](const MatX& X, MatX& Y) { Y = diag.asDiagonal() * X; };
    MatX starts = MatX::Zero(n, 2);
    starts(3, 0) = 1.0;
    starts(7, 0) = 2.0;
    starts.col(1).setOnes();
    LanczosOptions lo;
    lo.steps = 20;
    const auto runs = lanczosLockstep(Dop, starts, lo);
    EXPECT_TRUE(runs[0].breakdown);
    EXPECT_EQ(runs[0].steps(), 2);
    EXPECT_FALSE(runs[1].breakdown);
    EXPECT_EQ(runs[1].steps(), 20);
    const Quadrature q = gaussQuadrature(runs[0]);
    EXPECT_NEAR(q.nodes[0], 4.0, 1e-13);
    EXPECT_NEAR(q.nodes[1], 8.0, 1e-13);
    EXPECT_NEAR(q.weights[0], 1.0, 1e-13);
    EXPECT_NEAR(q.weights[1], 4.0, 1e-13);
}

// A Jacobi matrix on which Eigen's tridiagonal QR runs out of iterations: 60 steps of
// Lanczos on K^+ without reorthogonalization (packing-N128-p1e-3, a Rademacher start),
// whose Ritz values cluster around the converged top eigenvalues. The Gauss rule must still
// come out (LAPACK fallback), with the moments of the Jacobi matrix: sum_k w_k theta_k^j =
// |b|^2 (T^j)_00.
TEST(ModesLanczos, GaussRuleOfClusteredJacobiMatrix) {
    LanczosResult l;
    l.alpha = VecX{{
        11.092413402404469, 1536.126639172769, 703.61201650703231, 68.643300996237116,
        406.3252761689356, 231.91324852243193, 85.607778224652108, 108.65260697054646,
        60.68825104896348, 34.585926558766815, 45.379451238971463, 93.22961861612032,
        1906.535188711639, 42.565642360987567, 23.133608153608016, 38.918885393525429,
        23.425495480069493, 465.95054772225438, 134.90772363463128, 67.849260715654424,
        254.76633995984008, 1106.7773957475292, 872.84726116813556, 14.157094355524212,
        16.205974707197647, 16.84559346760626, 56.169060090232691, 123.71204115442298,
        13.571925067743605, 1193.6195144055346, 1003.6739409346914, 351.25176845067875,
        26.79330994179923, 88.821720004917751, 52.321387279201687, 263.13369450808761,
        15.328471369929833, 13.099445295551869, 128.02146674269858, 1901.0427556944514,
        16.462072913730868, 40.421156354944728, 447.44955367861553, 171.38878740590604,
        6.6740762429561453, 120.21425585332727, 57.118480349588282, 1367.2785278876152,
        596.44445076092472, 52.503925012073182, 275.03653419768909, 32.890918335282869,
        37.360301221155098, 24.412755144610188, 572.38061268008391, 25.274726471665385,
        759.43184988842108, 1282.2811116320922, 6.5357918596354025, 6.3478177998717218}};
    l.beta = VecX{{
        85.633157688269236, 719.67403225116936, 50.426491280778031, 69.39795178298445,
        241.06483080837799, 32.682266771233429, 56.096089412181087, 45.264019151441687,
        17.641827517032691, 19.810409397212318, 27.013732231674886, 255.30772153979993,
        156.7940282410855, 12.833945609920113, 14.536541065919746, 16.837552053965918,
        18.497478191666129, 227.79583854893798, 13.03475669730603, 102.83249216101787,
        47.898849576151193, 956.69690263754956, 11.734214455916572, 6.4952872076803576,
        9.3800395214404677, 7.2169343032706399, 70.933282134633458, 11.509122735244492,
        16.369263151202748, 807.69928032116115, 386.34846636440011, 9.2062362901665065,
        30.75851551900946, 18.468844795259042, 97.852838651395132, 17.78954044315936,
        6.8362860577055837, 15.590112586016161, 294.04603398098669, 108.16209613789108,
        4.7763978847280919, 65.300979970725734, 228.72861752146133, 5.9178001279609349,
        5.755959825095049, 73.926836646048372, 7.2234113069290027, 892.85579896247907,
        18.14254022080523, 27.537465142982111, 81.528275956474587, 6.4952094217748426,
        18.473350769452825, 69.817344752058148, 28.338140810879313, 44.205401989929051,
        895.74902469682388, 16.010542248941405, 2.7333749860404311, 6.5604186296020544}};
    l.startNorm2 = 237.33333333333334;
    ASSERT_EQ(l.alpha.size(), 60);
    const Quadrature q = gaussQuadrature(l);
    ASSERT_EQ(q.nodes.size(), 60);
    for (Index k = 1; k < 60; ++k) EXPECT_LE(q.nodes[k - 1], q.nodes[k]);
    EXPECT_NEAR(q.weights.sum(), l.startNorm2, 1e-12 * l.startNorm2);
    MatX T = MatX::Zero(60, 60);
    for (Index k = 0; k < 60; ++k) {
        T(k, k) = l.alpha[k];
        if (k + 1 < 60) T(k, k + 1) = T(k + 1, k) = l.beta[k];
    }
    VecX e = VecX::Unit(60, 0);
    for (int j = 1; j <= 8; ++j) {
        e = T * e;
        const double exact = l.startNorm2 * e[0];
        const double gauss = (q.weights.array() * q.nodes.array().pow(j)).sum();
        EXPECT_NEAR(gauss, exact, 1e-11 * std::abs(exact)) << "moment " << j;
    }
}
