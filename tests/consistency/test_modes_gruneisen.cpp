// Grueneisen parameters: the derivative of the pair Hessian against finite differences of
// the spring evaluator, and the exact Gamma_n (from dK/d eps) against finite volumetric
// strain steps with mode tracking by overlap, to 1e-5 on well separated modes.
#include <cmath>

#include <gtest/gtest.h>

#include "marginal/interactions/Spring.hpp"
#include "marginal/io/SystemFile.hpp"
#include "marginal/modes/Modes.hpp"

using namespace marginal;

namespace {
InteractionTerms<2> loadTerms(const std::string& name) {
    const auto f = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}
}  // namespace

TEST(ModesGruneisen, PairHessianDerivativeMatchesFiniteDifferences) {
    const Vec<2> r(0.93, -0.41);
    const Vec<2> dr(0.3, 0.7);
    for (double l0 : {1.2, r.norm(), 0.8}) {
        const Mat<2> exact = pairHessianDerivative<2>(r, 1.7, l0, dr);
        const double h = 1e-5;
        PairDerivatives<2> a, b;
        Spring{1.7, l0}.evaluate<2>(r + h * dr, true, a);
        Spring{1.7, l0}.evaluate<2>(r - h * dr, true, b);
        const Mat<2> fd = (a.hessian - b.hessian) / (2 * h);
        EXPECT_LT((fd - exact).cwiseAbs().maxCoeff(), 1e-9) << "l0 = " << l0;
    }
}

TEST(ModesGruneisen, ExactMatchesFiniteStrainPacking) {
    const auto terms = loadTerms("packing-N64-p1e-2.txt");
    for (bool prestress : {true, false})
        for (bool relaxed : {true, false}) {
            GruneisenCheckOptions o;
            o.relaxed = relaxed;
            const GruneisenCheck c = checkGruneisenFiniteStrain<2>(terms, prestress, o);
            EXPECT_GT(static_cast<Index>(c.checked.size()), c.exact.size() * 8 / 10)
                << "prestress " << prestress << " relaxed " << relaxed;
            EXPECT_LT(c.maxRelError, 1e-5) << "prestress " << prestress << " relaxed " << relaxed;
            EXPECT_LT(c.maxForce, 1e-12);
        }
}

TEST(ModesGruneisen, ExactMatchesFiniteStrainNetwork) {
    const GruneisenCheck c = checkGruneisenFiniteStrain<2>(loadTerms("pd-network-N128.txt"), true);
    EXPECT_GT(static_cast<Index>(c.checked.size()), c.exact.size() * 8 / 10);
    EXPECT_LT(c.maxRelError, 1e-5);
}

// The relaxation matters: the relaxed and affine parameters differ (so the check above can
// tell them apart), and the analysis reports the relaxed one.
TEST(ModesGruneisen, AnalysisReportsRelaxedParameters) {
    const auto terms = loadTerms("packing-N64-p1e-2.txt");
    ModesOptions o;
    o.method = ModesMethod::Dense;
    const auto a = analyzeModes<2>(terms, o);
    GruneisenCheckOptions co;
    co.relaxed = true;
    const GruneisenCheck c = checkGruneisenFiniteStrain<2>(terms, true, co);
    ASSERT_EQ(a.gruneisen.size(), c.exact.size());
    // the analysis works on the unpolished reference (max force 1e-10): agreement ~1e-6
    for (Index n = 0; n < a.gruneisen.size(); ++n)
        EXPECT_NEAR(a.gruneisen[n], c.exact[n], 1e-4 * std::max(1.0, std::abs(c.exact[n])));
    EXPECT_GT((a.gruneisen - a.gruneisenAffine).cwiseAbs().maxCoeff(), 1e-2);
}
