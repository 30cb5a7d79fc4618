// Two-way split Schur complement: see include/marginal/linear/SplitSchur.hpp.
#include "marginal/linear/SplitSchur.hpp"

#include "marginal/linear/GeometricDissection.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <tuple>

#include <Eigen/Cholesky>
#include <omp.h>

extern "C" {
// OpenBLAS (linked by name, CMakeLists.txt): its own thread count, set to 1 while the two
// halves run so that each BLAS call stays on its caller's core.
int openblas_get_num_threads(void);
void openblas_set_num_threads(int);
}

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// One half: its nodes and S, in global order (which keeps the upper triangle upper).
struct Half {
    std::vector<int> nodes;  // global node indices, ascending
    Index own = 0;           // nodes of the half itself (not in S)
    MatX T;                  // L_T L_T^T = c I - K_Sh K_hh^-1 K_hS [ms, ms], S-local order
    MatX yy;                 // y_h^T y_h = F_h^T K_hh^-1 F_h [m, m]
    MatX g;                  // -K_Sh K_hh^-1 F_h [ms, m], S-local order
    double flops = 0.0, nnzL = 0.0, analyze = 0.0, factor = 0.0;
    double dmin = 0.0, dmax = 0.0;
    bool ok = false;
    bool notPositiveDefinite = false;  // its factorization failed (then A is not positive definite)
    std::string error;                 // any other failure
};

}  // namespace

SplitSchurResult splitQuadraticForm(const SparseMat& upper, const MatX& Bfull, int blockSize,
                                    const NodeCoordinates& coords) {
    SplitSchurResult res;
    const int b = blockSize;
    const Index n = upper.rows();
    MARGINAL_CHECK(b >= 1 && n % b == 0, "split Schur complement: {} rows are not whole blocks of {}", n, b);
    MARGINAL_CHECK(Bfull.rows() == n, "split Schur complement: right-hand side has {} rows, expected {}", Bfull.rows(),
                   n);
    const Index nb = n / b;
    MARGINAL_CHECK(coords.fractional.cols() == nb && coords.widths.size() == coords.fractional.rows(),
                   "split Schur complement: {} node coordinates for {} nodes", coords.fractional.cols(), nb);
    const Index m = Bfull.cols();
    if (nb < 8) {
        res.note = "too few nodes to split";
        return res;
    }
    // the cut: along the lattice direction of the larger width, at s = 0 and s = 1/2; the
    // separator is a minimum vertex cover of the edges between the two sides (other cut
    // offsets s0, s0 + 1/2 gave covers within 5 % of this one at N = 65536)
    int axis = 0;
    for (int a = 1; a < coords.widths.size(); ++a)
        if (coords.widths[a] > coords.widths[axis]) axis = a;
    std::vector<char> side(nb), inS(nb, 0);
    for (Index k = 0; k < nb; ++k) side[k] = coords.fractional(axis, k) < 0.5 ? 0 : 1;
    {
        std::vector<int> gp, gi;
        blockPattern(upper, b, gp, gi);
        std::vector<std::pair<int, int>> crossing;  // (side-0 node, side-1 node)
        for (Index v = 0; v < nb; ++v)
            for (int q = gp[v]; q < gp[v + 1]; ++q) {
                const int u = gi[q], w = static_cast<int>(v);
                if (side[u] != side[v]) crossing.emplace_back(side[u] == 0 ? u : w, side[u] == 0 ? w : u);
            }
        std::sort(crossing.begin(), crossing.end());
        std::vector<int> scratch(nb, -1);
        for (int u : minimumVertexCover(crossing, scratch)) inS[u] = 1;
    }
    const int* op = upper.outerIndexPtr();
    const int* ip = upper.innerIndexPtr();
    const double* vp = upper.valuePtr();
    std::vector<int> sNodes, sLocal(nb, -1);
    for (Index k = 0; k < nb; ++k)
        if (inS[k]) {
            sLocal[k] = static_cast<int>(sNodes.size());
            sNodes.push_back(static_cast<int>(k));
        }
    const Index ns = static_cast<Index>(sNodes.size()), ms = b * ns;
    Half H[2];
    for (Index k = 0; k < nb; ++k)
        if (!inS[k]) H[static_cast<int>(side[k])].nodes.push_back(static_cast<int>(k));
    for (auto& h : H) {
        h.own = static_cast<Index>(h.nodes.size());
        h.nodes.insert(h.nodes.end(), sNodes.begin(), sNodes.end());
        std::sort(h.nodes.begin(), h.nodes.end());
    }
    res.separatorNodes = ns;
    if (4 * std::min(H[0].own, H[1].own) < nb || 10 * ns > nb || ns == 0) {
        res.note = fmt::format("no balanced split (halves {} and {} nodes, separator {})", H[0].own, H[1].own, ns);
        return res;
    }
    if (ms > kMaxSeparatorDofs) {
        res.note = fmt::format("separator too large for its dense blocks ({} DOFs > {})", ms, kMaxSeparatorDofs);
        return res;
    }
    // K_SS (dense, S-local DOF order) and its Gershgorin bound: the halves' shift c
    MatX Kss = MatX::Zero(ms, ms);
    for (Index t = 0; t < ns; ++t)
        for (int a = 0; a < b; ++a) {
            const Index col = b * sNodes[t] + a, jc = b * t + a;
            for (int q = op[col]; q < op[col + 1]; ++q) {
                const Index r = ip[q];
                if (!inS[r / b]) continue;
                const Index ir = b * sLocal[r / b] + r % b;
                Kss(ir, jc) = vp[q];
                Kss(jc, ir) = vp[q];
            }
        }
    const double gersh = Kss.cwiseAbs().rowwise().sum().maxCoeff();
    const double shift = gersh > 0.0 ? 1.1 * gersh : 1.0;

    auto runHalf = [&](Half& h) {
        const double a0 = now();
        const Index nn = static_cast<Index>(h.nodes.size()), nd = b * nn, own = b * h.own;
        std::vector<int> local(nb, -1);
        for (Index t = 0; t < nn; ++t) local[h.nodes[t]] = static_cast<int>(t);
        // M_h: K restricted to the half's nodes and S, the S-S block replaced by c I
        std::vector<int> mp(nd + 1, 0), mi;
        std::vector<double> mx;
        mi.reserve(static_cast<std::size_t>(upper.nonZeros() / 2 + nd));
        mx.reserve(mi.capacity());
        for (Index lc = 0; lc < nd; ++lc) {
            const Index g = b * h.nodes[lc / b] + lc % b;
            const bool colS = inS[g / b];
            for (int q = op[g]; q < op[g + 1]; ++q) {
                const Index r = ip[q], lr = local[r / b];
                if (lr < 0) continue;
                if (colS && inS[r / b]) {
                    if (r == g) {
                        mi.push_back(static_cast<int>(b * lr + r % b));
                        mx.push_back(shift);
                    }
                    continue;
                }
                mi.push_back(static_cast<int>(b * lr + r % b));
                mx.push_back(vp[q]);
            }
            mp[lc + 1] = static_cast<int>(mi.size());
        }
        const SparseMat M = Eigen::Map<const SparseMat>(nd, nd, static_cast<Index>(mi.size()), mp.data(), mi.data(),
                                                        mx.data());
        // ordering: the half's own nodes by the geometric nested dissection (its sets
        // ordered by CAMD), S last
        std::vector<int> gp, gi;
        blockPattern(M, b, gp, gi);
        std::vector<int> ownIndex(nn, -1), ownNodes;
        for (Index t = 0; t < nn; ++t)
            if (!inS[h.nodes[t]]) {
                ownIndex[t] = static_cast<int>(ownNodes.size());
                ownNodes.push_back(static_cast<int>(t));
            }
        std::vector<int> as, adj;
        patternAdjacency(gp, gi, ownIndex, as, adj);
        MatX sOwn(coords.fractional.rows(), static_cast<Index>(ownNodes.size()));
        for (std::size_t k = 0; k < ownNodes.size(); ++k)
            sOwn.col(static_cast<Index>(k)) = coords.fractional.col(h.nodes[ownNodes[k]]);
        const std::vector<int> ownSets = geometricDissection(as, adj, sOwn, coords.widths);
        const int lastSet = ownSets.empty() ? 0 : *std::max_element(ownSets.begin(), ownSets.end()) + 1;
        std::vector<int> constraint(nn, lastSet);
        for (std::size_t k = 0; k < ownNodes.size(); ++k) constraint[ownNodes[k]] = ownSets[k];
        const std::vector<int> order = constrainedNodeOrder(gp, gi, constraint);
        std::vector<int> perm(nd);
        for (Index k = 0; k < nn; ++k)
            for (int a = 0; a < b; ++a) perm[b * k + a] = b * order[k] + a;
        SparseCholesky chol;
        chol.analyze(M, perm, /*postorder=*/false);
        h.analyze = now() - a0;
        h.flops = chol.stats().flops;
        h.nnzL = chol.stats().nnzL;
        const double f0 = now();
        if (!chol.factorize(M)) {
            h.factor = now() - f0;
            h.notPositiveDefinite = true;
            return;
        }
        h.factor = now() - f0;
        const std::vector<int> P = chol.permutation();
        // the last ms permuted columns are S's DOFs (the order above, kept as given)
        std::vector<int> sRow(ms);
        for (Index k = 0; k < ms; ++k) {
            const Index g = b * h.nodes[P[own + k] / b] + P[own + k] % b;
            MARGINAL_CHECK(inS[g / b], "split Schur complement: the separator is not last in a half's factor");
            sRow[k] = static_cast<int>(b * sLocal[g / b] + g % b);
        }
        const MatX LT = chol.trailingFactor(ms);
        MatX LTs(ms, ms);  // rows in S-local order, columns in the factor's order
        for (Index k = 0; k < ms; ++k) LTs.row(sRow[k]) = LT.row(k);
        h.T = MatX::Zero(ms, ms);
        h.T.selfadjointView<Eigen::Lower>().rankUpdate(LTs);
        h.T.triangularView<Eigen::StrictlyUpper>() = h.T.transpose();
        // forward solve of [F_h; 0]
        MatX Bh = MatX::Zero(nd, m);
        for (Index t = 0; t < nn; ++t)
            if (!inS[h.nodes[t]])
                for (int a = 0; a < b; ++a) Bh.row(b * t + a) = Bfull.row(b * h.nodes[t] + a);
        const MatX y = chol.solveForward(Bh);
        const auto yh = y.topRows(own);
        h.yy = yh.transpose() * yh;
        h.g = LTs * y.bottomRows(ms);
        std::tie(h.dmin, h.dmax) = chol.diagonalRange(0, own);
        h.ok = true;
    };

    const bool two = omp_get_max_threads() >= 2 && !omp_in_parallel();
    const int blasThreads = openblas_get_num_threads();
    const int levels = omp_get_max_active_levels();
    if (two) {
        openblas_set_num_threads(1);
        omp_set_max_active_levels(1);  // CHOLMOD's own regions inside a half: inactive
    }
#pragma omp parallel for num_threads(2) schedule(static, 1) if (two)
    for (int k = 0; k < 2; ++k) {
        try {
            runHalf(H[k]);
        } catch (const std::exception& e) {
            H[k].error = e.what();
        }
    }
    if (two) {
        openblas_set_num_threads(blasThreads);
        omp_set_max_active_levels(levels);
    }
    for (const auto& h : H)
        if (!h.error.empty()) throw Error(h.error);
    // wall times: the slower half when they ran at once, else both
    res.stats.analyzeSeconds = two ? std::max(H[0].analyze, H[1].analyze) : H[0].analyze + H[1].analyze;
    res.stats.factorSeconds = two ? std::max(H[0].factor, H[1].factor) : H[0].factor + H[1].factor;
    res.stats.flops = H[0].flops + H[1].flops;
    res.stats.nnzL = H[0].nnzL + H[1].nnzL;
    if (!H[0].ok || !H[1].ok) {
        res.note = "split: a half is not positive definite (K_pp is not)";
        return res;
    }
    // Sigma = K_SS - (c I - T_A) - (c I - T_B), G = F_S + g_A + g_B
    const double s0 = now();
    MatX sigma = Kss + H[0].T + H[1].T;
    sigma.diagonal().array() -= 2.0 * shift;
    Eigen::LLT<MatX> llt(sigma);
    res.stats.factorSeconds += now() - s0;
    const double sd = static_cast<double>(ms);
    res.stats.flops += sd * sd * sd / 3.0;
    res.stats.nnzL += sd * (sd + 1.0) / 2.0;
    if (llt.info() != Eigen::Success) {
        res.note = "split: the separator's Schur complement is not positive definite (K_pp is not)";
        return res;
    }
    MatX G(ms, m);
    for (Index t = 0; t < ns; ++t)
        for (int a = 0; a < b; ++a) G.row(b * t + a) = Bfull.row(b * sNodes[t] + a);
    G += H[0].g + H[1].g;
    const MatX Z = llt.matrixL().solve(G);
    res.quadratic = H[0].yy + H[1].yy + Z.transpose() * Z;
    res.quadratic = (0.5 * (res.quadratic + res.quadratic.transpose())).eval();
    const VecX ld = llt.matrixLLT().diagonal().cwiseAbs();
    const double dmin = std::min({H[0].dmin, H[1].dmin, ld.minCoeff()});
    const double dmax = std::max({H[0].dmax, H[1].dmax, ld.maxCoeff()});
    res.rcond = dmax > 0.0 ? (dmin / dmax) * (dmin / dmax) : 0.0;
    res.done = true;
    res.stats.ordering = "split: geometric";
    res.stats.blockSize = b;
    res.stats.method = fmt::format("two-way split ({} + {} nodes, separator {}), supernodal LL^T", H[0].own, H[1].own,
                                   ns);
    res.note = fmt::format("split: separator {} nodes, halves {} and {}", ns, H[0].own, H[1].own);
    return res;
}

}  // namespace marginal
