// Regression against ../shared/reference-data: moduli of small packings and networks
// computed by an independent implementation (tolerance: solver precision, 1e-8 relative).
// Every system is compared with and without pre-stress: C, C_affine, K, G, G_simple_shear,
// sigma, rattlers and contacts, the stability of C and the existence of the compliance.
#include <array>
#include <fstream>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/linear/Elasticity.hpp"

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

std::array<double, 9> flat3(const nlohmann::json& m) {
    std::array<double, 9> a{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a[3 * i + j] = m[i][j].get<double>();
    return a;
}

void expectRel(double got, double want, double tol, const std::string& what) {
    EXPECT_NEAR(got, want, tol * std::max(1.0, std::abs(want))) << what;
}

void compare(const std::string& system, const std::string& moduli) {
    const auto ref = loadJson(moduli);
    const auto terms = loadTerms(system);
    for (bool prestress : {true, false}) {
        ElasticityOptions opt;
        opt.assemble.prestress = prestress;
        const auto r = elasticity<2>(terms, opt);
        const auto& R = ref[prestress ? "prestress" : "no_prestress"];
        ASSERT_FALSE(r.floppy) << system;
        EXPECT_EQ(r.nRattlers, ref["n_rattlers"].get<long>()) << system;
        EXPECT_EQ(r.nContacts, ref["n_contacts"].get<long>()) << system;
        const double scale = std::abs(R["C"][0][0].get<double>());
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
                EXPECT_NEAR(r.C(a, b), R["C"][a][b].get<double>(), 1e-8 * scale) << system << " C" << a << b;
                EXPECT_NEAR(r.C_affine(a, b), R["C_affine"][a][b].get<double>(), 1e-8 * scale)
                    << system << " C_affine" << a << b;
            }
        expectRel(r.K, R["K"].get<double>(), 1e-8, system + " K");
        expectRel(r.G, R["G"].get<double>(), 1e-8, system + " G");
        EXPECT_NEAR(r.G_simple_shear, R["G_simple_shear"].get<double>(), 1e-8 * scale) << system << " G_ss";
        // Stress control: the compliance exists exactly when C is not singular (the
        // isostatic N256 packing without pre-stress has a zero eigenvalue of C).
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(
            Eigen::Map<const Eigen::Matrix3d>(flat3(R["C"]).data()).transpose().eval());
        const auto ev = es.eigenvalues();
        const bool singular = std::abs(ev[0]) <= 1e-9 * ev.cwiseAbs().maxCoeff();
        EXPECT_EQ(r.cSingular, singular) << system;
        EXPECT_EQ(r.stable, !singular && ev[0] > 0.0) << system;
        EXPECT_NEAR(r.C_minEigenvalue, ev[0], 1e-8 * scale) << system;
        EXPECT_EQ(r.hasCompliance, !singular) << system << ": " << r.complianceNote;
        if (r.hasCompliance) {
            EXPECT_LT(r.complianceResidual, 1e-10) << system;
        }
        if (prestress) {
            const auto& s = ref["sigma"];
            EXPECT_NEAR(r.stress(0, 0), s[0].get<double>(), 1e-12) << system;
            EXPECT_NEAR(r.stress(1, 1), s[1].get<double>(), 1e-12) << system;
            EXPECT_NEAR(r.stress(0, 1), s[2].get<double>(), 1e-12) << system;
        }
    }
}
}  // namespace

TEST(ReferenceModuli, PackingN64) { compare("packing-N64-p1e-2.txt", "packing-N64-p1e-2.moduli.json"); }
TEST(ReferenceModuli, PackingN128) { compare("packing-N128-p1e-3.txt", "packing-N128-p1e-3.moduli.json"); }
TEST(ReferenceModuli, PackingN256) { compare("packing-N256-p1e-4.txt", "packing-N256-p1e-4.moduli.json"); }
TEST(ReferenceModuli, PdNetworkN128) { compare("pd-network-N128.txt", "pd-network-N128.moduli.json"); }
TEST(ReferenceModuli, Triangular8x8) { compare("triangular-8x8.txt", "triangular-8x8.moduli.json"); }
