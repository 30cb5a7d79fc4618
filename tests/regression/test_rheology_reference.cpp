// Regression against ../shared/reference-data/*.rheology-*.json: G*(omega) of small
// packings computed by an independent implementation (dense solves), for balanced
// contact damping with rotations (pre-stress), beta = 0 without pre-stress (exact
// Kelvin-Voigt) and Stokes drag with eta_F = 1. Tolerance 1e-8 relative, per component.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/rheology/Rheology.hpp"

using namespace marginal;

namespace {

void compare(const std::string& system, const std::string& variant) {
    std::ifstream in(std::string(MARGINAL_REFERENCE_DIR) + "/" + system + ".rheology-" + variant + ".json");
    ASSERT_TRUE(in.good()) << system << " " << variant;
    const auto ref = nlohmann::json::parse(in);
    const auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + system + ".txt");
    DampingOptions o;
    o.law = ref["law"].get<std::string>() == "stokes" ? DampingLawKind::Stokes : DampingLawKind::Contact;
    o.beta = ref["beta"].get<double>();
    o.etaF = ref["etaF"].get<double>();
    o.tau1 = ref["tau1"].get<double>();
    o.prestress = ref["prestress"].get<bool>();
    const auto s = buildDampedSystem<2>(termsOf(f.packing()), f.packing().positions, o);
    EXPECT_EQ(s.nRattlers, ref["n_rattlers"].get<long>());
    const auto omegaRef = ref["omega"].get<std::vector<double>>();
    const VecX omega = Eigen::Map<const VecX>(omegaRef.data(), static_cast<Index>(omegaRef.size()));
    const auto Gp = ref["Gp"].get<std::vector<double>>(), Gpp = ref["Gpp"].get<std::vector<double>>();
    const double G0 = ref["G0"].get<double>();
    EXPECT_NEAR(modulusLimits(s).G_static, G0, 1e-8 * G0) << system << " " << variant;
    for (auto m : {ModulusOptions::Method::Fast, ModulusOptions::Method::Direct}) {
        ModulusOptions mo;
        mo.method = m;
        mo.fast.tol = 1e-11;
        const auto r = complexModulus(s, omega, mo);
        for (Index w = 0; w < omega.size(); ++w) {
            EXPECT_NEAR(r.Gp[w], Gp[static_cast<size_t>(w)], 1e-8 * std::abs(Gp[static_cast<size_t>(w)]))
                << system << " " << variant << " " << r.method << " omega " << omega[w];
            EXPECT_NEAR(r.Gpp[w], Gpp[static_cast<size_t>(w)], 1e-8 * std::abs(Gpp[static_cast<size_t>(w)]))
                << system << " " << variant << " " << r.method << " omega " << omega[w];
        }
    }
}

}  // namespace

TEST(ReferenceRheology, N64BalancedContact) { compare("packing-N64-p1e-2", "contact-beta1"); }
TEST(ReferenceRheology, N64KelvinVoigt) { compare("packing-N64-p1e-2", "contact-beta0-no-prestress"); }
TEST(ReferenceRheology, N64Stokes) { compare("packing-N64-p1e-2", "stokes-etaF1"); }
TEST(ReferenceRheology, N128BalancedContact) { compare("packing-N128-p1e-3", "contact-beta1"); }
TEST(ReferenceRheology, N128KelvinVoigt) { compare("packing-N128-p1e-3", "contact-beta0-no-prestress"); }
TEST(ReferenceRheology, N128Stokes) { compare("packing-N128-p1e-3", "stokes-etaF1"); }
