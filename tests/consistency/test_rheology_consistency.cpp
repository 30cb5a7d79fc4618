// Consistency of the viscoelastic response (SPEC 6): exact Kelvin-Voigt case, both
// limits against independent routes (elasticity's Schur complement, damping-only
// solves), fast = direct over 12 decades, positivity, Kramers-Kronig, the relaxation
// spectrum against the sweep, the spatial analysis on synthetic fields, and the
// equivalent-damping scaling of nonlinear drag.
#include <cmath>

#include <gtest/gtest.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/linear/Elasticity.hpp"
#include "marginal/rheology/Rheology.hpp"

using namespace marginal;

namespace {

struct Case {
    InteractionTerms<2> terms;
    Points<2> positions;
};

Case load(const std::string& name) {
    const auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    Case c;
    if (f.isPacking()) {
        c.terms = termsOf(f.packing());
        c.positions = f.packing().positions;
    } else {
        c.terms = termsOf(f.network());
        c.positions = f.network().positions;
    }
    return c;
}

DampedSystem<2> damped(const Case& c, DampingLawKind law, double beta, bool prestress, double etaF = 1.0) {
    DampingOptions o;
    o.law = law;
    o.beta = beta;
    o.etaF = etaF;
    o.prestress = prestress;
    return buildDampedSystem<2>(c.terms, c.positions, o);
}

double staticG(const Case& c, bool prestress) {
    ElasticityOptions eo;
    eo.assemble.prestress = prestress;
    eo.computeCompliance = false;
    return elasticity<2>(c.terms, eo).G_simple_shear;
}

ModulusOptions method(ModulusOptions::Method m, double tol = 1e-8) {
    ModulusOptions o;
    o.method = m;
    o.fast.tol = tol;
    return o;
}

}  // namespace

TEST(Rheology, KelvinVoigtWithoutPrestressIsExact) {
    // beta = 0 without pre-stress: K = tau1 B, hence G* = G0 (1 + i omega tau1) (thesis 6.18)
    for (const char* name : {"packing-N64-p1e-2.txt", "packing-N128-p1e-3.txt"}) {
        const Case c = load(name);
        const auto s = damped(c, DampingLawKind::Contact, 0.0, false);
        const MatX K = MatX(s.K), B = MatX(s.B);
        EXPECT_LT((K - s.options.tau1 * B).cwiseAbs().maxCoeff(), 1e-14 * K.cwiseAbs().maxCoeff()) << name;
        const double G0 = staticG(c, false);
        const VecX omega = logSpaced(1e-8, 1e2, 41);
        for (auto m : {ModulusOptions::Method::Fast, ModulusOptions::Method::Direct}) {
            const auto r = complexModulus(s, omega, method(m));
            for (Index w = 0; w < omega.size(); ++w) {
                EXPECT_NEAR(r.Gp[w], G0, 1e-10 * G0) << name << " omega " << omega[w];
                EXPECT_NEAR(r.Gpp[w], G0 * omega[w], 1e-10 * G0 * std::max(1.0, omega[w])) << name;
            }
        }
    }
}

TEST(Rheology, StaticLimitRecoversSimpleShearModulus) {
    struct Setup {
        const char* name;
        DampingLawKind law;
        double beta;
        bool prestress;
    };
    for (const Setup& st : {Setup{"packing-N64-p1e-2.txt", DampingLawKind::Contact, 1.0, true},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Contact, 1.0, false},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Stokes, 0.0, true},
                            Setup{"pd-network-N128.txt", DampingLawKind::Contact, 0.5, true},
                            Setup{"pd-network-N128.txt", DampingLawKind::Stokes, 0.0, true}}) {
        const Case c = load(st.name);
        const auto s = damped(c, st.law, st.beta, st.prestress);
        const double G = staticG(c, st.prestress);
        const ModulusLimits lim = modulusLimits(s);
        EXPECT_NEAR(lim.G_static, G, 1e-10 * std::abs(G)) << st.name;
        VecX w(2);
        w << 1e-12, 1e-11;
        for (auto m : {ModulusOptions::Method::Fast, ModulusOptions::Method::Direct}) {
            const auto r = complexModulus(s, w, method(m));
            EXPECT_NEAR(r.Gp[0], G, 1e-8 * std::abs(G)) << st.name;
            // dynamic viscosity: G''/omega -> eta0 = Q0^T B Q0 / V
            EXPECT_NEAR(r.Gpp[0] / w[0], lim.eta0, 1e-5 * lim.eta0) << st.name;
        }
    }
}

TEST(Rheology, HighFrequencyLimitIsTheLeastDissipativeMotion) {
    const Case c = load("packing-N128-p1e-3.txt");
    VecX w(1);
    w << 1e8;
    for (auto law : {DampingLawKind::Contact, DampingLawKind::Stokes}) {
        const auto s = damped(c, law, 1.0, true, 0.7);
        const ModulusLimits lim = modulusLimits(s);
        const auto r = complexModulus(s, w, method(ModulusOptions::Method::Direct));
        EXPECT_NEAR(r.Gpp[0] / w[0], lim.eta_inf, 1e-6 * lim.eta_inf);
        EXPECT_NEAR(r.Gp[0], lim.G_inf, 1e-5 * lim.G_inf);
        if (law == DampingLawKind::Stokes) {
            // Stokes drag does not couple gamma to the particles: affine viscosity eta_F,
            // affine modulus K_gamma,gamma / V
            EXPECT_NEAR(lim.eta_inf, 0.7, 1e-12);
            EXPECT_NEAR(lim.eta_affine, 0.7, 1e-12);
            EXPECT_NEAR(lim.G_inf, MatX(s.K)(s.gammaDof, s.gammaDof) / s.volume, 1e-12);
        } else {
            EXPECT_LT(lim.eta_inf, lim.eta_affine);  // the particles relax part of the affine dissipation
        }
    }
}

TEST(Rheology, FastEqualsDirectOverTwelveDecades) {
    const VecX omega = logSpaced(1e-10, 1e2, 61);
    struct Setup {
        const char* name;
        DampingLawKind law;
        double beta;
        bool prestress;
    };
    for (const Setup& st : {Setup{"packing-N128-p1e-3.txt", DampingLawKind::Contact, 1.0, true},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Contact, 1.0, false},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Contact, 0.1, true},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Stokes, 0.0, true},
                            Setup{"packing-N128-p1e-3.txt", DampingLawKind::Stokes, 0.0, false},
                            Setup{"pd-network-N128.txt", DampingLawKind::Contact, 1.0, true}}) {
        const Case c = load(st.name);
        const auto s = damped(c, st.law, st.beta, st.prestress);
        const auto fast = complexModulus(s, omega, method(ModulusOptions::Method::Fast));
        const auto direct = complexModulus(s, omega, method(ModulusOptions::Method::Direct));
        ASSERT_EQ(fast.method, "fast") << fast.warning;
        EXPECT_LE(fast.sweep.maxEstimate, 1e-8);
        EXPECT_LE(fast.sweep.maxControlError, 1e-8);
        for (Index w = 0; w < omega.size(); ++w) {
            const std::complex<double> gf(fast.Gp[w], fast.Gpp[w]), gd(direct.Gp[w], direct.Gpp[w]);
            const double rel = std::abs(gf - gd) / std::abs(gd);
            EXPECT_LT(rel, 1e-8) << st.name << " omega " << omega[w];
            // the bound holds (with a margin for the direct solve's own rounding)
            EXPECT_LE(rel, fast.estimate[w] + 1e-12) << st.name << " omega " << omega[w];
            // G' and G'' are non-negative (Stieltjes structure of the pencil)
            EXPECT_GE(fast.Gp[w], 0.0);
            EXPECT_GE(fast.Gpp[w], 0.0);
            EXPECT_GE(direct.Gp[w], 0.0);
            EXPECT_GE(direct.Gpp[w], 0.0);
        }
    }
}

TEST(Rheology, KramersKronigConsistency) {
    // The compliance J* = 1/G* = J' - i J'' of a causal response obeys
    //   J'(w) - J'(inf) = (2/pi) P int_0^inf w' J''(w') / (w'^2 - w^2) dw'.
    // With contact damping B is definite (after pinning), so J'(inf) = 0. The principal
    // value is removed by subtracting w J''(w), whose integral over [a, b] is known in
    // closed form; the rest is integrated by Simpson's rule in ln w'. The truncation at
    // b = 1e10 leaves ~ 2 / (pi eta_inf b) ~ 2e-10, hence the tolerance 1e-7 (measured 1e-9).
    const Case c = load("packing-N128-p1e-3.txt");
    const auto s = damped(c, DampingLawKind::Contact, 1.0, true);
    const double a = 1e-14, b = 1e10;
    const Index perDecade = 60, m = 24 * perDecade + 1;
    const VecX grid = logSpaced(a, b, m);
    const auto r = complexModulus(s, grid, method(ModulusOptions::Method::Fast, 1e-12));
    VecX Jpp(m), Jp(m);
    for (Index k = 0; k < m; ++k) {
        const std::complex<double> J = 1.0 / std::complex<double>(r.Gp[k], r.Gpp[k]);
        Jp[k] = J.real();
        Jpp[k] = -J.imag();
    }
    const double h = std::log(grid[1] / grid[0]);
    for (Index k = 9 * perDecade + perDecade / 2; k <= 15 * perDecade; k += perDecade / 2) {
        // evaluate at the log-midpoint between grid points k and k+1
        const double w = std::sqrt(grid[k] * grid[k + 1]);
        VecX ww(1);
        ww << w;
        const auto rw = complexModulus(s, ww, method(ModulusOptions::Method::Fast, 1e-12));
        const std::complex<double> Jw = 1.0 / std::complex<double>(rw.Gp[0], rw.Gpp[0]);
        const double jpp = -Jw.imag();
        double integral = 0.0;
        for (Index q = 0; q < m; ++q) {
            const double x = grid[q];
            const double f = (x * Jpp[q] - w * jpp) / (x * x - w * w) * x;  // dw' = w' d ln w'
            const double weight = (q == 0 || q == m - 1) ? 1.0 : (q % 2 == 1 ? 4.0 : 2.0);
            integral += weight * f;
        }
        integral *= h / 3.0;
        integral += jpp * 0.5 * std::log(std::abs((b - w) * (a + w) / ((b + w) * (a - w))));
        const double kk = 2.0 / M_PI * integral;
        EXPECT_NEAR(kk, Jw.real(), 1e-7 * Jw.real()) << "omega " << w;
    }
}

TEST(Rheology, RelaxationSpectrumReproducesTheSweep) {
    const Case c = load("packing-N64-p1e-2.txt");
    for (auto law : {DampingLawKind::Contact, DampingLawKind::Stokes}) {
        const auto s = damped(c, law, 1.0, true);
        const RelaxationSpectrum sp = relaxationSpectrum(s);
        // null modes: the rotations (contact) or the two translations (Stokes), unexcited
        EXPECT_EQ(sp.nullModes, law == DampingLawKind::Contact ? s.nTheta : 2);
        EXPECT_LT(sp.maxNullWeight, 1e-20);
        EXPECT_EQ(sp.nInfinite, 0);
        EXPECT_GT(sp.rates.minCoeff(), 0.0);
        const VecX omega = logSpaced(1e-6, 1e3, 19);
        const auto r = complexModulus(s, omega, method(ModulusOptions::Method::Direct));
        const VecXcd J = sp.compliance(omega);
        for (Index w = 0; w < omega.size(); ++w) {
            const std::complex<double> G = 1.0 / J[w], Gd(r.Gp[w], r.Gpp[w]);
            EXPECT_LT(std::abs(G - Gd) / std::abs(Gd), 1e-8) << "omega " << omega[w];
        }
        // creep: J(0) = J_inst = 0 (B definite), J increases monotonically to 1/G_static
        const ModulusLimits lim = modulusLimits(s);
        EXPECT_NEAR(sp.staticCompliance(), 1.0 / lim.G_static, 1e-8 / lim.G_static);
        const VecX t = logSpaced(1e-4, 1e8, 49);
        const VecX creep = sp.creep(t);
        EXPECT_NEAR(sp.creep(VecX::Zero(1))[0], 0.0, 1e-14);
        for (Index k = 1; k < t.size(); ++k) EXPECT_GE(creep[k], creep[k - 1]);
        EXPECT_NEAR(creep[t.size() - 1], 1.0 / lim.G_static, 1e-6 / lim.G_static);
        // short times: J(t) ~ t / eta_inf (the instantaneous viscous response)
        EXPECT_NEAR(sp.creep(VecX::Constant(1, 1e-9))[0] / 1e-9, 1.0 / lim.eta_inf, 1e-5 / lim.eta_inf);
    }
}

TEST(Rheology, LaneCorrelationOfAPlaneWave) {
    // u_y = cos(2 pi x / L) in every lane: C(delta) = cos(2 pi delta / L), zero at L/4;
    // the affine motion alone gives du = M r per contact and no non-affine amplitude.
    const Case c = load("packing-N128-p1e-3.txt");
    const auto s = damped(c, DampingLawKind::Contact, 1.0, true);
    const double L = s.cell(0, 0);
    VecXcd Q = VecXcd::Zero(s.nDofs);
    Q[s.gammaDof] = 1.0;
    NonAffineOptions no;
    no.binWidth = 0.25;
    const auto affine = nonAffineAnalysis(s, Q, no);
    std::vector<double> par, perp;
    for (const auto& p : s.pairs) {
        const Vec<2> n = p.r.normalized();
        par.push_back(std::abs(p.r.y() * n.x()));
        perp.push_back(std::abs(p.r.y() * n.y()));
    }
    EXPECT_NEAR(affine.stats.medianParallel, median(par), 1e-14);
    EXPECT_NEAR(affine.stats.medianPerpendicular, median(perp), 1e-14);
    EXPECT_NEAR(affine.stats.medianNonAffine, 0.0, 1e-14);
    for (Index i = 0; i < s.nNodes; ++i) {
        const Index d = s.uDof[static_cast<size_t>(i)];
        if (d < 0) continue;
        const double x = s.positions(0, i);
        Q[d + 1] = std::complex<double>(std::cos(2 * M_PI * x / L), 0.5 * std::sin(2 * M_PI * x / L));
    }
    const auto wave = nonAffineAnalysis(s, Q, no);
    EXPECT_NEAR(wave.real.zeroCrossing, L / 4, 0.3);
    EXPECT_NEAR(wave.imag.zeroCrossing, L / 4, 0.3);
    for (Index k = 0; k < wave.real.C.size(); ++k)
        if (wave.real.pairs[k] > 20) {
            EXPECT_NEAR(wave.real.C[k], std::cos(2 * M_PI * wave.real.delta[k] / L), 0.25);
        }
}

TEST(Rheology, NonlinearDragFollowsEquivalentDampingScaling) {
    // In the quasistatic regime the motion is the static one, element speeds scale as
    // omega dsigma, so tau_alpha ~ (omega dsigma)^(alpha - 1) and G'' ~ omega^alpha
    // dsigma^(alpha - 1) (thesis 6.27), while G' -> G_static.
    const Case c = load("packing-N64-p1e-2.txt");
    const auto s = damped(c, DampingLawKind::Contact, 1.0, true);
    const double alpha = 0.5;
    ModulusOptions o = method(ModulusOptions::Method::Direct);
    o.alpha = alpha;
    // quasistatic needs omega tau* << 1 with tau* ~ (eta0 / G0) tau_alpha, tau_alpha ~ (omega
    // dsigma)^(alpha - 1): here omega tau* ~ 2e-4
    VecX w(2);
    w << 1e-14, 1e-13;
    o.stressAmplitude = 1e-3;
    const auto r1 = complexModulus(s, w, o);
    o.stressAmplitude = 1e-2;
    const auto r2 = complexModulus(s, w, o);
    const ModulusLimits lim = modulusLimits(s);
    EXPECT_NEAR(r1.Gp[0], lim.G_static, 1e-6 * lim.G_static);
    EXPECT_NEAR(r1.Gpp[1] / r1.Gpp[0], std::pow(10.0, alpha), 1e-4);
    EXPECT_NEAR(r2.Gpp[0] / r1.Gpp[0], std::pow(10.0, alpha - 1.0), 1e-4);
    for (int it : r1.iterations) EXPECT_GT(it, 1);
    // alpha -> 1 recovers the linear law
    o.alpha = 1.0 + 1e-9;
    VecX w3(3);
    w3 << 1e-3, 1e-1, 1e1;
    const auto nl = complexModulus(s, w3, o);
    const auto lin = complexModulus(s, w3, method(ModulusOptions::Method::Direct));
    for (Index k = 0; k < 3; ++k)
        EXPECT_LT(std::abs(std::complex<double>(nl.Gp[k] - lin.Gp[k], nl.Gpp[k] - lin.Gpp[k])) /
                      std::abs(std::complex<double>(lin.Gp[k], lin.Gpp[k])),
                  1e-6);
}
