// FIRE and the equilibration protocols (SPEC 3; protocols/Relax.hpp).
//
//  - FIRE (and FIRE 2.0) on an objective with a known minimum reaches the tolerance there;
//  - on the standard case (N = 64 bidisperse disks, phi = 0.86) FIRE and FIRE 2.0, with and
//    without the Newton finish, reach max |force component| < T = 1e-10, recomputed from
//    scratch, and end at a lower energy than they started;
//  - the iteration cap ends in a ConvergenceError that names the force reached;
//  - stress control reaches the target pressure within the relative tolerance (default
//    1e-3) on both routes (cell degrees of freedom, and affine volume steps), with the
//    forces balanced, and the shear-stress target q_t of the cell route is met.
#include <filesystem>

#include <gtest/gtest.h>

#include "marginal/minimize/Fire.hpp"
#include "marginal/io/SystemFile.hpp"
#include "marginal/protocols/Relax.hpp"

using namespace marginal;

namespace {

// f(x) = sum_i c_i (x_i - a_i)^2 / 2 + b (x_0 x_1 - a_0 a_1)^2 / 2: anisotropic, coupled,
// minimum exactly at x = a (value 0).
struct Quartic {
    VecX a, c;
    double b = 0.5;
    long evaluations = 0;
    double tol = 1e-10;
    double evaluate(const VecX& x, VecX& g) {
        ++evaluations;
        const VecX d = x - a;
        g = c.cwiseProduct(d);
        const double w = x[0] * x[1] - a[0] * a[1];
        g[0] += b * w * x[1];
        g[1] += b * w * x[0];
        return 0.5 * d.dot(c.cwiseProduct(d)) + 0.5 * b * w * w;
    }
    bool converged(const VecX&, const VecX& g) const { return g.cwiseAbs().maxCoeff() < tol; }
    void rebase(VecX&) {}
    std::string describe(const VecX&, const VecX& g) const {
        return fmt::format("max |gradient| = {:.3e}", g.cwiseAbs().maxCoeff());
    }
};

Quartic makeQuartic(int n) {
    Quartic q;
    q.a.resize(n);
    q.c.resize(n);
    for (int i = 0; i < n; ++i) {
        q.a[i] = std::sin(1.0 + i);
        q.c[i] = 0.2 + 3.0 * i / n;  // condition number ~ 16
    }
    return q;
}

// The standard small case: N = 64 bidisperse disks, phi = 0.86, seed 1.
Packing<2> standardCase() { return randomBidisperse<2>(64, 0.86, 1); }

double energyOf(const Packing<2>& p) {
    PackingState<2> s;
    maxForce<2>(p, &s);
    return s.energy;
}

void expectRelaxed(const Packing<2>& p, const RelaxReport& rep, double e0, double tol) {
    PackingState<2> s;
    const double fmax = maxForce<2>(p, &s);  // recomputed from scratch, fresh neighbour list
    EXPECT_LT(fmax, tol);
    EXPECT_EQ(rep.maxForce, fmax);
    EXPECT_EQ(rep.energy, s.energy);
    EXPECT_LT(s.energy, e0);
    EXPECT_GT(s.energy, 0.0) << "phi = 0.86 is above jamming: the minimum is stressed";
    EXPECT_GT(rep.iterations, 0);
}

}  // namespace

TEST(Fire, ReachesKnownMinimum) {
    for (bool fire2 : {false, true}) {
        Quartic q = makeQuartic(20);
        VecX x = VecX::Zero(20);
        FireParams prm;
        prm.fire2 = fire2;
        const auto r = fire(q, x, prm);
        EXPECT_LT(r.maxGradient, 1e-10) << "fire2 = " << fire2;
        // |x - a| <= |g| / c_min near the minimum
        EXPECT_LT((x - q.a).cwiseAbs().maxCoeff(), 1e-9) << "fire2 = " << fire2;
        EXPECT_LT(r.value, 1e-18);
        EXPECT_GT(r.iterations, 10);
        EXPECT_LT(r.iterations, 5000);
    }
}

TEST(Fire, BlocksWithVelocityCapStillConverge) {
    Quartic q = makeQuartic(12);
    VecX x = VecX::Zero(12);
    FireParams prm;
    // the last two DOFs form a heavy block with a velocity cap, as the cell strains do
    const auto r = fire(q, x, prm, {{0, 10, 1.0}, {10, 2, 50.0, 0.01}});
    EXPECT_LT(r.maxGradient, 1e-10);
    EXPECT_LT((x - q.a).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Fire, IterationCapIsAConvergenceErrorNamingTheForce) {
    Quartic q = makeQuartic(20);
    VecX x = VecX::Zero(20);
    FireParams prm;
    prm.maxIterations = 10;
    try {
        fire(q, x, prm);
        FAIL() << "expected ConvergenceError";
    } catch (const ConvergenceError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("10 iterations"), std::string::npos) << msg;
        EXPECT_NE(msg.find("max |gradient|"), std::string::npos) << msg;
    }
}

TEST(Relax, FireReachesToleranceAndLowersEnergy) {
    for (bool fire2 : {false, true}) {
        SCOPED_TRACE(fire2 ? "FIRE 2.0" : "FIRE");
        Packing<2> p = standardCase();
        const double e0 = energyOf(p);
        RelaxOptions opt;
        opt.newton = false;
        opt.fire.fire2 = fire2;
        const auto rep = relaxFixedCell<2>(p, opt);
        expectRelaxed(p, rep, e0, 1e-10);
        EXPECT_EQ(rep.newtonSteps, 0);
    }
}

TEST(Relax, NewtonFinishReachesToleranceAndSameMinimum) {
    Packing<2> pf = standardCase(), pn = standardCase();
    const double e0 = energyOf(pf);
    RelaxOptions fireOnly;
    fireOnly.newton = false;
    const auto rf = relaxFixedCell<2>(pf, fireOnly);
    RelaxOptions withNewton;
    withNewton.newton = true;
    const auto rn = relaxFixedCell<2>(pn, withNewton);
    expectRelaxed(pn, rn, e0, 1e-10);
    // Newton did finish it (not FIRE alone after abandoned attempts), in fewer FIRE iterations
    EXPECT_GT(rn.newtonSteps, 0);
    EXPECT_NE(rn.stages.find("newton"), std::string::npos) << rn.stages;
    EXPECT_LT(rn.iterations, rf.iterations);
    // Same start, same FIRE trajectory down to the switch: the same minimum.
    EXPECT_NEAR(rn.energy, rf.energy, 1e-9 * rf.energy);
}

TEST(Relax, FixedCellIterationCapFails) {
    Packing<2> p = standardCase();
    RelaxOptions opt;
    opt.newton = false;
    opt.fire.maxIterations = 10;
    EXPECT_THROW(relaxFixedCell<2>(p, opt), ConvergenceError);
}

TEST(Relax, StressControlReachesTargetPressureCellRoute) {
    for (bool fire2 : {false, true}) {
        SCOPED_TRACE(fire2 ? "FIRE 2.0" : "FIRE");
        Packing<2> p = randomBidisperse<2>(64, 0.87, 2);
        PressureOptions po;
        po.target = 1e-2;
        po.route = PressureOptions::Route::Cell;
        RelaxOptions opt;
        opt.fire.fire2 = fire2;
        const auto rep = relaxToPressure<2>(p, po, opt);
        PackingState<2> s;
        const double fmax = maxForce<2>(p, &s);
        EXPECT_LT(fmax, 1e-10);
        EXPECT_LE(std::abs(s.pressure() - po.target), po.relTol * po.target) << "p = " << s.pressure();
        const double q = 0.5 * (s.stress(0, 0) - s.stress(1, 1));
        EXPECT_LE(std::abs(q), po.relTol * po.target) << "q = " << q;
        EXPECT_EQ(rep.pressure, s.pressure());
    }
}

TEST(Relax, StressControlReachesTargetPressureStepsRoute) {
    Packing<2> p = randomBidisperse<2>(64, 0.85, 3);
    PressureOptions po;
    po.target = 1e-2;
    po.route = PressureOptions::Route::Steps;
    RelaxOptions opt;
    const auto rep = relaxToPressure<2>(p, po, opt);
    PackingState<2> s;
    EXPECT_LT(maxForce<2>(p, &s), 1e-10);
    EXPECT_LE(std::abs(s.pressure() - po.target), po.relTol * po.target) << "p = " << s.pressure();
    EXPECT_GT(rep.volumeSteps, 0);
    EXPECT_TRUE(p.cell.isRectangular()) << "volume steps are isotropic";
}

// p = 1e-3 (p N^2 = 4 for N = 64: still jammed with a stable contact network), both routes.
TEST(Relax, StressControlReachesLowerPressureBothRoutes) {
    for (auto route : {PressureOptions::Route::Cell, PressureOptions::Route::Steps})
    for (bool newton : {false, true}) {
        SCOPED_TRACE(route == PressureOptions::Route::Cell ? "route cell" : "route steps");
        SCOPED_TRACE(newton ? "with Newton" : "FIRE only");
        Packing<2> p = randomBidisperse<2>(64, 0.8423, 4);
        PressureOptions po;
        po.target = 1e-3;
        po.route = route;
        RelaxOptions opt;
        opt.newton = newton;
        const auto rep = relaxToPressure<2>(p, po, opt);
        if (!newton) {
            EXPECT_EQ(rep.newtonSteps, 0);
        }
        PackingState<2> s;
        EXPECT_LT(maxForce<2>(p, &s), 1e-10);
        EXPECT_LE(std::abs(s.pressure() - po.target), po.relTol * po.target) << "p = " << s.pressure();
        EXPECT_EQ(rep.pressure, s.pressure());
    }
}

// A positive q_t = (s_xx - s_yy)/2 target: the cell route must meet it (SPEC 3: q_t > 0
// elongates the cell along x relative to the unsheared state).
TEST(Relax, StressControlMeetsShearStressTargetSlow) {
    PressureOptions po;
    po.target = 1e-2;
    po.route = PressureOptions::Route::Cell;
    po.shearTarget = 0.2 * po.target;
    Packing<2> p = randomBidisperse<2>(64, 0.87, 5);
    relaxToPressure<2>(p, po, RelaxOptions{});
    PackingState<2> s;
    EXPECT_LT(maxForce<2>(p, &s), 1e-10);
    const double q = 0.5 * (s.stress(0, 0) - s.stress(1, 1));
    EXPECT_LE(std::abs(s.pressure() - po.target), po.relTol * po.target);
    EXPECT_LE(std::abs(q - po.shearTarget), po.relTol * po.target) << "q = " << q;

    PressureOptions iso = po;
    iso.shearTarget = 0.0;
    Packing<2> p0 = randomBidisperse<2>(64, 0.87, 5);
    relaxToPressure<2>(p0, iso, RelaxOptions{});
    const auto& h = p.cell.matrix();
    const auto& h0 = p0.cell.matrix();
    EXPECT_GT(h(0, 0) / h(1, 1), h0(0, 0) / h0(1, 1)) << "q_t > 0 elongates the cell along x";
}

TEST(Relax, RejectsImpossibleParameters) {
    Packing<2> p = standardCase();
    PressureOptions po;
    po.target = -1.0;
    EXPECT_THROW(relaxToPressure<2>(p, po, RelaxOptions{}), Error);
    po.target = 0.0;
    EXPECT_THROW(relaxToPressure<2>(p, po, RelaxOptions{}), Error);
    RelaxOptions bad;
    bad.forceTol = 0.0;
    EXPECT_THROW(relaxFixedCell<2>(p, bad), Error);
    EXPECT_THROW(randomBidisperse<2>(1, 0.8, 1), Error);
    EXPECT_THROW(randomBidisperse<2>(10, 0.0, 1), Error);
    EXPECT_THROW(randomBidisperse<2>(10, -0.5, 1), Error);
}

// Regression (rheology validation, seed 8): decompressing this N = 1024 packing from
// p = 1e-3 towards 1e-4, one volume step unjams it, and recompressed to the bracket's
// upper end it keeps p ~ 1e-9; the Illinois steps then crowded into that stale end until
// the 200-step cap. The route must drop a collapsed bracket and land on the target.
TEST(RelaxSlow, VolumeStepsRecoverFromUnjammingDecompression) {
    auto f = io::read(std::filesystem::path(MARGINAL_SOURCE_DIR) / "tests/regression/data/unjam-N1024-p1e-3.txt");
    Packing<2> p = f.packing();
    PressureOptions po;
    po.target = 1e-4;
    const auto rep = relaxToPressure<2>(p, po, RelaxOptions{});
    PackingState<2> s;
    EXPECT_LT(maxForce<2>(p, &s), 1e-10);
    EXPECT_LE(std::abs(s.pressure() - po.target), po.relTol * po.target) << "p = " << s.pressure();
    EXPECT_GT(rep.volumeSteps, 7) << "the start no longer unjams on the way down: the case is not exercised";
}
