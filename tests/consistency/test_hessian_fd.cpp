// Finite-difference checks of every derivative the linear response uses (SPEC 4):
//  - each evaluator (harmonic contact, spring, bending angle) in relative coordinates:
//    gradient and Hessian against central differences of its energy, with and without
//    pre-stress;
//  - the assembled blocks dU/du, dU/de, K_pp, K_pe, K_ee of a network (springs with
//    image offsets, a bond to its own periodic image, bending angles) and of a packing
//    (harmonic contacts), in a tilted cell and away from equilibrium, against central
//    differences of an independently written energy E(u, e): the strain maps every
//    position X -> F (X + u) and the cell h -> F h, F = 1 + sum_a e_a M_a (Voigt strains
//    plus simple shear). Without pre-stress the reference energy is that of springs at
//    their current length (and angle springs at their current angle).
// Step sizes: gradient h = 1e-6 (error ~ h^2 E''' ~ 1e-12); Hessian from energies,
// h = 1e-4 (truncation ~ 1e-9, rounding ~ eps E / h^2 ~ 1e-8): tolerance 1e-6 on entries
// of order one, while a missing pre-stress term would be off by ~ 1e-1.
#include <functional>
#include <numbers>

#include <gtest/gtest.h>

#include "marginal/core/Rng.hpp"
#include "marginal/linear/Assemble.hpp"
#include "marginal/protocols/Networks.hpp"

using namespace marginal;

namespace {

using Energy = std::function<double(const VecX&)>;

VecX fdGradient(const Energy& E, const VecX& q0, double h) {
    VecX g(q0.size());
    for (Index p = 0; p < q0.size(); ++p) {
        VecX a = q0, b = q0;
        a[p] += h;
        b[p] -= h;
        g[p] = (E(a) - E(b)) / (2 * h);
    }
    return g;
}

MatX fdHessian(const Energy& E, const VecX& q0, double h) {
    const Index n = q0.size();
    MatX H(n, n);
    const double e0 = E(q0);
    for (Index p = 0; p < n; ++p) {
        VecX a = q0, b = q0;
        a[p] += h;
        b[p] -= h;
        H(p, p) = (E(a) - 2 * e0 + E(b)) / (h * h);
        for (Index q = 0; q < p; ++q) {
            VecX pp = q0, pm = q0, mp = q0, mm = q0;
            pp[p] += h; pp[q] += h;
            pm[p] += h; pm[q] -= h;
            mp[p] -= h; mp[q] += h;
            mm[p] -= h; mm[q] -= h;
            H(p, q) = H(q, p) = (E(pp) - E(pm) - E(mp) + E(mm)) / (4 * h * h);
        }
    }
    return H;
}

void expectClose(const MatX& got, const MatX& want, double tol, const std::string& what) {
    ASSERT_EQ(got.rows(), want.rows()) << what;
    ASSERT_EQ(got.cols(), want.cols()) << what;
    const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
    const double err = (got - want).cwiseAbs().maxCoeff();
    EXPECT_LT(err, tol * scale) << what << ": max |difference| " << err << " (scale " << scale << ")";
}

// ---------------------------------------------------------------- evaluators

TEST(HessianFd, HarmonicContactEvaluator) {
    Rng rng(11);
    for (int trial = 0; trial < 20; ++trial) {
        const double R = rng.uniform(0.9, 1.5), k = rng.uniform(0.5, 2.0);
        const double dist = R * rng.uniform(0.7, 0.98), phi = rng.uniform(0, 2 * std::numbers::pi);
        const Vec<2> r(dist * std::cos(phi), dist * std::sin(phi));
        for (bool prestress : {true, false}) {
            PairDerivatives<2> d;
            ASSERT_TRUE(HarmonicContact{k}.evaluate<2>(r, R, prestress, d));
            const double l = r.norm();  // without pre-stress: a spring at this length
            const Energy E = [&](const VecX& x) {
                const double s = x.norm();
                return prestress ? 0.5 * k * (R - s) * (R - s) : 0.5 * k * (s - l) * (s - l);
            };
            // the gradient is always the real one (the stress needs it); the Hessian drops
            // the pre-stress term on request
            const Energy Ereal = [&](const VecX& x) { return 0.5 * k * (R - x.norm()) * (R - x.norm()); };
            expectClose(d.gradient, fdGradient(Ereal, r, 1e-6), 1e-8, "contact gradient");
            expectClose(d.hessian, fdHessian(E, r, 1e-4), 1e-6, "contact Hessian");
            if (prestress) {
                EXPECT_NEAR(d.energy, E(r), 1e-15);
            }
        }
        PairDerivatives<2> d;
        EXPECT_FALSE(HarmonicContact{k}.evaluate<2>(r * (1.01 * R / dist), R, true, d))
            << "no contact beyond R_i + R_j";
    }
}

TEST(HessianFd, SpringEvaluator) {
    Rng rng(12);
    for (int trial = 0; trial < 20; ++trial) {
        const double l0 = rng.uniform(0.5, 2.0), k = rng.uniform(0.5, 2.0);
        const double dist = l0 * rng.uniform(0.7, 1.3), phi = rng.uniform(0, 2 * std::numbers::pi);
        const Vec<2> r(dist * std::cos(phi), dist * std::sin(phi));
        for (bool prestress : {true, false}) {
            PairDerivatives<2> d;
            Spring{k, l0}.evaluate<2>(r, prestress, d);
            const double l = prestress ? l0 : r.norm();
            const Energy E = [&](const VecX& x) { return 0.5 * k * (x.norm() - l) * (x.norm() - l); };
            if (prestress) expectClose(d.gradient, fdGradient(E, r, 1e-6), 1e-8, "spring gradient");
            expectClose(d.hessian, fdHessian(E, r, 1e-4), 1e-6, "spring Hessian");
        }
    }
}

TEST(HessianFd, BendingEvaluator) {
    Rng rng(13);
    for (int trial = 0; trial < 30; ++trial) {
        const double kappa = rng.uniform(0.1, 2.0);
        const double la = rng.uniform(0.5, 1.5), lb = rng.uniform(0.5, 1.5);
        const double pa = rng.uniform(0, 2 * std::numbers::pi), pb = pa + rng.uniform(0.2, 2 * std::numbers::pi - 0.2);
        const Vec<2> a(la * std::cos(pa), la * std::sin(pa)), b(lb * std::cos(pb), lb * std::sin(pb));
        // rest angles on both sides of the actual one, including across the 0 / 2 pi cut
        const double theta = Bending::angle(a, b);
        const double theta0 = trial % 3 == 0 ? std::fmod(theta + 2 * std::numbers::pi - 0.4, 2 * std::numbers::pi)
                                             : theta + rng.uniform(-0.5, 0.5);
        VecX X(6);
        X << a, Vec<2>::Zero(), b;  // node positions (X_i, X_j, X_k), vertex j at the origin
        for (bool prestress : {true, false}) {
            const auto d = Bending{kappa, theta0}.evaluate(a, b, prestress);
            const double rest = prestress ? theta0 : theta;
            const Energy E = [&](const VecX& x) {
                const Vec<2> u = x.segment<2>(0) - x.segment<2>(2), v = x.segment<2>(4) - x.segment<2>(2);
                double dev = std::atan2(u.x() * v.y() - u.y() * v.x(), u.dot(v)) - rest;
                dev -= 2 * std::numbers::pi * std::nearbyint(dev / (2 * std::numbers::pi));
                return 0.5 * kappa * dev * dev;
            };
            if (prestress) {
                expectClose(d.gradient, fdGradient(E, X, 1e-6), 1e-8, "bending gradient");
                EXPECT_NEAR(d.energy, E(X), 1e-14);
            }
            expectClose(d.hessian, fdHessian(E, X, 1e-4), 1e-6, "bending Hessian");
        }
    }
}

// ---------------------------------------------------------------- assembled blocks

// q = (u [D N] flattened, e [m]) -> F and the displaced positions.
struct Deformation {
    Mat<2> F;
    Points<2> x;
};

Deformation deform(const Points<2>& x0, const VecX& q, const StrainColumns<2>& s) {
    const Index n = x0.cols();
    Deformation d;
    d.F = Mat<2>::Identity();
    for (Index a = 0; a < s.size(); ++a) d.F += q[2 * n + a] * s.generators[a];
    d.x = d.F * (x0 + Eigen::Map<const Points<2>>(q.data(), 2, n));
    return d;
}

// The FD result in the layout of the assembled blocks (every node active, no pinning).
struct FdBlocks {
    MatX Kpp, Kpe, Kee;
    VecX dUdu, dUde;
};

FdBlocks fdBlocks(const Energy& E, Index n, Index m) {
    const VecX q0 = VecX::Zero(2 * n + m);
    const VecX g = fdGradient(E, q0, 1e-6);
    const MatX H = fdHessian(E, q0, 1e-4);
    return {H.topLeftCorner(2 * n, 2 * n), H.topRightCorner(2 * n, m), H.bottomRightCorner(m, m), g.head(2 * n),
            g.tail(m)};
}

void compareBlocks(const HessianBlocks& B, const FdBlocks& fd, const std::string& what) {
    expectClose(B.dUdu, fd.dUdu, 1e-7, what + " dU/du");
    expectClose(B.dUde, fd.dUde, 1e-7, what + " dU/de");
    expectClose(MatX(B.fullKpp()), fd.Kpp, 1e-6, what + " K_pp");
    expectClose(B.Kpe, fd.Kpe, 1e-6, what + " K_pe");
    expectClose(B.Kee, fd.Kee, 1e-6, what + " K_ee");
}

struct TestAngle {
    Index i, j, k;
    Index bondA, bondB;   // the bonds j-i and j-k
    double signA, signB;  // +1 if the bond vector points away from j
    double kappa, theta0;
};

// A stressed network in a tilted cell: random springs (stretched and compressed, some
// across the boundary, one to the node's own image), angle springs off their rest angle.
struct StressedNetwork {
    Network<2> net;
    std::vector<TestAngle> angles;
};

StressedNetwork stressedNetwork() {
    StressedNetwork s;
    auto& net = s.net;
    Mat<2> h;
    h << 4.0, 1.3, 0.0, 3.6;
    net.cell = Cell<2>(h);
    const Index n = 7;
    Rng rng(21);
    net.positions.resize(2, n);
    for (Index i = 0; i < n; ++i) net.positions.col(i) = h * Vec<2>(rng.uniform(), rng.uniform());
    auto addBond = [&](Index i, Index j, int nx, int ny) {
        Bond<2> b;
        b.i = i;
        b.j = j;
        b.image = Eigen::Vector2i(nx, ny);
        b.explicitImage = true;
        b.stiffness = rng.uniform(0.5, 2.0);
        b.restLength = net.bondVector(b).norm() * rng.uniform(0.8, 1.2);
        net.bonds.push_back(b);
    };
    for (Index i = 0; i < n; ++i) {
        addBond(i, (i + 1) % n, 0, 0);
        addBond(i, (i + 3) % n, i % 2, -(i % 3 == 0));  // some across the boundary
    }
    addBond(2, 2, 1, 0);  // a node bonded to its own periodic image
    // angles at every node between its first two incident (non-self) bonds
    for (Index j = 0; j < n; ++j) {
        std::vector<std::pair<Index, double>> inc;
        for (Index b = 0; b < static_cast<Index>(net.bonds.size()); ++b) {
            const auto& bd = net.bonds[b];
            if (bd.i == bd.j) continue;
            if (bd.i == j) inc.push_back({b, 1.0});
            if (bd.j == j) inc.push_back({b, -1.0});
        }
        if (inc.size() < 2) continue;
        TestAngle an;
        an.j = j;
        an.bondA = inc[0].first;
        an.signA = inc[0].second;
        an.bondB = inc[1].first;
        an.signB = inc[1].second;
        an.i = an.signA > 0 ? net.bonds[an.bondA].j : net.bonds[an.bondA].i;
        an.k = an.signB > 0 ? net.bonds[an.bondB].j : net.bonds[an.bondB].i;
        an.kappa = rng.uniform(0.2, 1.0);
        const Vec<2> a = an.signA * net.bondVector(net.bonds[an.bondA]);
        const Vec<2> b = an.signB * net.bondVector(net.bonds[an.bondB]);
        an.theta0 = Bending::angle(a, b) + rng.uniform(-0.4, 0.4);
        s.angles.push_back(an);
        net.angles.push_back({an.i, an.j, an.k, an.kappa, an.theta0});
    }
    return s;
}

// Independent energy of the network at q = (u, e).
double networkEnergy(const StressedNetwork& s, const VecX& q, const StrainColumns<2>& strains, bool prestress) {
    const auto& net = s.net;
    const auto d = deform(net.positions, q, strains);
    const Mat<2> h = d.F * net.cell.matrix();
    auto bondVec = [&](const Bond<2>& b) -> Vec<2> {
        return d.x.col(b.j) + h * b.image.cast<double>() - d.x.col(b.i);
    };
    double U = 0.0;
    for (const auto& b : net.bonds) {
        const double l0 = prestress ? b.restLength : net.bondVector(b).norm();
        const double ext = bondVec(b).norm() - l0;
        U += 0.5 * b.stiffness * ext * ext;
    }
    for (const auto& an : s.angles) {
        auto angleAt = [&](auto&& vec) {
            const Vec<2> a = an.signA * vec(net.bonds[an.bondA]), b = an.signB * vec(net.bonds[an.bondB]);
            double th = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
            if (th < 0) th += 2 * std::numbers::pi;
            return th;
        };
        const double theta = angleAt(bondVec);
        const double rest = prestress ? an.theta0 : angleAt([&](const Bond<2>& b) { return net.bondVector(b); });
        double dev = theta - rest;
        dev -= 2 * std::numbers::pi * std::nearbyint(dev / (2 * std::numbers::pi));
        U += 0.5 * an.kappa * dev * dev;
    }
    return U;
}

AssembleOptions allDofs(bool prestress) {
    AssembleOptions o;
    o.prestress = prestress;
    o.removeRattlers = false;
    o.pin = false;
    return o;
}

TEST(HessianFd, NetworkBlocksTiltedCell) {
    const auto s = stressedNetwork();
    ASSERT_GT(s.angles.size(), 3u);
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();
    const auto terms = termsOf(s.net);
    const Index n = s.net.size(), m = strains.size();
    for (bool prestress : {true, false}) {
        const auto R = assemble<2>(terms, strains, allDofs(prestress));
        const Energy E = [&](const VecX& q) { return networkEnergy(s, q, strains, prestress); };
        compareBlocks(R.blocks, fdBlocks(E, n, m), prestress ? "network, pre-stress" : "network, no pre-stress");
        EXPECT_NEAR(R.blocks.energy, E(VecX::Zero(2 * n + m)), 1e-13);
        // the configuration's stress is reported either way: (1/V) dU/de of the stressed energy
        const Energy Es = [&](const VecX& q) { return networkEnergy(s, q, strains, true); };
        const VecX q0 = VecX::Zero(2 * n + m);
        const VecX g = fdGradient(Es, q0, 1e-6).tail(m) / s.net.cell.volume();
        EXPECT_NEAR(R.stress(0, 0), g[0], 1e-8);
        EXPECT_NEAR(R.stress(1, 1), g[1], 1e-8);
        EXPECT_NEAR(R.stress(0, 1), g[2], 1e-8);
        EXPECT_NEAR(R.stress(1, 0), g[2], 1e-8);
    }
}

TEST(HessianFd, PackingBlocksTiltedCell) {
    // Random (non-equilibrium) overlapping disks in a tilted cell: random sequential
    // addition with centres at least 0.75 apart (overlaps up to 0.65, but no near-
    // coincident pairs whose steep derivatives would spoil the finite differences), from
    // the first seed whose pairs all stay clear of the contact threshold by 1e-3 (the
    // finite differences move separations by at most ~5e-4), so that no contact opens
    // or closes.
    Packing<2> p;
    Mat<2> h;
    h << 7.0, 1.6, 0.0, 6.8;
    p.cell = Cell<2>(h);
    const Index n = 26;
    p.radii.resize(n);
    p.positions.resize(2, n);
    for (std::uint64_t seed = 31;; ++seed) {
        ASSERT_LT(seed, 200u) << "no clean configuration found";
        Rng rng(seed);
        for (Index i = 0; i < n; ++i) {
            p.radii[i] = i % 2 ? 0.7 : 0.5;
            for (int attempt = 0;; ++attempt) {
                ASSERT_LT(attempt, 10000);
                p.positions.col(i) = h * Vec<2>(rng.uniform(), rng.uniform());
                bool clear = true;
                for (Index j = 0; j < i && clear; ++j)
                    clear = p.cell.minimumImage(p.positions.col(j) - p.positions.col(i)).norm() >= 0.75;
                if (clear) break;
            }
        }
        double minGap = 1.0;
        for (Index i = 0; i < n; ++i)
            for (Index j = i + 1; j < n; ++j)
                minGap = std::min(minGap, std::abs(p.cell.minimumImage(p.positions.col(j) - p.positions.col(i)).norm() -
                                                   p.radii[i] - p.radii[j]));
        if (minGap > 1e-3) break;
    }
    PackingModel<2> model;
    const auto contacts = model.contacts(p);
    ASSERT_GT(contacts.size(), 10u);
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();
    const auto terms = termsOf(p);
    const Index m = strains.size();
    for (bool prestress : {true, false}) {
        const auto R = assemble<2>(terms, strains, allDofs(prestress));
        Energy E;
        if (prestress) {
            // (k/2) delta^2 over every overlapping pair of the deformed configuration,
            // minimum image in the deformed cell (all pairs, independent of the contact list)
            E = [&](const VecX& q) {
                const auto d = deform(p.positions, q, strains);
                const Cell<2> cell(d.F * h);
                double U = 0.0;
                for (Index i = 0; i < n; ++i)
                    for (Index j = i + 1; j < n; ++j) {
                        const double delta =
                            p.radii[i] + p.radii[j] - cell.minimumImage(d.x.col(j) - d.x.col(i)).norm();
                        if (delta > 0) U += 0.5 * delta * delta;
                    }
                return U;
            };
            // and the production force loop agrees on the energy
            PackingModel<2> mdl;
            EXPECT_NEAR(mdl.compute(p, nullptr).energy, E(VecX::Zero(2 * n + m)), 1e-13);
        } else {
            // each contact a spring at its current length
            E = [&](const VecX& q) {
                const auto d = deform(p.positions, q, strains);
                const Eigen::Map<const Points<2>> u(q.data(), 2, n);
                double U = 0.0;
                for (const auto& c : contacts) {
                    const double ext = (d.F * (c.r + u.col(c.j) - u.col(c.i))).norm() - c.r.norm();
                    U += 0.5 * c.stiffness * ext * ext;
                }
                return U;
            };
        }
        compareBlocks(R.blocks, fdBlocks(E, n, m), prestress ? "packing, pre-stress" : "packing, no pre-stress");
    }
}

TEST(HessianFd, PinningAndRattlersOnlyDropDofs) {
    const auto s = stressedNetwork();
    const auto strains = StrainColumns<2>::voigt();
    const auto terms = termsOf(s.net);
    const auto full = assemble<2>(terms, strains, allDofs(true));
    AssembleOptions pinned = allDofs(true);
    pinned.pin = true;
    const auto red = assemble<2>(terms, strains, pinned);
    ASSERT_EQ(red.pinned, 0);
    const MatX F = MatX(full.blocks.fullKpp()), Rk = MatX(red.blocks.fullKpp());
    const Index n = F.rows();
    expectClose(Rk, F.bottomRightCorner(n - 2, n - 2), 1e-15, "pinned K_pp");
    expectClose(red.blocks.Kpe, full.blocks.Kpe.bottomRows(n - 2), 1e-15, "pinned K_pe");
    expectClose(red.blocks.Kee, full.blocks.Kee, 1e-15, "pinned K_ee");
}

TEST(HessianFd, DirectAndTripletAssemblyAgree) {
    const auto s = stressedNetwork();
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();
    const auto terms = termsOf(s.net);
    const auto direct = assemble<2>(terms, strains, allDofs(true));
    // the triplet path, fed the same terms
    HessianAssembler<2> asmb(direct.map, strains, terms.cell.volume());
    PairDerivatives<2> d;
    for (const auto& c : terms.pairs) {
        Spring{c.stiffness, c.restLength}.evaluate<2>(c.r, true, d);
        asmb.addPair(c.i, c.j, c.r, d.gradient, d.hessian, d.energy);
    }
    for (const auto& an : terms.angles) {
        const auto bd = Bending{an.kappa, an.theta0}.evaluate(an.a, an.b, true);
        Eigen::Matrix<double, 2, 3> X;
        X << an.a, Vec<2>::Zero(), an.b;
        asmb.add<3>({an.i, an.j, an.k}, X, bd.gradient, bd.hessian, bd.energy);
    }
    const auto trip = asmb.finish();
    expectClose(MatX(direct.blocks.fullKpp()), MatX(trip.fullKpp()), 1e-14, "direct vs triplets");
    expectClose(direct.blocks.Kpe, trip.Kpe, 1e-14, "K_pe");
}

// addPair writes out the two-node term; it must give the generic add<2>'s blocks, in the
// direct and the triplet path, with one end pinned (node 0) and for the bond to a node's
// own periodic image (whose K_pp part cancels).
TEST(HessianFd, PairTermEqualsTheGenericTwoNodeTerm) {
    const auto s = stressedNetwork();
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();
    const auto terms = termsOf(s.net);
    AssembleOptions opt = allDofs(true);
    opt.pin = true;
    const auto ref = assemble<2>(terms, strains, opt);
    ASSERT_EQ(ref.pinned, 0);
    bool selfImage = false, pinnedEnd = false;
    for (const auto& c : terms.pairs) {
        selfImage |= c.i == c.j;
        pinnedEnd |= c.i == 0 || c.j == 0;
    }
    ASSERT_TRUE(selfImage && pinnedEnd) << "the network should exercise both special cases";
    const auto couplings = NodeCouplings::build(ref.map, [&](auto&& emit) {
        for (const auto& c : terms.pairs) emit(c.i, c.j);
    });
    const double V = terms.cell.volume();
    for (bool direct : {true, false}) {
        auto run = [&](bool generic) {
            HessianAssembler<2> asmb = direct ? HessianAssembler<2>(ref.map, strains, V, couplings)
                                              : HessianAssembler<2>(ref.map, strains, V);
            PairDerivatives<2> d;
            for (const auto& c : terms.pairs) {
                Spring{c.stiffness, c.restLength}.evaluate<2>(c.r, true, d);
                if (!generic) {
                    asmb.addPair(c.i, c.j, c.r, d.gradient, d.hessian, d.energy);
                    continue;
                }
                Eigen::Matrix<double, 2, 2> X;
                X << Vec<2>::Zero(), c.r;
                Eigen::Matrix<double, 4, 1> g;
                g << -d.gradient, d.gradient;
                Eigen::Matrix<double, 4, 4> H;
                H << d.hessian, -d.hessian, -d.hessian, d.hessian;
                asmb.add<2>({c.i, c.j}, X, g, H, d.energy);
            }
            return asmb.finish();
        };
        const auto pair = run(false), gen = run(true);
        const std::string path = direct ? "direct" : "triplets";
        expectClose(MatX(pair.fullKpp()), MatX(gen.fullKpp()), 1e-14, path + " K_pp");
        expectClose(pair.Kpe, gen.Kpe, 1e-14, path + " K_pe");
        expectClose(pair.Kee, gen.Kee, 1e-14, path + " K_ee");
        expectClose(pair.dUde, gen.dUde, 1e-14, path + " dU/de");
        expectClose(pair.dUdu, gen.dUdu, 1e-14, path + " dU/du");
        EXPECT_NEAR(pair.energy, gen.energy, 1e-14 * std::abs(gen.energy)) << path;
    }
}

}  // namespace
