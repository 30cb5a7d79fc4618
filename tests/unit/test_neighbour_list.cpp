// Unit tests of the Verlet/cell-list neighbour search (systems/NeighbourList.hpp): the
// contacts it yields must equal a brute-force search over periodic images, in tilted
// cells, for the 1:1.4 bidisperse radii, after many small moves that do not trigger a
// rebuild and after affine cell changes; and it must rebuild only when needed.
#include <algorithm>
#include <set>
#include <utility>

#include <gtest/gtest.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "marginal/core/Rng.hpp"
#include "marginal/systems/PackingModel.hpp"

using namespace marginal;

namespace {

using PairSet = std::set<std::pair<Index, Index>>;

// Brute force: every pair, every image in a 5x5 block of translates (enough for any
// separation shorter than the cell widths in the cells below).
PairSet bruteForceContacts(const Packing<2>& p) {
    PairSet out;
    const Mat<2>& h = p.cell.matrix();
    for (Index i = 0; i < p.size(); ++i)
        for (Index j = i + 1; j < p.size(); ++j) {
            const Vec<2> r0 = p.positions.col(j) - p.positions.col(i);
            const Vec<2> s = p.cell.inverse() * r0;
            const Vec<2> base = r0 - h * Vec<2>(std::round(s[0]), std::round(s[1]));
            const double R = p.radii[i] + p.radii[j];
            for (int a = -2; a <= 2; ++a)
                for (int b = -2; b <= 2; ++b)
                    if ((base + h * Vec<2>(a, b)).norm() < R) out.insert({i, j});
        }
    return out;
}

PairSet modelContacts(PackingModel<2>& model, const Packing<2>& p) {
    PairSet out;
    for (const auto& c : model.contacts(p)) out.insert({c.i, c.j});
    return out;
}

Packing<2> bidisperse(const Mat<2>& h, Index n, std::uint64_t seed) {
    Packing<2> p;
    p.cell = Cell<2>(h);
    p.radii.resize(n);
    p.positions.resize(2, n);
    Rng rng(seed, 3);
    for (Index i = 0; i < n; ++i) {
        p.radii[i] = (i % 2) ? 0.7 : 0.5;
        p.positions.col(i) = h * Vec<2>(rng.uniform(), rng.uniform());
    }
    return p;
}

}  // namespace

TEST(NeighbourList, MatchesBruteForceInTiltedCellUnderSmallMoves) {
    Mat<2> h;
    h << 14.0, 6.0, 0.0, 13.0;  // strongly tilted (gamma ~ 0.46)
    Packing<2> p = bidisperse(h, 180, 21);
    PackingModel<2> model(0.3);
    Rng rng(22);
    for (int step = 0; step < 60; ++step) {
        ASSERT_EQ(modelContacts(model, p), bruteForceContacts(p)) << "step " << step;
        // random moves of up to 0.02 per component: the list must stay valid between rebuilds
        for (Index i = 0; i < p.size(); ++i)
            p.positions.col(i) += Vec<2>(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02));
    }
    // 60 steps x <= 0.028 displacement: a few rebuilds, far fewer than one per step
    const Index rebuilds = model.neighbourList().rebuilds();
    EXPECT_GE(rebuilds, 2);
    EXPECT_LE(rebuilds, 20);
}

TEST(NeighbourList, MatchesBruteForceUnderAffineCellChanges) {
    Mat<2> h;
    h << 12.0, 0.0, 0.0, 12.0;
    Packing<2> p = bidisperse(h, 140, 23);
    PackingModel<2> model(0.3);
    Mat<2> F;
    F << 1.0, 0.01, 0.0, 0.998;  // small shear + compression per step
    for (int step = 0; step < 40; ++step) {
        ASSERT_EQ(modelContacts(model, p), bruteForceContacts(p)) << "step " << step;
        p.affineDeform(F);
    }
    EXPECT_FALSE(p.cell.isRectangular());
}

TEST(NeighbourList, NoRebuildWithoutMotion) {
    Mat<2> h = Mat<2>::Identity() * 12.0;
    Packing<2> p = bidisperse(h, 100, 24);
    PackingModel<2> model;
    model.compute(p, nullptr);
    const Index r0 = model.neighbourList().rebuilds();
    for (int k = 0; k < 5; ++k) model.compute(p, nullptr);
    EXPECT_EQ(model.neighbourList().rebuilds(), r0);
    // a move of more than half the skin forces a rebuild
    p.positions(0, 3) += 0.2;
    model.compute(p, nullptr);
    EXPECT_EQ(model.neighbourList().rebuilds(), r0 + 1);
}

TEST(NeighbourList, RejectsCellSmallerThanInteractionRange) {
    Mat<2> h = Mat<2>::Identity() * 3.0;  // half width 1.5 < 2 * 0.7 + 0.3
    Packing<2> p = bidisperse(h, 4, 25);
    PackingModel<2> model;
    EXPECT_THROW(model.compute(p, nullptr), Error);
}

// Results do not depend on the number of OpenMP threads (deterministic reductions).
// One thread scatters each pair force to both particles, several threads store the pair
// forces and gather them per particle: the same additions in the same order. The system is
// above the model's threshold for threads, so the second route is really taken.
TEST(NeighbourList, ForcesBitIdenticalForAnyThreadCount) {
    Mat<2> h;
    h << 60.0, 9.0, 0.0, 60.0;
    const Index n = 3200;
    ASSERT_GE(n, PackingModel<2>::kParallelThreshold);
    Packing<2> p = bidisperse(h, n, 26);
    Points<2> f1, f2;
    PackingState<2> s1, s2;
    {
        PackingModel<2> model;
        s1 = model.compute(p, &f1);
    }
#ifdef _OPENMP
    const int before = omp_get_max_threads();
    omp_set_num_threads(before == 1 ? 3 : 1);
#endif
    {
        PackingModel<2> model;
        s2 = model.compute(p, &f2);
    }
#ifdef _OPENMP
    omp_set_num_threads(before);
#endif
    EXPECT_EQ(s1.energy, s2.energy);
    EXPECT_TRUE(s1.stress == s2.stress);
    EXPECT_TRUE(f1 == f2);
    EXPECT_GT(f1.cwiseAbs().maxCoeff(), 0.1);  // overlapping: the forces are not trivially equal
}

// Without the stress (a fixed-cell minimization's evaluation) the energy and gradient are
// bit-identical to those of the full evaluation, on one thread and on several, and the
// returned stress is zero.
TEST(NeighbourList, GradientWithoutStressIsBitIdentical) {
    Mat<2> h;
    h << 60.0, 9.0, 0.0, 60.0;
    const Index n = 3200;
    Packing<2> p = bidisperse(h, n, 27);
    const Eigen::Ref<const Points<2>> x(p.positions);
#ifdef _OPENMP
    const int before = omp_get_max_threads();
    for (int threads : {1, 2}) {
        omp_set_num_threads(threads);
#else
    {
#endif
        PackingModel<2> model;
        VecX g1(2 * n), g2(2 * n);
        const auto s1 = model.computeGradient(p.cell, x, p.radii, g1.data(), true);
        const auto s2 = model.computeGradient(p.cell, x, p.radii, g2.data(), false);
        EXPECT_EQ(s1.energy, s2.energy);
        EXPECT_TRUE(g1 == g2);
        EXPECT_GT(s1.stress.norm(), 1e-3);
        EXPECT_EQ(s2.stress.norm(), 0.0);
        const auto s3 = model.computeGradient(p.cell, x, p.radii, nullptr, true);  // energy and stress only
        EXPECT_EQ(s3.energy, s1.energy);
        EXPECT_TRUE(s3.stress == s1.stress);
    }
#ifdef _OPENMP
    omp_set_num_threads(before);
#endif
}
