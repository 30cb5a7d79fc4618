// Damping laws (interactions/DampingLaws.hpp) and damping matrices
// (rheology/DampedSystem.hpp): B must be the second derivative of the Rayleigh
// dissipation function computed from the physical velocities of the material points at
// each contact (rotations included) or of each particle relative to the affine flow,
// checked by finite differences; the method of equivalent damping against its closed
// form (thesis 6.25).
#include <random>

#include <gtest/gtest.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/rheology/DampedSystem.hpp"

using namespace marginal;

namespace {

struct Loaded {
    io::SystemFile file;
    InteractionTerms<2> terms;
    Points<2> positions;
};

Loaded load(const std::string& name) {
    Loaded l;
    l.file = io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
    if (l.file.isPacking()) {
        l.terms = termsOf(l.file.packing());
        l.positions = l.file.packing().positions;
    } else {
        l.terms = termsOf(l.file.network());
        l.positions = l.file.network().positions;
    }
    return l;
}

// Rayleigh dissipation from generalized velocities, through the physical (lab-frame)
// velocities: V_i = udot_i + gammadot M X_i, the periodic image of j at X_i + r.
double physicalDissipation(const DampedSystem<2>& s, const Loaded& l, const VecX& qdot) {
    const Mat<2> M = simpleShearGenerator<2>();
    const double gd = qdot[s.gammaDof];
    auto udot = [&](Index i) {
        const Index d = s.uDof[static_cast<size_t>(i)];
        return d >= 0 ? Vec<2>(qdot[d], qdot[d + 1]) : Vec<2>(Vec<2>::Zero());
    };
    auto spin = [&](Index i) {
        const Index d = s.thetaDof[static_cast<size_t>(i)];
        return d >= 0 ? qdot[d] : 0.0;
    };
    double R = 0.0;
    if (s.options.law == DampingLawKind::Contact) {
        const ContactDamping law{s.options.tau1, s.options.beta};
        for (const auto& c : l.terms.pairs) {
            if (s.rattler[c.i] || s.rattler[c.j]) continue;
            const Vec<2> Xi = l.positions.col(c.i), Xj = Xi + c.r;
            const Vec<2> Vi = udot(c.i) + gd * M * Xi, Vj = udot(c.j) + gd * M * Xj;
            const bool rot = s.nTheta > 0;
            R += law.dissipation(c.r, Vi, Vj, spin(c.i), spin(c.j), rot ? l.terms.radii[c.i] : 0.0,
                                 rot ? l.terms.radii[c.j] : 0.0);
        }
    } else {
        const StokesDrag law{s.options.tau1, s.options.etaF};
        Points<2> V(2, 0), X(2, 0);
        for (Index i = 0; i < s.nNodes; ++i) {
            if (s.uDof[static_cast<size_t>(i)] < 0) continue;
            V.conservativeResize(Eigen::NoChange, V.cols() + 1);
            X.conservativeResize(Eigen::NoChange, X.cols() + 1);
            X.col(X.cols() - 1) = l.positions.col(i);
            V.col(V.cols() - 1) = udot(i) + gd * M * l.positions.col(i);
        }
        R = law.dissipation(V, X, gd, s.volume);
    }
    return R;
}

void checkFiniteDifferences(const std::string& name, const DampingOptions& opt) {
    const Loaded l = load(name);
    const DampedSystem<2> s = buildDampedSystem<2>(l.terms, l.positions, opt);
    const MatX B = MatX(symmetricFromUpper(s.B));
    std::mt19937_64 rng(7);
    std::normal_distribution<double> gauss;
    VecX q(s.nDofs);
    for (Index k = 0; k < q.size(); ++k) q[k] = gauss(rng);
    // R is a quadratic form: R(q) = q^T B q / 2 exactly
    const double R = physicalDissipation(s, l, q);
    EXPECT_NEAR(R, 0.5 * q.dot(B * q), 1e-12 * std::abs(R)) << name;
    // gradient dR/dqdot = B qdot by central differences (exact for a quadratic up to rounding)
    const double h = 1e-3;
    const VecX Bq = B * q;
    double maxErr = 0.0;
    for (Index a = 0; a < s.nDofs; ++a) {
        VecX qp = q, qm = q;
        qp[a] += h;
        qm[a] -= h;
        const double g = (physicalDissipation(s, l, qp) - physicalDissipation(s, l, qm)) / (2 * h);
        maxErr = std::max(maxErr, std::abs(g - Bq[a]));
    }
    EXPECT_LT(maxErr, 1e-8 * Bq.cwiseAbs().maxCoeff()) << name;
    // second differences for a sample of entries (gamma row and column included)
    std::uniform_int_distribution<Index> pick(0, s.nDofs - 1);
    double maxHess = 0.0;
    for (int t = 0; t < 300; ++t) {
        const Index a = t < 10 ? s.gammaDof : pick(rng), b = t < 10 ? pick(rng) : pick(rng);
        auto Rab = [&](double sa, double sb) {
            VecX qq = VecX::Zero(s.nDofs);
            qq[a] += sa;
            qq[b] += sb;
            return physicalDissipation(s, l, qq);
        };
        const double fd = (Rab(h, h) - Rab(h, -h) - Rab(-h, h) + Rab(-h, -h)) / (4 * h * h);
        maxHess = std::max(maxHess, std::abs(fd - B(a, b)));
    }
    EXPECT_LT(maxHess, 1e-7 * B.cwiseAbs().maxCoeff()) << name;
}

}  // namespace

TEST(DampingMatrix, BalancedContactWithRotationsEqualsFiniteDifferences) {
    DampingOptions o;
    o.law = DampingLawKind::Contact;
    o.beta = 1.0;
    checkFiniteDifferences("packing-N64-p1e-2.txt", o);
}

TEST(DampingMatrix, ImbalancedContactEqualsFiniteDifferences) {
    DampingOptions o;
    o.law = DampingLawKind::Contact;
    o.beta = 0.3;
    o.tau1 = 2.5;
    checkFiniteDifferences("packing-N64-p1e-2.txt", o);
    o.rotations = false;
    checkFiniteDifferences("packing-N64-p1e-2.txt", o);
    o.beta = 0.0;
    checkFiniteDifferences("packing-N64-p1e-2.txt", o);
}

TEST(DampingMatrix, StokesDragEqualsFiniteDifferences) {
    DampingOptions o;
    o.law = DampingLawKind::Stokes;
    o.etaF = 0.7;
    checkFiniteDifferences("packing-N64-p1e-2.txt", o);
}

TEST(DampingMatrix, NetworkBondsEqualFiniteDifferences) {
    DampingOptions o;
    o.law = DampingLawKind::Contact;
    o.beta = 0.5;
    checkFiniteDifferences("pd-network-N128.txt", o);
    o.law = DampingLawKind::Stokes;
    checkFiniteDifferences("pd-network-N128.txt", o);
}

TEST(DampingMatrix, LayoutRotationsPinningAndWeights) {
    const Loaded l = load("packing-N64-p1e-2.txt");
    DampingOptions o;
    const auto c = buildDampedSystem<2>(l.terms, l.positions, o);
    const Index active = c.nNodes - c.nRattlers;
    EXPECT_EQ(c.nU, 2 * (active - 1));  // one node pinned
    EXPECT_EQ(c.nTheta, active);        // every non-rattler rotates
    EXPECT_EQ(c.gammaDof, c.nDofs - 1);
    EXPECT_EQ(c.K.nonZeros(), c.B.nonZeros());
    // unit weights rebuild B exactly; weight 2 doubles it
    const SparseMat B1 = c.dampingMatrix(VecX::Ones(static_cast<Index>(c.dampers.size())));
    const SparseMat B2 = c.dampingMatrix(VecX::Constant(static_cast<Index>(c.dampers.size()), 2.0));
    EXPECT_LT((MatX(B1) - MatX(c.B)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((MatX(B2) - 2.0 * MatX(c.B)).cwiseAbs().maxCoeff(), 1e-13);
    o.law = DampingLawKind::Stokes;
    const auto s = buildDampedSystem<2>(l.terms, l.positions, o);
    EXPECT_EQ(s.nU, 2 * active);  // nothing pinned
    EXPECT_EQ(s.nTheta, 0);
    o.law = DampingLawKind::Contact;
    o.beta = 0.0;
    EXPECT_EQ(buildDampedSystem<2>(l.terms, l.positions, o).nTheta, 0);  // no sliding friction, no rotations
}

TEST(EquivalentDamping, LinearPolarizationMatchesClosedForm) {
    for (double alpha : {0.5, 2.0 / 3.0, 1.0, 1.5, 2.0})
        for (double amp : {1e-6, 0.3, 7.0}) {
            const Vec<2> a(0.6 * amp, 0.8 * amp), b = Vec<2>::Zero();
            const double want = equivalentDampingFactorLinear(alpha, amp);
            EXPECT_NEAR(equivalentDampingFactor(alpha, a, b), want, 1e-9 * want) << alpha << " " << amp;
            // the phase of a linear polarization does not matter
            EXPECT_NEAR(equivalentDampingFactor(alpha, 0.5 * a, std::sqrt(0.75) * a), want, 1e-9 * want);
        }
}

TEST(EquivalentDamping, CircularMotionHasConstantSpeed) {
    // |w| = A at all times: <|w|^(alpha+1)> / <|w|^2> = A^(alpha - 1)
    for (double alpha : {0.5, 1.0, 1.7}) {
        const double A = 0.37;
        EXPECT_NEAR(equivalentDampingFactor(alpha, Vec<2>(A, 0), Vec<2>(0, A)), std::pow(A, alpha - 1.0),
                    1e-12 * std::pow(A, alpha - 1.0));
    }
    EXPECT_NEAR(equivalentDampingFactor(1.0, Vec<2>(0.3, -0.2), Vec<2>(0.05, 0.4)), 1.0, 1e-13);
}
