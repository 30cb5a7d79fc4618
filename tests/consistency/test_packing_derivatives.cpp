// Consistency of the harmonic-contact packing model (SPEC 1, 2.1): the forces are minus
// the gradient of the energy, and the Cauchy stress is (1/V) dU/de, both checked by
// central finite differences on random, strongly overlapping configurations in general
// (tilted, non-symmetric) periodic cells, in 2D and 3D; and the same sign convention
// (tension positive) on a stretched spring network.
//
// Finite-difference accuracy: U is C^1 in the positions (piecewise quadratic in the
// overlap), so a central difference with step h has truncation error O(h^2 U''') plus
// round-off O(eps |U| / h). With h = 1e-5 and |U| ~ 10 both are ~1e-10; the tolerance
// 1e-7 (relative to max(1, |value|)) leaves three orders of margin and is still far below
// any sign or factor error (which would be O(|F|) ~ 0.1).
#include <gtest/gtest.h>

#include "marginal/core/Rng.hpp"
#include "marginal/io/SystemFile.hpp"
#include "marginal/systems/PackingModel.hpp"
#include "marginal/systems/Summary.hpp"

using namespace marginal;

namespace {

// N particles, half radius 0.5 and half 0.7, uniformly random in the cell h.
template <int D>
Packing<D> randomPacking(const Mat<D>& h, Index n, std::uint64_t seed) {
    Packing<D> p;
    p.cell = Cell<D>(h);
    p.radii.resize(n);
    p.positions.resize(D, n);
    Rng rng(seed, 7);
    for (Index i = 0; i < n; ++i) {
        p.radii[i] = (i < n / 2) ? 0.5 : 0.7;
        Vec<D> s;
        for (int a = 0; a < D; ++a) s[a] = rng.uniform();
        // some positions deliberately outside the primary cell: the model must not care
        p.positions.col(i) = h * s + (i % 3 == 0 ? Vec<D>(h.col(0)) : Vec<D>::Zero());
    }
    return p;
}

template <int D>
double energyAt(const Packing<D>& p) {
    PackingModel<D> model;
    return model.compute(p, nullptr).energy;
}

constexpr double kStep = 1e-5;
constexpr double kTol = 1e-7;

// Checks the particles 0, stride, 2 stride, ... (all of them for stride 1).
template <int D>
void checkForces(const Packing<D>& p0, Index stride = 1) {
    PackingModel<D> model;
    Points<D> f;
    const auto st = model.compute(p0, &f);
    ASSERT_GT(st.energy, 1.0) << "test configuration should overlap strongly";
    int checked = 0;
    for (Index i = 0; i < p0.size(); i += stride)
        for (int a = 0; a < D; ++a) {
            Packing<D> p = p0;
            p.positions(a, i) = p0.positions(a, i) + kStep;
            const double up = energyAt(p);
            p.positions(a, i) = p0.positions(a, i) - kStep;
            const double dn = energyAt(p);
            const double fd = -(up - dn) / (2.0 * kStep);
            EXPECT_NEAR(f(a, i), fd, kTol * std::max(1.0, std::abs(fd))) << "particle " << i << " component " << a;
            checked += std::abs(fd) > 1e-3;
        }
    EXPECT_GT(checked, p0.size() / stride / 2) << "most particles should carry non-zero forces";
    // Newton's third law: the forces sum to zero (periodic system, pair forces).
    for (int a = 0; a < D; ++a) EXPECT_NEAR(f.row(a).sum(), 0.0, 1e-12 * f.cwiseAbs().sum());
}

template <int D>
void checkStress(const Packing<D>& p0) {
    PackingModel<D> model;
    const auto st = model.compute(p0, nullptr);
    const auto sv = toVoigtStress<D>(st.stress);
    const double V = p0.cell.volume();
    for (int k = 0; k < kVoigt<D>; ++k) {
        const Mat<D> M = voigtGenerator<D>(k);
        Packing<D> up = p0, dn = p0;
        up.affineDeform(Mat<D>::Identity() + kStep * M);
        dn.affineDeform(Mat<D>::Identity() - kStep * M);
        const double fd = (energyAt(up) - energyAt(dn)) / (2.0 * kStep) / V;
        EXPECT_NEAR(sv[k], fd, kTol * std::max(1.0, std::abs(fd))) << "Voigt component " << k;
    }
    // The stress tensor is symmetric (central forces) and compressive: p > 0 (SPEC 1).
    EXPECT_NEAR(st.stress(0, 1), st.stress(1, 0), 1e-14 * st.stress.norm());
    EXPECT_GT(st.pressure(), 0.0);
    for (int a = 0; a < D; ++a) EXPECT_LT(st.stress(a, a), 0.0);
}

Mat<2> tilted2() {
    Mat<2> h;
    h << 9.0, 2.5, 0.6, 8.5;  // general cell: sheared and rotated, det = 75.0
    return h;
}

Mat<3> tilted3() {
    Mat<3> h;
    h << 7.5, 1.2, -0.8, 0.3, 7.2, 1.5, 0.0, -0.4, 7.8;
    return h;
}

}  // namespace

TEST(PackingDerivatives, ForcesAreMinusEnergyGradientTilted2D) {
    checkForces<2>(randomPacking<2>(tilted2(), 64, 11));
}

TEST(PackingDerivatives, StressIsStrainDerivativeTilted2D) {
    checkStress<2>(randomPacking<2>(tilted2(), 64, 12));
}

TEST(PackingDerivatives, RectangularCellMatchesFiniteDifferences2D) {
    Mat<2> h = Mat<2>::Zero();
    h(0, 0) = 10.0;
    h(1, 1) = 7.0;
    const auto p = randomPacking<2>(h, 64, 13);
    checkForces<2>(p);
    checkStress<2>(p);
}

TEST(PackingDerivatives, ForcesAndStressTilted3D) {
    const auto p = randomPacking<3>(tilted3(), 200, 14);
    checkForces<3>(p, 7);  // every 7th particle: the FD loop is O(N^2) (full re-evaluation)
    checkStress<3>(p);
}

// The stress does not depend on the periodic image in which positions are stored, nor on
// which lattice vectors describe the same lattice (h -> h U with U unimodular).
TEST(PackingDerivatives, InvariantUnderImagesAndLatticeBasis) {
    const auto p0 = randomPacking<2>(tilted2(), 64, 15);
    PackingModel<2> m0;
    Points<2> f0;
    const auto s0 = m0.compute(p0, &f0);

    Packing<2> p1 = p0;
    Mat<2> U;
    U << 1.0, 1.0, 0.0, 1.0;  // same lattice, different basis
    p1.cell = Cell<2>(p0.cell.matrix() * U);
    Rng rng(5);
    for (Index i = 0; i < p1.size(); ++i)
        p1.positions.col(i) += p0.cell.matrix() * Vec<2>(double(rng.below(5)) - 2.0, double(rng.below(5)) - 2.0);
    PackingModel<2> m1;
    Points<2> f1;
    const auto s1 = m1.compute(p1, &f1);
    EXPECT_NEAR(s1.energy, s0.energy, 1e-12 * s0.energy);
    EXPECT_NEAR((s1.stress - s0.stress).norm(), 0.0, 1e-12 * s0.stress.norm());
    EXPECT_NEAR((f1 - f0).cwiseAbs().maxCoeff(), 0.0, 1e-12);
}

// Two disks at a known overlap: energy, force and stress by hand (sign conventions of
// SPEC 1: F_ij = k delta n is the force i exerts on j, sigma = -(1/V) r F^T).
TEST(PackingDerivatives, TwoDiskAnalyticValues) {
    Packing<2> p;
    p.cell = Cell<2>::cube(10.0);
    p.positions.resize(2, 2);
    p.positions << 1.0, 1.9, 2.0, 2.0;  // separation 0.9 along x
    p.radii.resize(2);
    p.radii << 0.5, 0.5;
    PackingModel<2> model;
    Points<2> f;
    const auto st = model.compute(p, &f);
    const double delta = 0.1;
    EXPECT_NEAR(st.energy, 0.5 * delta * delta, 1e-15);
    EXPECT_NEAR(f(0, 1), delta, 1e-15);   // j pushed along +x
    EXPECT_NEAR(f(0, 0), -delta, 1e-15);  // i pushed along -x
    EXPECT_NEAR(f(1, 0), 0.0, 1e-15);
    EXPECT_NEAR(st.stress(0, 0), -0.9 * delta / 100.0, 1e-16);
    EXPECT_NEAR(st.stress(1, 1), 0.0, 1e-16);
    EXPECT_NEAR(st.pressure(), 0.9 * delta / 200.0, 1e-16);
}

// The same sign convention on a stretched spring network (SPEC 1: "test every sign on a
// compressed packing and on a stretched network"): the triangular lattice of unit springs
// (reference data) stretched isotropically by 1% is under tension, p < 0, and its stress
// from systems/Summary equals (1/V) dU/de by finite differences.
TEST(PackingDerivatives, StretchedNetworkHasTensionAndStressIsStrainDerivative) {
    auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/triangular-8x8.txt");
    Network<2> net = f.network();
    net.affineDeform(Mat<2>::Identity() * 1.01);
    const auto s = summarize(net);
    EXPECT_LT(s.pressure, 0.0);
    // every unit bond stretched to 1.01 pulls with tension 0.01: p = -(1/(D V)) sum_b l_b f_b
    const double nb = static_cast<double>(net.bonds.size());
    EXPECT_NEAR(s.pressure, -nb * 1.01 * 0.01 / (2.0 * s.volume), 1e-12);
    EXPECT_GT(s.stress(0, 0), 0.0);
    EXPECT_GT(s.stress(1, 1), 0.0);
    const auto sv = toVoigtStress<2>(s.stress);
    for (int k = 0; k < 3; ++k) {
        Network<2> up = net, dn = net;
        up.affineDeform(Mat<2>::Identity() + kStep * voigtGenerator<2>(k));
        dn.affineDeform(Mat<2>::Identity() - kStep * voigtGenerator<2>(k));
        const double fd = (summarize(up).energy - summarize(dn).energy) / (2.0 * kStep) / s.volume;
        EXPECT_NEAR(sv[k], fd, kTol * std::max(1.0, std::abs(fd))) << "Voigt component " << k;
    }
}
