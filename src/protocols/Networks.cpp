// Network construction (PD, RC cutting, lattices, bending angles): see
// include/marginal/protocols/Networks.hpp.
#include "marginal/protocols/Networks.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

#include "marginal/core/Rng.hpp"
#include "marginal/interactions/Bending.hpp"
#include "marginal/systems/Contacts.hpp"
#include "marginal/systems/PackingModel.hpp"

namespace marginal {

namespace {
// Integer image offset n with x_j + h n - x_i == r (r the true separation).
template <int D>
Eigen::Matrix<int, D, 1> imageOffset(const Cell<D>& cell, const Vec<D>& xi, const Vec<D>& xj, const Vec<D>& r) {
    const Vec<D> s = cell.inverse() * (r - (xj - xi));
    Eigen::Matrix<int, D, 1> n;
    for (int a = 0; a < D; ++a) n[a] = static_cast<int>(std::lround(s[a]));
    return n;
}
}  // namespace

template <int D>
Network<D> pdNetwork(const Packing<D>& packing, double stiffness, std::vector<Index>* particleOfNode) {
    MARGINAL_CHECK(stiffness > 0.0 && std::isfinite(stiffness), "bond stiffness must be positive (got {})", stiffness);
    PackingModel<D> model;
    const auto contacts = model.contacts(packing);
    const auto rattler = findRattlers<D>(packing.size(), contacts);
    std::vector<Index> node(packing.size(), -1);
    std::vector<Index> particle;
    for (Index i = 0; i < packing.size(); ++i)
        if (!rattler[i]) {
            node[i] = static_cast<Index>(particle.size());
            particle.push_back(i);
        }
    Network<D> net;
    net.cell = packing.cell;
    net.positions.resize(D, static_cast<Index>(particle.size()));
    for (Index q = 0; q < static_cast<Index>(particle.size()); ++q)
        net.positions.col(q) = packing.positions.col(particle[q]);
    for (const auto& c : contacts) {
        if (rattler[c.i] || rattler[c.j]) continue;
        Bond<D> b;
        b.i = node[c.i];
        b.j = node[c.j];
        b.image = imageOffset<D>(net.cell, net.positions.col(b.i), net.positions.col(b.j), c.r);
        b.explicitImage = true;
        b.stiffness = stiffness;
        b.restLength = net.bondVector(b).norm();  // exactly at rest as stored
        net.bonds.push_back(b);
    }
    if (particleOfNode) *particleOfNode = particle;
    return net;
}

template <int D>
std::vector<Index> bondCounts(const Network<D>& net) {
    std::vector<Index> z(net.size(), 0);
    for (const auto& b : net.bonds) {
        ++z[b.i];
        ++z[b.j];
    }
    return z;
}

template <int D>
CutReport cutNetwork(Network<D>& net, const CutOptions& opt) {
    const Index n = net.size();
    const Index nb = static_cast<Index>(net.bonds.size());
    MARGINAL_CHECK(n > 0, "cannot cut a network without nodes");
    MARGINAL_CHECK(opt.targetZ >= 0.0 && std::isfinite(opt.targetZ), "--z must be >= 0 (got {})", opt.targetZ);
    CutReport rep;
    rep.zInitial = 2.0 * nb / n;
    // keep the largest bond count with 2 N_b / N <= target
    const Index keep = std::min<Index>(nb, static_cast<Index>(std::floor(opt.targetZ * n / 2.0 + 1e-9)));
    std::vector<Index> z = bondCounts(net);
    for (const auto& b : net.bonds)
        MARGINAL_CHECK(b.i != b.j, "cannot cut a network with a bond from node {} to itself", b.i);
    const Index minBonds = D + 1;
    // incidence lists (bond indices per node)
    std::vector<Index> start(n + 1, 0), inc(2 * nb);
    for (const auto& b : net.bonds) {
        ++start[b.i + 1];
        ++start[b.j + 1];
    }
    for (Index i = 0; i < n; ++i) start[i + 1] += start[i];
    {
        std::vector<Index> fill(start.begin(), start.end() - 1);
        for (Index e = 0; e < nb; ++e) {
            inc[fill[net.bonds[e].i]++] = e;
            inc[fill[net.bonds[e].j]++] = e;
        }
    }
    // bucket queue of the eligible bonds by score z_i + z_j
    const Index maxScore = 2 * (z.empty() ? 0 : *std::max_element(z.begin(), z.end()));
    std::vector<std::vector<Index>> bucket(maxScore + 1);
    std::vector<Index> score(nb, -1), slot(nb, -1);
    std::vector<bool> alive(nb, true);
    auto eligible = [&](Index e) {
        const auto& b = net.bonds[e];
        return opt.allowLow ? (z[b.i] > 0 && z[b.j] > 0) : (z[b.i] > minBonds && z[b.j] > minBonds);
    };
    auto insert = [&](Index e) {
        const Index s = z[net.bonds[e].i] + z[net.bonds[e].j];
        score[e] = s;
        slot[e] = static_cast<Index>(bucket[s].size());
        bucket[s].push_back(e);
    };
    auto erase = [&](Index e) {
        if (score[e] < 0) return;
        auto& bk = bucket[score[e]];
        const Index last = bk.back();
        bk[slot[e]] = last;
        slot[last] = slot[e];
        bk.pop_back();
        score[e] = slot[e] = -1;
    };
    for (Index e = 0; e < nb; ++e)
        if (eligible(e)) insert(e);
    Rng rng(opt.seed, kCutStream);
    Index aliveCount = nb;
    Index top = maxScore;
    while (aliveCount > keep) {
        while (top >= 0 && bucket[top].empty()) --top;
        MARGINAL_CHECK(top >= 0,
                       "cannot cut to z = {}: every remaining bond ends on a node with only {} bonds (stopped at "
                       "z = {:.6f}); use --allow-low to allow nodes with fewer than {} bonds",
                       opt.targetZ, minBonds, 2.0 * aliveCount / n, minBonds);
        const auto& bk = bucket[top];
        const Index e = bk[static_cast<Index>(rng.below(static_cast<std::uint64_t>(bk.size())))];
        erase(e);
        alive[e] = false;
        --aliveCount;
        ++rep.removed;
        rep.removedBonds.push_back(e);
        const Index ends[2] = {net.bonds[e].i, net.bonds[e].j};
        --z[ends[0]];
        --z[ends[1]];
        // the scores (and eligibility) of the bonds at both ends changed
        for (Index end : ends)
            for (Index q = start[end]; q < start[end + 1]; ++q) {
                const Index f = inc[q];
                if (!alive[f]) continue;
                erase(f);
                if (eligible(f)) insert(f);
            }
    }
    std::vector<Bond<D>> kept;
    kept.reserve(aliveCount);
    for (Index e = 0; e < nb; ++e)
        if (alive[e]) kept.push_back(net.bonds[e]);
    net.bonds = std::move(kept);
    // angles whose bonds were cut no longer exist
    if (!net.angles.empty()) {
        std::set<std::pair<Index, Index>> bonded;
        for (const auto& bd : net.bonds) bonded.emplace(std::min(bd.i, bd.j), std::max(bd.i, bd.j));
        auto joined = [&](Index a, Index b) { return bonded.count({std::min(a, b), std::max(a, b)}) > 0; };
        std::vector<Angle> angles;
        for (const auto& an : net.angles)
            if (joined(an.i, an.j) && joined(an.j, an.k)) angles.push_back(an);
        net.angles = std::move(angles);
    }
    rep.zFinal = 2.0 * static_cast<double>(net.bonds.size()) / n;
    for (Index i = 0; i < n; ++i) rep.nodesBelow += z[i] < minBonds;
    return rep;
}

Network<2> triangularLattice(Index nx, Index ny, double a, double k) {
    MARGINAL_CHECK(nx >= 3 && ny >= 4 && ny % 2 == 0, "triangular lattice needs nx >= 3 and even ny >= 4 (got {} x {})",
                   nx, ny);
    const double h = a * std::sqrt(3.0) / 2.0;
    Network<2> net;
    Mat<2> cell;
    cell << nx * a, 0.0, 0.0, ny * h;
    net.cell = Cell<2>(cell);
    net.positions.resize(2, nx * ny);
    auto id = [&](Index i, Index j) { return ((i % nx + nx) % nx) * ny + ((j % ny + ny) % ny); };
    for (Index i = 0; i < nx; ++i)
        for (Index j = 0; j < ny; ++j) net.positions.col(id(i, j)) = Vec<2>(a * (i + 0.5 * (j % 2)), h * j);
    for (Index i = 0; i < nx; ++i)
        for (Index j = 0; j < ny; ++j) {
            // right neighbour, and the two neighbours in the row above
            const Index up0 = (j % 2 == 0) ? i - 1 : i, up1 = up0 + 1;
            for (Index other : {id(i + 1, j), id(up0, j + 1), id(up1, j + 1)}) {
                Bond<2> b;
                b.i = id(i, j);
                b.j = other;
                b.restLength = a;
                b.stiffness = k;
                net.bonds.push_back(b);
            }
        }
    net.resolveImages();
    return net;
}

Network<2> squareLattice(Index nx, Index ny, double a, double k) {
    MARGINAL_CHECK(nx >= 3 && ny >= 3, "square lattice needs at least 3 x 3 nodes (got {} x {})", nx, ny);
    Network<2> net;
    net.cell = Cell<2>(Mat<2>(Eigen::Vector2d(nx * a, ny * a).asDiagonal()));
    net.positions.resize(2, nx * ny);
    auto id = [&](Index i, Index j) { return (i % nx) * ny + (j % ny); };
    for (Index i = 0; i < nx; ++i)
        for (Index j = 0; j < ny; ++j) net.positions.col(id(i, j)) = Vec<2>(a * i, a * j);
    for (Index i = 0; i < nx; ++i)
        for (Index j = 0; j < ny; ++j)
            for (Index other : {id(i + 1, j), id(i, j + 1)}) {
                Bond<2> b;
                b.i = id(i, j);
                b.j = other;
                b.restLength = a;
                b.stiffness = k;
                net.bonds.push_back(b);
            }
    net.resolveImages();
    return net;
}

Index addBendingAngles(Network<2>& net, double kappa) {
    MARGINAL_CHECK(kappa >= 0.0 && std::isfinite(kappa), "bending stiffness must be >= 0 (got {})", kappa);
    struct Arm {
        double phi;
        Index other;
        Vec<2> v;
    };
    std::vector<std::vector<Arm>> arms(net.size());
    for (const auto& b : net.bonds) {
        if (b.i == b.j) continue;
        const Vec<2> r = net.bondVector(b);
        arms[b.i].push_back({std::atan2(r.y(), r.x()), b.j, r});
        arms[b.j].push_back({std::atan2(-r.y(), -r.x()), b.i, -r});
    }
    Index added = 0;
    for (Index j = 0; j < net.size(); ++j) {
        auto& a = arms[j];
        if (a.size() < 2) continue;
        std::stable_sort(a.begin(), a.end(), [](const Arm& x, const Arm& y) { return x.phi < y.phi; });
        const std::size_t m = a.size() == 2 ? 1 : a.size();
        for (std::size_t q = 0; q < m; ++q) {
            const Arm& from = a[q];
            const Arm& to = a[(q + 1) % a.size()];
            Angle an;
            an.i = from.other;
            an.j = j;
            an.k = to.other;
            an.kappa = kappa;
            an.theta0 = Bending::angle(from.v, to.v);
            net.angles.push_back(an);
            ++added;
        }
    }
    return added;
}

template Network<2> pdNetwork<2>(const Packing<2>&, double, std::vector<Index>*);
template Network<3> pdNetwork<3>(const Packing<3>&, double, std::vector<Index>*);
template CutReport cutNetwork<2>(Network<2>&, const CutOptions&);
template CutReport cutNetwork<3>(Network<3>&, const CutOptions&);
template std::vector<Index> bondCounts<2>(const Network<2>&);
template std::vector<Index> bondCounts<3>(const Network<3>&);

}  // namespace marginal
