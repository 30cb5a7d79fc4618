// One assembly path for every Hessian (SPEC 4; thesis 2.19, 2.26-2.29).
//
// An interaction term couples m nodes p_0..p_{m-1}. It is given by
//   X [D, m]  the node positions in the term's own unwrapped frame (periodic images
//             resolved, so X_l - X_k are the true separation vectors),
//   g [D m]   dU/dX, and H [D m, D m] d2U/dX2 (translation invariant).
// The affine strain maps X_k -> F (X_k + u_k), F = 1 + sum_a e_a M_a, with u the
// displacements of the nodes in the reference frame. At u = 0, e = 0:
//   K_pp[k, l]  = H_kl                                         (the connectivity map A)
//   K_pe[k, a]  = sum_l H_kl M_a X_l + M_a^T g_k                (mixed block)
//   K_ee[a, b]  = sum_kl (M_a X_k)^T H_kl (M_b X_l)             (no g term: F is linear in e)
//   dU/de_a     = sum_k g_k . M_a X_k                           (= V sigma_a)
//   dU/du_k     = g_k                                           (= minus the force)
// which is K = A^T K^Delta A written term by term (docs/theory-elasticity.md derives it).
// Three-body bending angles (m = 3) go through add(); pairs (m = 2), springs and contacts
// alike, through addPair(), the same formulas written out for X = (0, r).
//
// Rattlers and pinned nodes are excluded through the DOF map: node i owns DOFs
// dof[i] .. dof[i] + D - 1, or none when dof[i] < 0.
//
// K_pp is stored as its upper triangle (column-major sparse), ready for CHOLMOD. Two
// ways to build it:
//  - with a NodeCouplings pattern (every pair of nodes that some term couples), the
//    compressed upper triangle is allocated once and the off-diagonal blocks are written
//    into it directly: no triplets, about 12 bytes per stored entry (the route assemble()
//    takes);
//  - without one, the terms collect triplets and finish() compresses them (any caller
//    that does not know its pattern in advance).
// Either way each node's own parts (its diagonal K_pp block, dU/du, its K_pe rows) are
// summed in one record per node (nodeSums) and written by finish(): the assembly of a
// randomly numbered packing is bound by cache and TLB misses, and a term then touches one
// record per node instead of D + 2 distant places.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include <Eigen/Sparse>

#include "marginal/core/HugePages.hpp"
#include "marginal/linear/StrainColumns.hpp"

namespace marginal {

using SparseMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// The blocks of the extended Hessian, named as the physics does (GooseFEM-style).
struct HessianBlocks {
    SparseMat Kpp;  ///< [n, n] upper triangle of the particle block (n = D * active nodes)
    MatX Kpe;       ///< [n, m] mixed particle-strain block
    MatX Kee;       ///< [m, m] strain-strain block
    VecX dUde;      ///< [m] first derivative of U with respect to the strains (= V sigma)
    VecX dUdu;      ///< [n] first derivative of U with respect to the active DOFs (= -forces)
    double volume = 0.0;
    double energy = 0.0;

    /// Full symmetric K_pp (both triangles), e.g. for dense eigensolvers or export.
    SparseMat fullKpp() const {
        SparseMat full = Kpp.selfadjointView<Eigen::Upper>();
        return full;
    }
};

/// Maps node indices to the first DOF they own (-1: excluded).
struct DofMap {
    std::vector<Index> dof;  ///< [N]
    Index nDofs = 0;

    /// Every node active except those flagged (rattlers) and the optional pinned node.
    /// DOFs are numbered in node order, so dof[i] < dof[j] whenever i < j are active.
    template <int D>
    static DofMap build(Index nNodes, const std::vector<bool>& excluded, Index pinned = -1) {
        DofMap m;
        m.dof.assign(nNodes, -1);
        for (Index i = 0; i < nNodes; ++i) {
            if ((!excluded.empty() && excluded[i]) || i == pinned) continue;
            m.dof[i] = m.nDofs;
            m.nDofs += D;
        }
        return m;
    }
};

/// The node pairs that interaction terms couple, as a compressed list of lower
/// neighbours: for every node q, the sorted distinct active nodes p < q coupled to it.
/// Built in two passes over the terms (count, then fill), O(number of couplings).
struct NodeCouplings {
    std::vector<Index> start;      ///< [N + 1]
    std::vector<Index> neighbour;  ///< lower neighbours of node q: neighbour[start[q] .. start[q+1])

    /// `forEach(emit)` must call emit(i, j) for every coupled pair (any order, repeats
    /// allowed); pairs involving an inactive node (dof < 0) are dropped.
    template <class ForEach>
    static NodeCouplings build(const DofMap& map, ForEach&& forEach) {
        const Index n = static_cast<Index>(map.dof.size());
        NodeCouplings c;
        c.start.assign(n + 1, 0);
        auto active = [&](Index i) { return map.dof[i] >= 0; };
        forEach([&](Index i, Index j) {
            if (i == j || !active(i) || !active(j)) return;
            ++c.start[std::max(i, j) + 1];
        });
        for (Index q = 0; q < n; ++q) c.start[q + 1] += c.start[q];
        c.neighbour.resize(c.start[n]);
        {
            std::vector<Index> fill(c.start.begin(), c.start.end() - 1);
            forEach([&](Index i, Index j) {
                if (i == j || !active(i) || !active(j)) return;
                c.neighbour[fill[std::max(i, j)]++] = std::min(i, j);
            });
        }
        // sort and remove repeats in place, compacting the lists
        Index out = 0;
        for (Index q = 0; q < n; ++q) {
            const auto b = c.neighbour.begin() + c.start[q], e = c.neighbour.begin() + c.start[q + 1];
            std::sort(b, e);
            const auto u = std::unique(b, e);
            const Index len = u - b;
            std::copy(b, u, c.neighbour.begin() + out);
            c.start[q] = out;
            out += len;
        }
        c.start[n] = out;
        c.neighbour.resize(out);
        return c;
    }
};

template <int D>
class HessianAssembler {
public:
    /// Triplet path: any coupling pattern.
    HessianAssembler(const DofMap& map, const StrainColumns<D>& strains, double volume)
        : m_map(map), m_strains(strains) {
        init(volume);
    }

    /// Direct path: K_pp's compressed upper triangle is laid out from the couplings, and
    /// every term must only couple node pairs listed there.
    HessianAssembler(const DofMap& map, const StrainColumns<D>& strains, double volume,
                     const NodeCouplings& couplings)
        : m_map(map), m_strains(strains), m_couplings(&couplings) {
        init(volume);
        layout();
    }

    /// Add one term on M nodes (see the file comment for X, g, H).
    template <int M>
    void add(const std::array<Index, M>& nodes, const Eigen::Matrix<double, D, M>& X,
             const Eigen::Matrix<double, D * M, 1>& g, const Eigen::Matrix<double, D * M, D * M>& H,
             double energy) {
        m_blocks.energy += energy;
        const Index ms = m_strains.size();
        // strain-image vectors Y_a = M_a X  [D*M] for every strain a (at most 8: fixed
        // capacity, so no allocation per term)
        using Strained = Eigen::Matrix<double, D * M, Eigen::Dynamic, 0, D * M, kMaxStrains>;
        Strained Y(D * M, ms);
        for (Index a = 0; a < ms; ++a) {
            const Mat<D>& Ma = m_strains.generators[a];
            for (int k = 0; k < M; ++k) Y.col(a).template segment<D>(D * k) = Ma * X.col(k);
        }
        const Strained HY = H * Y;
        m_blocks.Kee.noalias() += Y.transpose() * HY;
        m_blocks.dUde.noalias() += Y.transpose() * g;
        for (int k = 0; k < M; ++k) {
            const Index dk = m_map.dof[nodes[k]];
            if (dk < 0) continue;
            double* acc = nodeSums(nodes[k]);
            for (int c = 0; c < D; ++c) {
                acc[kGradient + c] += g[D * k + c];
                for (Index a = 0; a < ms; ++a)
                    acc[kMixed + c * ms + a] +=
                        HY(D * k + c, a) + m_strains.generators[a].col(c).dot(g.template segment<D>(D * k));
            }
            for (int l = 0; l < M; ++l) {
                const Index dl = m_map.dof[nodes[l]];
                if (dl < 0 || dk > dl) continue;  // upper triangle: the (l, k) pass adds the rest
                const auto blk = H.template block<D, D>(D * k, D * l);
                if (dk == dl) addDiagonal(acc, blk);
                else addOffDiagonal(nodes[k], nodes[l], blk);
            }
        }
    }

    /// Pair term in relative coordinates: r = X_1 - X_0, gradient dU/dr, Hessian d2U/dr2
    /// (symmetric). The same blocks as add<2> with X = (0, r), g = (-dU/dr, dU/dr) and
    /// H = [[h, -h], [-h, h]], written out: with y_a = M_a r,
    ///   K_ee[a, b] += y_a . h y_b,   dU/de_a += y_a . dU/dr,
    ///   K_pe[j, a] += t_a, K_pe[i, a] -= t_a with t_a = h y_a + M_a^T dU/dr,
    ///   K_pp: h on both diagonal blocks, -h between i and j (nothing when i = j).
    /// A term costs ~7x less than through the generic add (no dynamic-size products).
    void addPair(Index i, Index j, const Vec<D>& r, const Vec<D>& dUdr, const Mat<D>& d2Udr2,
                 double energy) {
        m_blocks.energy += energy;
        const Index ms = m_strains.size();
        std::array<Vec<D>, kMaxStrains> y, hy;
        for (Index a = 0; a < ms; ++a) {
            y[a] = m_strains.generators[a] * r;
            hy[a] = d2Udr2 * y[a];
        }
        for (Index a = 0; a < ms; ++a) {
            m_blocks.dUde[a] += y[a].dot(dUdr);
            for (Index b = 0; b < ms; ++b) m_blocks.Kee(a, b) += y[a].dot(hy[b]);
        }
        const Index di = m_map.dof[i], dj = m_map.dof[j];
        if (i == j) return;  // a bond to the node's own image: every node-local part cancels
        double* ai = di >= 0 ? nodeSums(i) : nullptr;
        double* aj = dj >= 0 ? nodeSums(j) : nullptr;
        for (int c = 0; c < D; ++c) {
            if (ai) ai[kGradient + c] -= dUdr[c];
            if (aj) aj[kGradient + c] += dUdr[c];
            for (Index a = 0; a < ms; ++a) {
                const double t = hy[a][c] + m_strains.generators[a].col(c).dot(dUdr);
                if (ai) ai[kMixed + c * ms + a] -= t;
                if (aj) aj[kMixed + c * ms + a] += t;
            }
        }
        if (ai) addDiagonal(ai, d2Udr2);
        if (aj) addDiagonal(aj, d2Udr2);
        if (ai && aj) {
            const Mat<D> off = -d2Udr2;
            if (di < dj) addOffDiagonal(i, j, off);
            else addOffDiagonal(j, i, off);
        }
    }

    HessianBlocks finish() {
        flushNodeSums();
        if (!m_couplings) {
            const Index n = m_map.nDofs;
            // make sure every diagonal entry exists (isolated DOFs give a zero pivot, not a gap)
            for (Index d = 0; d < n; ++d) m_triplets.emplace_back(d, d, 0.0);
            m_blocks.Kpp.resize(n, n);
            m_blocks.Kpp.setFromTriplets(m_triplets.begin(), m_triplets.end());
            m_blocks.Kpp.makeCompressed();
            m_triplets.clear();
            m_triplets.shrink_to_fit();
        }
        return std::move(m_blocks);
    }

    static constexpr int kMaxStrains = 8;

private:
    void init(double volume) {
        const Index m = m_strains.size();
        MARGINAL_CHECK(m <= kMaxStrains, "Hessian assembly: at most {} strain columns (got {})", kMaxStrains, m);
        m_blocks.Kpe.resize(m_map.nDofs, m);
        adviseHugePages(m_blocks.Kpe.data(), sizeof(double) * static_cast<std::size_t>(m_blocks.Kpe.size()));
        m_blocks.Kpe.setZero();
        m_blocks.Kee.setZero(m, m);
        m_blocks.dUde.setZero(m);
        m_blocks.dUdu.setZero(m_map.nDofs);
        m_blocks.volume = volume;
        m_stride = kMixed + D * m;
        const std::size_t sums = m_map.dof.size() * static_cast<std::size_t>(m_stride);
        m_nodeSums.reserve(sums);
        adviseHugePages(m_nodeSums.data(), sizeof(double) * sums);
        m_nodeSums.assign(sums, 0.0);
    }

    // Each node's own parts in one contiguous record per node (see the file comment), for
    // every node (inactive ones stay zero), freed by finish(): 13 doubles per node in 2D
    // with four strains.
    static constexpr int kDiagonalEntries = D * (D + 1) / 2;  // upper triangle, (a <= b) by columns b
    static constexpr int kGradient = kDiagonalEntries;
    static constexpr int kMixed = kGradient + D;  // then K_pe: component c, strain a at c * m + a
    double* nodeSums(Index node) { return m_nodeSums.data() + node * m_stride; }

    template <class Block>
    static void addDiagonal(double* acc, const Block& blk) {
        int e = 0;
        for (int b = 0; b < D; ++b)
            for (int a = 0; a <= b; ++a) acc[e++] += blk(a, b);
    }

    void flushNodeSums() {
        const Index ms = m_strains.size();
        const Index nNodes = static_cast<Index>(m_map.dof.size());
        double* val = m_couplings ? m_blocks.Kpp.valuePtr() : nullptr;
        const int* outer = m_couplings ? m_blocks.Kpp.outerIndexPtr() : nullptr;
        for (Index q = 0; q < nNodes; ++q) {
            const Index dq = m_map.dof[q];
            if (dq < 0) continue;
            const double* acc = nodeSums(q);
            const Index np = m_couplings ? m_couplings->start[q + 1] - m_couplings->start[q] : 0;
            int e = 0;
            for (int b = 0; b < D; ++b)
                for (int a = 0; a <= b; ++a, ++e) {
                    if (m_couplings) {
                        val[outer[dq + b] + D * np + a] += acc[e];
                    } else if (acc[e] != 0.0 || a == b) {
                        m_triplets.emplace_back(dq + a, dq + b, acc[e]);
                    }
                }
            for (int c = 0; c < D; ++c) {
                m_blocks.dUdu[dq + c] += acc[kGradient + c];
                for (Index a = 0; a < ms; ++a) m_blocks.Kpe(dq + c, a) += acc[kMixed + c * ms + a];
            }
        }
        m_nodeSums.clear();
        m_nodeSums.shrink_to_fit();
    }

    // Column dq + b of the upper triangle (q active, b < D) holds, in increasing row
    // order, the D rows of each lower neighbour p of q, then rows dq .. dq + b.
    void layout() {
        const Index n = m_map.nDofs;
        const Index nNodes = static_cast<Index>(m_map.dof.size());
        MARGINAL_CHECK(static_cast<Index>(m_couplings->start.size()) == nNodes + 1,
                       "Hessian assembly: couplings built for {} nodes, DOF map has {}",
                       m_couplings->start.size() - 1, nNodes);
        Index nnz = 0;
        for (Index q = 0; q < nNodes; ++q)
            if (m_map.dof[q] >= 0) {
                const Index np = m_couplings->start[q + 1] - m_couplings->start[q];
                nnz += D * (D * np) + D * (D + 1) / 2;
            }
        MARGINAL_CHECK(nnz < (Index(1) << 31), "Hessian assembly: {} nonzeros exceed 32-bit indices", nnz);
        SparseMat& K = m_blocks.Kpp;
        K.resize(n, n);
        K.resizeNonZeros(nnz);
        adviseHugePages(K.valuePtr(), sizeof(double) * static_cast<std::size_t>(nnz));
        adviseHugePages(K.innerIndexPtr(), sizeof(int) * static_cast<std::size_t>(nnz));
        int* outer = K.outerIndexPtr();
        int* inner = K.innerIndexPtr();
        Index pos = 0;
        for (Index q = 0; q < nNodes; ++q) {
            const Index dq = m_map.dof[q];
            if (dq < 0) continue;
            for (int b = 0; b < D; ++b) {
                outer[dq + b] = static_cast<int>(pos);
                for (Index t = m_couplings->start[q]; t < m_couplings->start[q + 1]; ++t) {
                    const Index dp = m_map.dof[m_couplings->neighbour[t]];
                    for (int a = 0; a < D; ++a) inner[pos++] = static_cast<int>(dp + a);
                }
                for (int a = 0; a <= b; ++a) inner[pos++] = static_cast<int>(dq + a);
            }
        }
        outer[n] = static_cast<int>(pos);
        std::fill(K.valuePtr(), K.valuePtr() + nnz, 0.0);
    }

    // The block (nodeK, nodeL) of K_pp with dof[nodeK] < dof[nodeL] (an upper-triangle,
    // off-diagonal block): into the compressed pattern, or as triplets.
    template <class Block>
    void addOffDiagonal(Index nodeK, Index nodeL, const Block& blk) {
        if (m_couplings) addBlock(nodeK, nodeL, blk);
        else addTriplets(m_map.dof[nodeK], m_map.dof[nodeL], blk);
    }

    template <class Block>
    void addBlock(Index nodeK, Index nodeL, const Block& blk) {
        double* val = m_blocks.Kpp.valuePtr();
        const int* outer = m_blocks.Kpp.outerIndexPtr();
        const Index dl = m_map.dof[nodeL];
        // nodeK < nodeL (DOFs follow node order): find nodeK among nodeL's lower neighbours
        const auto first = m_couplings->neighbour.begin() + m_couplings->start[nodeL];
        const auto last = m_couplings->neighbour.begin() + m_couplings->start[nodeL + 1];
        const auto it = std::lower_bound(first, last, nodeK);
        MARGINAL_CHECK(it != last && *it == nodeK,
                       "Hessian assembly: nodes {} and {} are coupled by a term but not in the pattern", nodeK, nodeL);
        const Index t = it - first;
        for (int b = 0; b < D; ++b)
            for (int a = 0; a < D; ++a) val[outer[dl + b] + D * t + a] += blk(a, b);
    }

    template <class Block>
    void addTriplets(Index dk, Index dl, const Block& blk) {  // dk < dl: every entry above the diagonal
        for (int b = 0; b < D; ++b)
            for (int a = 0; a < D; ++a)
                if (blk(a, b) != 0.0) m_triplets.emplace_back(dk + a, dl + b, blk(a, b));
    }

    const DofMap& m_map;
    const StrainColumns<D>& m_strains;
    const NodeCouplings* m_couplings = nullptr;
    HessianBlocks m_blocks;
    std::vector<Eigen::Triplet<double, int>> m_triplets;
    std::vector<double> m_nodeSums;  // [N x m_stride], see nodeSums()
    Index m_stride = 0;
};

}  // namespace marginal
