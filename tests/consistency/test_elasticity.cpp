// Consistency of the elasticity tensor (SPEC 1, 4): two routes to every modulus.
//  - analytic lattices: unit-spring triangular lattice K = sqrt(3)/2, G = sqrt(3)/4
//    (docs/theory-elasticity.md), square lattice without diagonals floppy with 2L - 2
//    zero modes, counted densely and by shift-invert Lanczos;
//  - stress control against strain control: S C = 1;
//  - C from the Schur complement symmetric, and equal to an independent dense solve;
//  - the PD network of a packing has the packing's moduli without pre-stress;
//  - G_simple_shear = C33 + (3 sigma_yy - sigma_xx)/4 (docs/theory-elasticity.md);
//  - body-force response and non-affine fields solve the unpinned equations;
//  - CHOLMOD's OpenMP regions as built or serial: the same factor bit for bit;
//  - the forward half of the solve gives the full solve's Schur complement;
//  - the two-way split (SplitSchur.hpp) gives the one factorization's C, in a rectangular
//    and a tilted cell, and a floppy system split falls back and is reported floppy;
//  - the finite-strain route on a jammed N = 256 packing (Slow: several minimizations).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/SparseCholesky>
#include <gtest/gtest.h>
#include <omp.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/linear/Elasticity.hpp"
#include "marginal/linear/GeometricDissection.hpp"
#include "marginal/linear/LinearResponse.hpp"
#include "marginal/linear/SplitSchur.hpp"
#include "marginal/protocols/Networks.hpp"
#include "marginal/protocols/Relax.hpp"

using namespace marginal;

namespace {

io::SystemFile reference(const std::string& name) {
    return io::read(std::string(MARGINAL_REFERENCE_DIR) + "/" + name);
}

InteractionTerms<2> termsOfFile(const io::SystemFile& f) {
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}

ElasticityOptions withPrestress(bool prestress) {
    ElasticityOptions o;
    o.assemble.prestress = prestress;
    return o;
}

TEST(Elasticity, TriangularLatticeAnalytic) {
    // C11 = C22 = 3 sqrt(3)/4, C12 = C33 = sqrt(3)/4: K = sqrt(3)/2, G = sqrt(3)/4
    const double s3 = std::sqrt(3.0);
    for (auto [nx, ny] : {std::pair<Index, Index>{8, 8}, {12, 10}, {5, 16}}) {
        const auto net = triangularLattice(nx, ny);
        for (bool prestress : {true, false}) {
            const auto r = elasticity<2>(termsOf(net), withPrestress(prestress));
            ASSERT_FALSE(r.floppy);
            EXPECT_NEAR(r.K, s3 / 2, 1e-12);
            EXPECT_NEAR(r.G, s3 / 4, 1e-12);
            EXPECT_NEAR(r.G_simple_shear, s3 / 4, 1e-12);
            EXPECT_NEAR(r.C(0, 0), 3 * s3 / 4, 1e-12);
            EXPECT_NEAR(r.C(1, 1), 3 * s3 / 4, 1e-12);
            EXPECT_NEAR(r.C(0, 1), s3 / 4, 1e-12);
            EXPECT_NEAR(r.C(0, 2), 0.0, 1e-12);
            EXPECT_NEAR(r.C(1, 2), 0.0, 1e-12);
            EXPECT_NEAR(r.z, 6.0, 1e-15);
            EXPECT_NEAR(r.pressure, 0.0, 1e-15);
            // a Bravais lattice deforms affinely: C equals the Born term
            EXPECT_LT((r.C - r.C_affine).cwiseAbs().maxCoeff(), 1e-12);
            EXPECT_TRUE(r.stable);
            EXPECT_LT(r.complianceResidual, 1e-12);
        }
    }
    // the reference file is the same lattice
    const auto r = elasticity<2>(termsOfFile(reference("triangular-8x8.txt")));
    EXPECT_NEAR(r.K, s3 / 2, 1e-12);
    EXPECT_NEAR(r.G, s3 / 4, 1e-12);
}

TEST(Elasticity, SquareLatticeIsFloppy) {
    // Each row can slide along x and each column along y at no cost (to first order):
    // 2L zero modes, minus the two translations removed by pinning.
    for (Index L : {6, 10}) {
        const auto r = elasticity<2>(termsOf(squareLattice(L, L)));
        EXPECT_TRUE(r.floppy);
        EXPECT_EQ(r.nZeroModes, 2 * L - 2);
        EXPECT_EQ(r.nNegativeModes, 0);
        EXPECT_EQ(r.zeroModeMethod, "dense eigenvalues");
        EXPECT_EQ(r.C.size(), 0) << "no moduli for a floppy system";
    }
    // the large-system route: shift-invert Lanczos (forced by denseLimit = 0)
    for (Index L : {10, 24}) {
        ElasticityOptions o;
        o.zeroModes.denseLimit = 0;
        const auto r = elasticity<2>(termsOf(squareLattice(L, L)), o);
        EXPECT_TRUE(r.floppy);
        EXPECT_EQ(r.nZeroModes, 2 * L - 2) << r.zeroModeMethod;
        EXPECT_TRUE(r.zeroModesComplete);
        EXPECT_NE(r.zeroModeMethod.find("Lanczos"), std::string::npos);
    }
}

TEST(Elasticity, ComplianceInvertsC) {
    for (const char* name : {"packing-N64-p1e-2.txt", "packing-N128-p1e-3.txt", "pd-network-N128.txt"})
        for (bool prestress : {true, false}) {
            const auto r = elasticity<2>(termsOfFile(reference(name)), withPrestress(prestress));
            ASSERT_TRUE(r.hasCompliance) << name << ": " << r.complianceNote;
            EXPECT_LT((r.S * r.C - MatX::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-10) << name;
            EXPECT_LT(r.complianceResidual, 1e-10) << name;
            EXPECT_EQ(r.complianceInertia.negative, 0) << name;
        }
}

// Ordering::Best takes AMD alone while AMD's factor is cheap (far below the 1e10 flops at
// which a nested dissection is tried); every ordering gives the same moduli, and the flop
// and fill counts judged on the node graph are CHOLMOD's own on the DOF matrix.
TEST(Elasticity, CholeskyOrderingsAgreeAndBestKeepsAmdForSmallFactors) {
    const auto terms = termsOfFile(reference("packing-N128-p1e-3.txt"));
    const auto best = elasticity<2>(terms);
    const auto& s = best.cholesky;
    EXPECT_EQ(s.ordering, "amd");
    EXPECT_GT(s.flopsAmd, 0.0);
    EXPECT_LT(s.flopsAmd, 1e10);
    EXPECT_EQ(s.flopsMetis, 0.0) << "no nested dissection tried for a small factor";
    EXPECT_EQ(s.flopsGeometric, 0.0);
    EXPECT_EQ(s.blockSize, 2) << "orderings on the node graph";
    EXPECT_EQ(s.flops, s.flopsAmd);
    EXPECT_EQ(s.nnzL, s.lnzAmd);
    for (auto o : {SparseCholesky::Ordering::Amd, SparseCholesky::Ordering::Metis, SparseCholesky::Ordering::Geometric}) {
        ElasticityOptions opt;
        opt.ordering = o;
        const auto r = elasticity<2>(terms, opt);
        EXPECT_LT((r.C - best.C).cwiseAbs().maxCoeff(), 1e-12);
        const auto& c = r.cholesky;
        const char* name = o == SparseCholesky::Ordering::Amd ? "amd" : o == SparseCholesky::Ordering::Metis ? "metis" : "geometric";
        EXPECT_EQ(c.ordering, name);
        const double judged = o == SparseCholesky::Ordering::Amd ? c.flopsAmd
                              : o == SparseCholesky::Ordering::Metis ? c.flopsMetis
                                                                     : c.flopsGeometric;
        EXPECT_EQ(c.flops, judged) << name << ": node-graph count equals CHOLMOD's";
    }
}

// The geometric nested dissection on a periodic triangular lattice (64 x 64 nodes): the
// torus is opened by two lines of nodes (the root separator, eliminated last), and the
// factor needs fewer flops than AMD's and no more than 1.5 times METIS's (measured: see
// the printed counts); the moduli are the lattice's.
TEST(Elasticity, GeometricNestedDissectionOnALattice) {
    const auto terms = termsOf(triangularLattice(64, 64));
    std::array<double, 3> flops{};
    int k = 0;
    for (auto o : {SparseCholesky::Ordering::Amd, SparseCholesky::Ordering::Metis, SparseCholesky::Ordering::Geometric}) {
        ElasticityOptions opt;
        opt.ordering = o;
        const auto r = elasticity<2>(terms, opt);
        ASSERT_FALSE(r.floppy);
        EXPECT_NEAR(r.K, std::sqrt(3.0) / 2.0, 1e-11);
        EXPECT_NEAR(r.G, std::sqrt(3.0) / 4.0, 1e-11);
        flops[k++] = r.cholesky.flops;
    }
    std::printf("flops: amd %.4g, metis %.4g, geometric %.4g\n", flops[0], flops[1], flops[2]);
    EXPECT_LT(flops[2], flops[0]);
    EXPECT_LT(flops[2], 1.5 * flops[1]);
    // the dissection itself: every node in a set, the root (last set) about two lattice lines
    const Index n = 64 * 64;
    MatX s(2, n);
    std::vector<int> start(n + 1, 0), adj;
    {
        std::vector<std::vector<int>> nb(n);
        for (const auto& p : terms.pairs) {
            nb[p.i].push_back(static_cast<int>(p.j));
            nb[p.j].push_back(static_cast<int>(p.i));
        }
        for (Index u = 0; u < n; ++u) {
            s.col(u) = terms.cell.wrappedFractional(terms.positions.col(u));
            adj.insert(adj.end(), nb[u].begin(), nb[u].end());
            start[u + 1] = static_cast<int>(adj.size());
        }
    }
    VecX w(2);
    w << terms.cell.width(0), terms.cell.width(1);
    const auto sets = geometricDissection(start, adj, s, w);
    const int root = *std::max_element(sets.begin(), sets.end());
    EXPECT_EQ(*std::min_element(sets.begin(), sets.end()), 0);
    const auto rootSize = std::count(sets.begin(), sets.end(), root);
    EXPECT_GE(rootSize, 64);
    EXPECT_LE(rootSize, 2 * 64 + 2);
}

// CHOLMOD's own OpenMP regions (4 threads as built) and the serial guard give the same
// factor bit for bit (they copy and scatter into distinct entries), and the guard leaves
// the OpenMP setting as it found it. The 64 x 64 lattice has supernodes large enough for
// CHOLMOD to start its regions.
TEST(Elasticity, CholmodOpenMpRegionsSerialOrAsBuiltGiveTheSameBits) {
    const auto terms = termsOf(triangularLattice(64, 64));
    const auto red = assemble<2>(terms, StrainColumns<2>::voigtAndSimpleShear(), AssembleOptions{});
    const SparseMat& K = red.blocks.Kpp;
    const int levels = omp_get_max_active_levels();
    std::vector<MatX> x;
    for (auto t : {SparseCholesky::CholmodThreads::AsBuilt, SparseCholesky::CholmodThreads::Serial,
                   SparseCholesky::CholmodThreads::Auto}) {
        SparseCholesky ch;
        ch.setCholmodThreads(t);
        ch.analyze(K, SparseCholesky::Ordering::Amd, 2);
        ASSERT_TRUE(ch.factorize(K));
        EXPECT_EQ(omp_get_max_active_levels(), levels);
        x.push_back(ch.solve(red.blocks.Kpe));
    }
    EXPECT_EQ(x[0], x[1]);
    EXPECT_EQ(x[0], x[2]);
    EXPECT_GT(x[0].cwiseAbs().maxCoeff(), 0.0);
}

// The forward half of the solve (Y = L^-1 P K_pe, Y^T Y) gives the quadratic form
// K_pe^T K_pp^-1 K_pe of the full solve, exactly symmetric; C is the same whether the
// non-affine fields are kept (full solve) or not (forward half only).
TEST(Elasticity, ForwardHalfSolveGivesTheSchurComplement) {
    const auto terms = termsOfFile(reference("packing-N128-p1e-3.txt"));
    LinearResponse<2> resp(terms, StrainColumns<2>::voigtAndSimpleShear());
    ASSERT_TRUE(resp.rigid());
    const MatX forward = resp.strainQuadraticForm();
    const MatX& Kpe = resp.hessian().blocks.Kpe;
    const MatX full = Kpe.transpose() * resp.solveReduced(Kpe);
    EXPECT_EQ(forward, forward.transpose());
    EXPECT_LT((forward - full).cwiseAbs().maxCoeff(), 1e-12 * full.cwiseAbs().maxCoeff());
    ElasticityOptions keep;
    keep.keepNonAffine = true;
    const auto a = elasticity<2>(terms), b = elasticity<2>(terms, keep);
    EXPECT_LT((a.C - b.C).cwiseAbs().maxCoeff(), 1e-12 * a.C.cwiseAbs().maxCoeff());
    EXPECT_NEAR(a.G_simple_shear, b.G_simple_shear, 1e-12 * a.C.cwiseAbs().maxCoeff());
    // an LDL^T factor has no forward half of this form
    SparseCholesky ldlt(SparseCholesky::Kind::LDLT);
    ldlt.analyze(resp.hessian().blocks.Kpp);
    ASSERT_TRUE(ldlt.factorize(resp.hessian().blocks.Kpp));
    EXPECT_THROW(ldlt.solveForward(Kpe), Error);
}

// k x k periodic tiling of a packing: an equilibrium with the tile's contacts, whose
// moduli are the tile's (the response of a periodic system is periodic with the tile).
Packing<2> tiled(const Packing<2>& p, int k) {
    Packing<2> t;
    const Mat<2>& h = p.cell.matrix();
    t.cell = Cell<2>(h * static_cast<double>(k));
    t.positions.resize(2, p.size() * k * k);
    t.radii.resize(p.size() * k * k);
    Index q = 0;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b)
            for (Index i = 0; i < p.size(); ++i, ++q) {
                t.positions.col(q) = p.cell.wrap(p.positions.col(i)) + h * Vec<2>(a, b);
                t.radii[q] = p.radii[i];
            }
    return t;
}

// The two-way split of the Schur complement (two halves factored at once, SplitSchur.hpp)
// against one factorization of K_pp: the same C to 1e-12 (relative to max |C_ij|), forced
// with Split::Always on however many threads, for
//  - a jammed N = 1024 packing (phi = 0.87, pre-stress),
//  - the same sheared affinely by 0.2 and relaxed again: a tilted cell, which the cut
//    follows along its lattice lines,
//  - a 4 x 4 tiling of the N = 128 reference packing without pre-stress, whose C is the
//    tile's (with pre-stress the tiling is unstable: finite-wavevector modes).
TEST(Elasticity, SplitSchurComplementEqualsOneFactorization) {
    Packing<2> jammed = randomBidisperse<2>(1024, 0.87, 3);
    relaxFixedCell(jammed, RelaxOptions{});
    Packing<2> sheared = jammed;
    Mat<2> F = Mat<2>::Identity();
    F(0, 1) = 0.2;
    sheared.affineDeform(F);
    relaxFixedCell(sheared, RelaxOptions{});
    const Packing<2> tile = reference("packing-N128-p1e-3.txt").packing();
    const std::array<std::pair<Packing<2>, bool>, 3> systems{
        {{jammed, true}, {sheared, true}, {tiled(tile, 4), false}}};
    for (std::size_t k = 0; k < systems.size(); ++k) {
        const auto& [p, prestress] = systems[k];
        const auto terms = termsOf(p);
        ElasticityOptions one = withPrestress(prestress), two = withPrestress(prestress);
        one.split = ElasticityOptions::Split::Never;
        two.split = ElasticityOptions::Split::Always;
        const auto a = elasticity<2>(terms, one), b = elasticity<2>(terms, two);
        ASSERT_FALSE(a.floppy) << "system " << k;
        ASSERT_FALSE(b.floppy) << "system " << k;
        EXPECT_EQ(a.splitSeparatorNodes, 0);
        EXPECT_GT(b.splitSeparatorNodes, 0) << b.schurRoute;
        EXPECT_LT(b.splitSeparatorNodes, terms.nNodes / 10);
        EXPECT_EQ(b.schurRoute.rfind("split: separator", 0), 0u) << b.schurRoute;
        const double scale = a.C.cwiseAbs().maxCoeff();
        EXPECT_LT((a.C - b.C).cwiseAbs().maxCoeff(), 1e-12 * scale) << "system " << k;
        EXPECT_NEAR(a.G_simple_shear, b.G_simple_shear, 1e-12 * scale);
        // the compliance (second factorization, its ordering from an analysis alone)
        ASSERT_TRUE(b.hasCompliance) << b.complianceNote;
        EXPECT_LT(b.complianceResidual, 1e-10);
        if (k == 2) {  // the tiling has the tile's moduli
            const auto t = elasticity<2>(termsOf(tile), withPrestress(false));
            EXPECT_LT((t.C - b.C).cwiseAbs().maxCoeff(), 1e-10 * scale);
        }
    }
    // too small to split: the one factorization, with the reason
    ElasticityOptions two;
    two.split = ElasticityOptions::Split::Always;
    const auto small = elasticity<2>(termsOf(tile), two);
    EXPECT_EQ(small.splitSeparatorNodes, 0);
    EXPECT_NE(small.schurRoute.find("one factorization"), std::string::npos) << small.schurRoute;
}

// A floppy system offered to the split: a half (or Sigma) is not positive definite, or
// rcond is tiny; the one factorization then reports it floppy, with its zero modes.
TEST(Elasticity, SplitOfAFloppySystemFallsBackAndReportsFloppy) {
    const Index L = 24;
    ElasticityOptions o;
    o.split = ElasticityOptions::Split::Always;
    const auto r = elasticity<2>(termsOf(squareLattice(L, L)), o);
    EXPECT_TRUE(r.floppy);
    EXPECT_EQ(r.nZeroModes, 2 * L - 2) << r.zeroModeMethod;
    EXPECT_EQ(r.C.size(), 0);
    EXPECT_EQ(r.splitSeparatorNodes, 0);
    EXPECT_NE(r.schurRoute.find("one factorization"), std::string::npos) << r.schurRoute;
    // the split itself says why
    const auto red = assemble<2>(termsOf(squareLattice(L, L)), StrainColumns<2>::voigtAndSimpleShear(), {});
    const auto co = nodeCoordinates(termsOf(squareLattice(L, L)), red.map);
    const auto sr = splitQuadraticForm(red.blocks.Kpp, red.blocks.Kpe, 2, co);
    EXPECT_GT(sr.separatorNodes, 0) << sr.note;
    // it got as far as a factorization, which found K_pp not positive definite (or a tiny rcond)
    EXPECT_TRUE((!sr.done && sr.note.find("not positive definite") != std::string::npos) ||
                (sr.done && sr.rcond < 1e-12))
        << sr.note << " rcond " << sr.rcond;
    EXPECT_TRUE(r.schurRoute.find("not positive definite") != std::string::npos ||
                r.schurRoute.find("too small") != std::string::npos)
        << r.schurRoute;
}

TEST(Elasticity, UnstableIsostaticPacking) {
    // z = 4 exactly: with pre-stress C has one negative eigenvalue (K_pp is positive
    // definite), without it C has a zero eigenvalue and no compliance.
    const auto terms = termsOfFile(reference("packing-N256-p1e-4.txt"));
    const auto a = elasticity<2>(terms, withPrestress(true));
    EXPECT_FALSE(a.floppy);
    EXPECT_FALSE(a.stable);
    EXPECT_LT(a.C_minEigenvalue, -0.1);
    ASSERT_TRUE(a.hasCompliance) << a.complianceNote;
    EXPECT_LT(a.complianceResidual, 1e-10);
    EXPECT_EQ(a.complianceCholesky.method, "simplicial LDL^T");
    EXPECT_EQ(a.complianceInertia.negative, 1) << "Sylvester: one negative eigenvalue of C";
    const auto b = elasticity<2>(terms, withPrestress(false));
    EXPECT_FALSE(b.floppy);
    EXPECT_TRUE(b.cSingular);
    EXPECT_FALSE(b.stable);
    EXPECT_FALSE(b.hasCompliance);
    EXPECT_NE(b.complianceNote.find("singular"), std::string::npos);
}

TEST(Elasticity, SchurComplementSymmetricAndIndependentSolve) {
    for (const char* name : {"packing-N64-p1e-2.txt", "packing-N128-p1e-3.txt"})
        for (bool prestress : {true, false}) {
            const auto r = elasticity<2>(termsOfFile(reference(name)), withPrestress(prestress));
            const auto& H = r.hessian.blocks;
            // Eigen's SimplicialLDLT on the full matrix: a solver independent of CHOLMOD
            Eigen::SimplicialLDLT<SparseMat> ldlt(H.fullKpp());
            ASSERT_EQ(ldlt.info(), Eigen::Success);
            const MatX raw = (H.Kee - H.Kpe.transpose() * ldlt.solve(H.Kpe)) / H.volume;
            const MatX C = raw.topLeftCorner(3, 3);
            EXPECT_LT((C - C.transpose()).cwiseAbs().maxCoeff(), 1e-12) << name << " C symmetric";
            EXPECT_LT((C - r.C).cwiseAbs().maxCoeff(), 1e-12) << name;
            EXPECT_NEAR(raw(3, 3), r.G_simple_shear, 1e-12) << name;
        }
}

TEST(Elasticity, PdNetworkHasThePackingsModuliWithoutPrestress) {
    for (const char* name : {"packing-N64-p1e-2.txt", "packing-N128-p1e-3.txt", "packing-N256-p1e-4.txt"}) {
        const auto f = reference(name);
        const auto pack = elasticity<2>(termsOf(f.packing()), withPrestress(false));
        const auto net = pdNetwork(f.packing());
        for (bool prestress : {true, false}) {  // the PD network is unstressed: both agree
            const auto r = elasticity<2>(termsOf(net), withPrestress(prestress));
            ASSERT_FALSE(r.floppy);
            EXPECT_EQ(r.nRattlers, 0) << name;
            EXPECT_EQ(r.nContacts, pack.nContacts) << name;
            const double scale = pack.C.cwiseAbs().maxCoeff();
            EXPECT_LT((r.C - pack.C).cwiseAbs().maxCoeff(), 1e-10 * scale) << name;
            EXPECT_NEAR(r.G_simple_shear, pack.G_simple_shear, 1e-10 * scale) << name;
            EXPECT_LT(r.stress.cwiseAbs().maxCoeff(), 1e-15) << name << ": PD networks start unstressed";
        }
    }
}

TEST(Elasticity, SimpleShearModulusFromC) {
    // G_simple_shear = C33 + (3 sigma_yy - sigma_xx)/4, exact (docs/theory-elasticity.md)
    for (const char* name : {"packing-N64-p1e-2.txt", "packing-N128-p1e-3.txt", "packing-N256-p1e-4.txt"})
        for (bool prestress : {true, false}) {
            const auto r = elasticity<2>(termsOfFile(reference(name)), withPrestress(prestress));
            const double sxx = prestress ? r.stress(0, 0) : 0.0, syy = prestress ? r.stress(1, 1) : 0.0;
            EXPECT_NEAR(r.G_simple_shear, r.C(2, 2) + (3 * syy - sxx) / 4, 1e-12) << name;
            if (prestress) {
                EXPECT_GT(std::abs(3 * syy - sxx) / 4, 1e-5) << "the test must be able to fail";
            }
        }
}

TEST(Elasticity, BodyForceAndNonAffineFieldsSolveTheUnpinnedEquations) {
    const auto f = reference("packing-N128-p1e-3.txt");
    const auto terms = termsOf(f.packing());
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();
    LinearResponse<2> resp(terms, strains);
    ASSERT_TRUE(resp.rigid());
    AssembleOptions all;
    all.pin = false;
    const auto full = assemble<2>(terms, strains, all);  // rattlers removed, nothing pinned
    const SparseMat K = full.blocks.fullKpp();
    auto reduceFull = [&](const Points<2>& field) {
        VecX v(full.map.nDofs);
        for (Index i = 0; i < field.cols(); ++i)
            if (full.map.dof[i] >= 0) v.segment<2>(full.map.dof[i]) = field.col(i);
        return v;
    };
    // a body force with a net component, which the response must remove
    Points<2> F(2, terms.nNodes);
    for (Index i = 0; i < terms.nNodes; ++i) F.col(i) = Vec<2>(std::sin(0.3 * i), std::cos(0.7 * i) + 0.1);
    Vec<2> net;
    const Points<2> u = resp.displacement(F, &net);
    Points<2> Fb = F;
    Index active = 0;
    for (Index i = 0; i < terms.nNodes; ++i) active += !full.rattler[i];
    for (Index i = 0; i < terms.nNodes; ++i) Fb.col(i) -= net / static_cast<double>(active);
    const VecX res = K * reduceFull(u) - reduceFull(Fb);
    EXPECT_LT(res.cwiseAbs().maxCoeff(), 1e-10 * F.cwiseAbs().maxCoeff());
    Vec<2> mean = Vec<2>::Zero();
    for (Index i = 0; i < terms.nNodes; ++i) {
        if (full.rattler[i]) {
            EXPECT_EQ(u.col(i).norm(), 0.0);
        } else {
            mean += u.col(i);
        }
    }
    EXPECT_LT(mean.norm(), 1e-12 * u.cwiseAbs().maxCoeff());
    EXPECT_GT(net.norm(), 1.0) << "the test force has a net part";
    // non-affine fields: K u_a = -K_pe[:, a] for every strain column
    for (Index a = 0; a < strains.size(); ++a) {
        const VecX r = K * reduceFull(resp.nonAffine(a)) + full.blocks.Kpe.col(a);
        EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-10 * full.blocks.Kpe.col(a).cwiseAbs().maxCoeff()) << "strain " << a;
    }
    // the elasticity result keeps the same fields on request
    ElasticityOptions o;
    o.keepNonAffine = true;
    const auto r = elasticity<2>(terms, o);
    ASSERT_EQ(r.nonAffineFields.size(), 4u);
    EXPECT_LT((r.nonAffineFields[2] - resp.nonAffine(2)).cwiseAbs().maxCoeff(), 1e-12);
}

// ---------------------------------------------------------------- finite strain (Slow)

// Stress conjugate to the Voigt strains of the reference configuration, at strain e:
// (1/V0) dU/de_a = (V(e)/V0) tr(M_a F^-1 sigma(e)) (docs/theory-elasticity.md).
Eigen::Vector3d conjugateStress(const Packing<2>& p, const Mat<2>& F, double V0) {
    PackingState<2> st;
    maxForce(p, &st);
    Eigen::Vector3d s;
    const Mat<2> Fi = F.inverse();
    for (int a = 0; a < 3; ++a) s[a] = (voigtGenerator<2>(a) * Fi * st.stress).trace() * p.cell.volume() / V0;
    return s;
}

TEST(ElasticitySlow, SchurComplementEqualsFiniteStrain) {
    const auto tStart = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - tStart).count(); };
    auto start = randomBidisperse<2>(256, 0.842 + 2.3e-3, 7);
    PressureOptions po;
    po.target = 1e-3;
    relaxToPressure(start, po, RelaxOptions{});
    // Drop the rattlers (they would only slow the tight minimizations down: nearly free
    // DOFs), then relax the rest to a much tighter force balance (FIRE, then Newton).
    const auto rattler = findRattlers<2>(start.size(), termsOf(start).pairs);
    Packing<2> p;
    p.cell = start.cell;
    for (Index i = 0; i < start.size(); ++i)
        if (!rattler[i]) {
            p.positions.conservativeResize(2, p.size() + 1);
            p.radii.conservativeResize(p.size());
            p.positions.col(p.size() - 1) = start.positions.col(i);
            p.radii[p.size() - 1] = start.radii[i];
        }
    RelaxOptions ro;
    ro.forceTol = 1e-13;
    ro.newton = true;
    relaxFixedCell(p, ro);
    RecordProperty("prepare_seconds", std::to_string(elapsed()));
    const auto r = elasticity<2>(termsOf(p));
    ASSERT_FALSE(r.floppy);
    ASSERT_TRUE(r.stable);
    const double V0 = p.cell.volume(), h = 1e-7;
    MatX Cfd(3, 3);
    for (int b = 0; b < 3; ++b) {
        Eigen::Vector3d sp, sm;
        for (int sign : {1, -1}) {
            Packing<2> q = p;
            const Mat<2> F = Mat<2>::Identity() + sign * h * voigtGenerator<2>(b);
            q.affineDeform(F);
            relaxFixedCell(q, ro);
            (sign > 0 ? sp : sm) = conjugateStress(q, F, V0);
        }
        Cfd.col(b) = (sp - sm) / (2 * h);
    }
    const double scale = r.C.cwiseAbs().maxCoeff();
    RecordProperty("C_relative_difference", fmt::format("{:.3e}", (Cfd - r.C).cwiseAbs().maxCoeff() / scale));
    EXPECT_LT((Cfd - r.C).cwiseAbs().maxCoeff(), 1e-5 * scale) << "finite strain:\n" << Cfd << "\nSchur:\n" << r.C;
    // simple shear: d sigma_xy / d gamma of the Cauchy stress
    double sxy[2];
    for (int sign : {1, -1}) {
        Packing<2> q = p;
        q.affineDeform(Mat<2>::Identity() + sign * h * simpleShearGenerator<2>());
        relaxFixedCell(q, ro);
        PackingState<2> st;
        maxForce(q, &st);
        sxy[sign > 0 ? 0 : 1] = st.stress(0, 1);
    }
    const double gss = (sxy[0] - sxy[1]) / (2 * h);
    RecordProperty("G_simple_shear_relative_difference",
                   fmt::format("{:.3e}", std::abs(gss - r.G_simple_shear) / scale));
    EXPECT_NEAR(gss, r.G_simple_shear, 1e-5 * scale);
    RecordProperty("seconds", std::to_string(elapsed()));
}

}  // namespace
