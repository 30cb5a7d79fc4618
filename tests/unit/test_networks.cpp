// Network construction (SPEC 2.2): PD networks of packings, biased random cutting,
// lattices and bending angles.
#include <algorithm>
#include <numbers>

#include <gtest/gtest.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/linear/InteractionTerms.hpp"
#include "marginal/protocols/Networks.hpp"
#include "marginal/systems/Summary.hpp"

using namespace marginal;

namespace {

Packing<2> referencePacking(const std::string& name) {
    return io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name).packing();
}

TEST(Networks, PdNetworkOfAPacking) {
    const auto p = referencePacking("packing-N128-p1e-3.txt");
    const auto ps = summarize(p);
    std::vector<Index> particle;
    const auto net = pdNetwork(p, 1.0, &particle);
    EXPECT_EQ(net.size(), ps.n - ps.nRattlers);
    EXPECT_EQ(static_cast<Index>(net.bonds.size()), ps.nContacts);
    ASSERT_EQ(static_cast<Index>(particle.size()), net.size());
    for (Index q = 0; q < net.size(); ++q) EXPECT_EQ(net.positions.col(q), p.positions.col(particle[q]));
    PackingModel<2> model;
    const auto contacts = model.contacts(p);
    for (const auto& b : net.bonds) {
        EXPECT_TRUE(b.explicitImage);
        EXPECT_EQ(net.bondVector(b).norm(), b.restLength) << "every bond exactly at rest";
        EXPECT_EQ(b.stiffness, 1.0);
        // the bond is a contact of the two particles, through the same image
        const Index i = particle[b.i], j = particle[b.j];
        const auto it = std::find_if(contacts.begin(), contacts.end(), [&](const auto& c) {
            return (c.i == i && c.j == j) || (c.i == j && c.j == i);
        });
        ASSERT_NE(it, contacts.end());
        const Vec<2> r = it->i == i ? it->r : Vec<2>(-it->r);
        EXPECT_LT((net.bondVector(b) - r).norm(), 1e-12);
    }
    const auto ns = summarize(net);
    EXPECT_EQ(ns.nRattlers, 0);
    EXPECT_NEAR(ns.z, ps.z, 1e-15);
    EXPECT_LT(ns.maxForce, 1e-15);
    EXPECT_LT(ns.stress.cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Networks, PdNetworkSurvivesATextRoundTrip) {
    const auto net = pdNetwork(referencePacking("packing-N64-p1e-2.txt"));
    const auto back = io::parseText(io::formatText(io::System(net)), "round-trip").network();
    ASSERT_EQ(back.bonds.size(), net.bonds.size());
    for (std::size_t b = 0; b < net.bonds.size(); ++b) {
        EXPECT_EQ(back.bonds[b].image, net.bonds[b].image);
        EXPECT_EQ(back.bonds[b].restLength, net.bonds[b].restLength);
        EXPECT_EQ(back.bondVector(back.bonds[b]), net.bondVector(net.bonds[b]));
    }
}

// Replays a cut and checks every removal against the rule: the bond had the largest
// z_i + z_j among the bonds that may be cut (both ends keep at least D + 1 bonds).
void expectBiasedCut(const Network<2>& start, const CutReport& rep, bool allowLow) {
    std::vector<Index> z = bondCounts(start);
    std::vector<bool> alive(start.bonds.size(), true);
    for (Index e : rep.removedBonds) {
        ASSERT_TRUE(alive[e]);
        Index best = -1;
        for (std::size_t f = 0; f < start.bonds.size(); ++f) {
            if (!alive[f]) continue;
            const auto& b = start.bonds[f];
            if (!allowLow && (z[b.i] <= 3 || z[b.j] <= 3)) continue;
            best = std::max(best, z[b.i] + z[b.j]);
        }
        const auto& b = start.bonds[e];
        EXPECT_EQ(z[b.i] + z[b.j], best);
        if (!allowLow) {
            EXPECT_TRUE(z[b.i] > 3 && z[b.j] > 3);
        }
        --z[b.i];
        --z[b.j];
        alive[e] = false;
    }
}

TEST(Networks, BiasedCuttingFollowsTheRule) {
    const auto pd = pdNetwork(referencePacking("packing-N64-p1e-2.txt"));
    const double z0 = 2.0 * pd.bonds.size() / pd.size();
    ASSERT_GT(z0, 4.35);
    auto net = pd;
    CutOptions o;
    o.targetZ = 4.1;
    o.seed = 5;
    const auto rep = cutNetwork(net, o);
    EXPECT_NEAR(rep.zInitial, z0, 1e-15);
    EXPECT_LE(rep.zFinal, o.targetZ);
    EXPECT_GT(rep.zFinal, o.targetZ - 2.0 / pd.size());
    EXPECT_EQ(static_cast<Index>(net.bonds.size() + rep.removed), static_cast<Index>(pd.bonds.size()));
    const auto z = bondCounts(net);
    EXPECT_GE(*std::min_element(z.begin(), z.end()), 3);
    expectBiasedCut(pd, rep, false);
    // seeded: the same seed gives the same network, another seed (generally) another
    auto again = pd;
    EXPECT_EQ(cutNetwork(again, o).removedBonds, rep.removedBonds);
    auto other = pd;
    o.seed = 6;
    EXPECT_NE(cutNetwork(other, o).removedBonds, rep.removedBonds);
}

TEST(Networks, CuttingBelowTheMinimumNeedsAllowLow) {
    auto net = triangularLattice(6, 6);
    CutOptions o;
    o.targetZ = 2.5;
    EXPECT_THROW(cutNetwork(net, o), Error);
    net = triangularLattice(6, 6);
    o.allowLow = true;
    const auto rep = cutNetwork(net, o);
    EXPECT_LE(rep.zFinal, 2.5);
    EXPECT_GT(rep.nodesBelow, 0);
    expectBiasedCut(triangularLattice(6, 6), rep, true);
}

TEST(Networks, Lattices) {
    const auto tri = triangularLattice(6, 8);
    EXPECT_EQ(tri.size(), 48);
    EXPECT_EQ(tri.bonds.size(), 144u);
    for (const auto& b : tri.bonds) EXPECT_NEAR(tri.bondVector(b).norm(), 1.0, 1e-14);
    for (Index zi : bondCounts(tri)) EXPECT_EQ(zi, 6);
    const auto sq = squareLattice(5, 7);
    EXPECT_EQ(sq.bonds.size(), 70u);
    for (const auto& b : sq.bonds) EXPECT_NEAR(sq.bondVector(b).norm(), 1.0, 1e-14);
    EXPECT_THROW(triangularLattice(6, 7), Error);
}

TEST(Networks, BendingAnglesBetweenAdjacentBonds) {
    auto tri = triangularLattice(6, 6);
    EXPECT_EQ(addBendingAngles(tri, 0.5), 6 * 36);
    std::vector<double> sum(tri.size(), 0.0);
    for (const auto& an : tri.angles) {
        EXPECT_NEAR(an.theta0, std::numbers::pi / 3, 1e-12);
        sum[an.j] += an.theta0;
    }
    for (double s : sum) EXPECT_NEAR(s, 2 * std::numbers::pi, 1e-12);
    // at rest: no forces, no stress
    const auto s = summarize(tri);
    EXPECT_LT(s.maxForce, 1e-14);
    EXPECT_NEAR(s.energy, 0.0, 1e-25);
}

}  // namespace
