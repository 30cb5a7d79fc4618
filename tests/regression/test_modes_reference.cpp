// Normal modes against ../shared/reference-data (an independent dense implementation):
// frequencies, |Lambda| (the sign of an eigenvector is arbitrary), the 50-bin DOS, and the
// moduli G_affine, G_schur, G_modes, G_extended_modes, with and without pre-stress, to
// 1e-8 relative. Plus the exact properties of the dense decomposition: residuals,
// orthonormality, both sum rules, on packings, a PD network and the triangular lattice.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/modes/Modes.hpp"

using namespace marginal;

namespace {

nlohmann::json loadJson(const std::string& name) {
    std::ifstream in(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    EXPECT_TRUE(in.good()) << name;
    return nlohmann::json::parse(in);
}

InteractionTerms<2> loadTerms(const std::string& name) {
    const auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}

VecX vec(const nlohmann::json& a) {
    VecX v(static_cast<Index>(a.size()));
    for (size_t i = 0; i < a.size(); ++i) v[static_cast<Index>(i)] = a[i].get<double>();
    return v;
}

ModesAnalysis<2> dense(const InteractionTerms<2>& t, bool prestress, bool keep = false) {
    ModesOptions o;
    o.prestress = prestress;
    o.method = ModesMethod::Dense;
    o.keepVectors = keep;
    return analyzeModes<2>(t, o);
}

void compareReference(const std::string& system, const std::string& modes, bool prestress) {
    const auto ref = loadJson(modes);
    ASSERT_EQ(ref["prestress"].get<bool>(), prestress);
    const auto a = dense(loadTerms(system), prestress);
    ASSERT_FALSE(a.floppy) << modes;
    EXPECT_EQ(a.nActive, ref["N"].get<Index>()) << modes;
    EXPECT_EQ(a.nRattlers, ref["n_rattlers"].get<Index>()) << modes;
    ASSERT_EQ(a.nModes, ref["n_modes"].get<Index>()) << modes;
    EXPECT_EQ(a.nZeroModes, 0);
    EXPECT_EQ(a.droppedEigenvalues.size(), 2);
    const VecX omega = vec(ref["omega"]), Lambda = vec(ref["Lambda"]);
    const double lmax = Lambda.cwiseAbs().maxCoeff();
    for (Index n = 0; n < a.nModes; ++n) {
        EXPECT_NEAR(a.omega[n], omega[n], 1e-8 * omega[n]) << modes << " mode " << n;
        EXPECT_NEAR(std::abs(a.couplings(n, 0)), std::abs(Lambda[n]), 1e-8 * lmax) << modes << " Lambda " << n;
    }
    // the reference DOS: 50 equal bins in omega between the extreme frequencies
    const VecX edgesRef = vec(ref["dos_edges"]), densityRef = vec(ref["dos_density"]);
    const VecX edges = binEdges(a.omegaMin, a.omegaMax, 50, BinScale::Linear);
    const VecX density = binDensity({a.omega, VecX::Constant(a.nModes, 1.0 / a.nModes)}, edges);
    for (Index b = 0; b < 50; ++b) {
        EXPECT_NEAR(edges[b], edgesRef[b], 1e-8 * edgesRef[b]) << modes << " edge " << b;
        EXPECT_NEAR(density[b], densityRef[b], 1e-8 * densityRef.maxCoeff()) << modes << " bin " << b;
    }
    const auto rel = [](double x, double y) { return std::abs(x - y) / std::abs(y); };
    const double Gs = ref["G_schur"].get<double>();
    EXPECT_LT(rel(a.G.affine, ref["G_affine"].get<double>()), 1e-10) << modes;
    EXPECT_LT(rel(a.G.direct, Gs), 1e-8) << modes;
    EXPECT_LT(rel(a.G.fromModes, ref["G_modes"].get<double>()), 1e-8) << modes;
    EXPECT_LT(rel(a.G.fromExtendedModes, ref["G_extended_modes"].get<double>()), 1e-8) << modes;
    // the sum rules themselves (SPEC 5)
    EXPECT_LT(rel(a.G.fromModes, a.G.direct), 1e-8) << modes;
    EXPECT_LT(rel(a.G.fromExtendedModes, a.G.direct), 1e-8) << modes;
    EXPECT_LT(rel(a.Gpure.fromModes, a.Gpure.direct), 1e-8) << modes;
    EXPECT_LT(rel(a.K.fromModes, a.K.direct), 1e-8) << modes;
}

}  // namespace

TEST(ModesReference, PackingN64Prestress) {
    compareReference("packing-N64-p1e-2.txt", "packing-N64-p1e-2.modes.json", true);
}
TEST(ModesReference, PackingN64NoPrestress) {
    compareReference("packing-N64-p1e-2.txt", "packing-N64-p1e-2.modes-no-prestress.json", false);
}
TEST(ModesReference, PackingN128Prestress) {
    compareReference("packing-N128-p1e-3.txt", "packing-N128-p1e-3.modes.json", true);
}
TEST(ModesReference, PackingN128NoPrestress) {
    compareReference("packing-N128-p1e-3.txt", "packing-N128-p1e-3.modes-no-prestress.json", false);
}

// ||K v - omega^2 v|| at solver precision and V^T V = 1, both LAPACK drivers.
TEST(ModesDense, ResidualsOrthonormalityAndDrivers) {
    const auto t = loadTerms("packing-N128-p1e-3.txt");
    const ModeProblem<2> p = buildModeProblem<2>(t, true);
    for (DenseDriver drv : {DenseDriver::Syevd, DenseDriver::Syevr}) {
        MatX A = MatX(p.K);
        DenseEigenStats st;
        const VecX w = symmetricEigen(A, drv, &st);
        const double kmax = w.cwiseAbs().maxCoeff();
        EXPECT_LT(maxResidual(p, A, w), 1e-13 * kmax * std::sqrt(double(w.size()))) << st.driver;
        EXPECT_LT(orthonormalityDefect(A), 1e-13 * w.size()) << st.driver;
        EXPECT_LT(std::abs(w[0]), 1e-13 * kmax);  // the two translations
        EXPECT_LT(std::abs(w[1]), 1e-13 * kmax);
        EXPECT_GT(w[2], 1e-6 * kmax);
        EXPECT_GT(st.workspaceBytes, 0.0);
    }
    const auto a = dense(t, true);
    EXPECT_LT(a.maxResidual, 1e-12);
    EXPECT_LT(a.orthonormality, 1e-12);
    // participation ratios in (0, 1], normal fractions in [0, 1]
    EXPECT_GT(a.participation.minCoeff(), 0.0);
    EXPECT_LE(a.participation.maxCoeff(), 1.0 + 1e-12);
    EXPECT_GE(a.normalFraction.minCoeff(), 0.0);
    EXPECT_LE(a.normalFraction.maxCoeff(), 1.0 + 1e-12);
}

// The translations are exactly orthogonal to every coupling vector (zero net force).
TEST(ModesDense, CouplingVectorsCarryNoNetForce) {
    const ModeProblem<2> p = buildModeProblem<2>(loadTerms("packing-N64-p1e-2.txt"), true);
    for (int c = 0; c < 3; ++c) {
        VecX b = p.coupling(c);
        const double norm = b.norm();
        VecX projected = b;
        removeTranslations<2>(projected);
        EXPECT_LT((b - projected).norm(), 1e-12 * norm) << "column " << c;
    }
}

// A network: the PD network of the N = 128 packing has the spectrum of the packing
// without pre-stress, and its sum rules hold; moduli agree with the reference.
TEST(ModesDense, PdNetworkSumRulesAndSpectrum) {
    const auto net = dense(loadTerms("pd-network-N128.txt"), true);
    const auto pk = dense(loadTerms("packing-N128-p1e-3.txt"), false);
    ASSERT_FALSE(net.floppy);
    ASSERT_EQ(net.nModes, pk.nModes);
    for (Index n = 0; n < net.nModes; ++n) EXPECT_NEAR(net.omega[n], pk.omega[n], 1e-9 * pk.omega[n]);
    const double Gref = loadJson("pd-network-N128.moduli.json")["prestress"]["G_simple_shear"].get<double>();
    EXPECT_NEAR(net.G.fromModes, Gref, 1e-8 * Gref);
    EXPECT_NEAR(net.G.fromExtendedModes, Gref, 1e-8 * Gref);
    EXPECT_NEAR(net.G.direct, Gref, 1e-8 * Gref);
}

// Triangular lattice of unit springs: G = sqrt(3)/4, K = sqrt(3)/2 exactly, from the modes.
TEST(ModesDense, TriangularLatticeExactModuli) {
    const auto a = dense(loadTerms("triangular-8x8.txt"), true);
    ASSERT_FALSE(a.floppy);
    EXPECT_NEAR(a.G.fromModes, std::sqrt(3.0) / 4.0, 1e-12);
    EXPECT_NEAR(a.G.fromExtendedModes, std::sqrt(3.0) / 4.0, 1e-12);
    EXPECT_NEAR(a.Gpure.fromModes, std::sqrt(3.0) / 4.0, 1e-12);
    EXPECT_NEAR(a.K.fromModes, std::sqrt(3.0) / 2.0, 1e-12);
    // an affine lattice: no mode couples to shear
    EXPECT_LT(a.couplings.col(0).cwiseAbs().maxCoeff(), 1e-12);
}
