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
// which is K = A^T K^Delta A written term by term. Pairs (m = 2), springs and contacts
// alike, and three-body bending angles (m = 3) all go through add().
//
// Rattlers and pinned nodes are excluded through the DOF map: node i owns DOFs
// dof[i] .. dof[i] + D - 1, or none when dof[i] < 0.
//
// K_pp is stored as its upper triangle (column-major sparse), ready for CHOLMOD.
#pragma once

#include <vector>

#include <Eigen/Sparse>

#include "marginal/linear/StrainColumns.hpp"

namespace marginal {

using SparseMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// The blocks of the extended Hessian, named as the physics does (GooseFEM-style).
struct HessianBlocks {
    SparseMat Kpp;  ///< [n, n] upper triangle of the particle block (n = D * active nodes)
    MatX Kpe;       ///< [n, m] mixed particle-strain block
    MatX Kee;       ///< [m, m] strain-strain block
    VecX dUde;      ///< [m] first derivative of U with respect to the strains (= V sigma)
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

template <int D>
class HessianAssembler {
public:
    HessianAssembler(const DofMap& map, const StrainColumns<D>& strains, double volume)
        : m_map(map), m_strains(strains) {
        const Index m = strains.size();
        m_blocks.Kpe.setZero(map.nDofs, m);
        m_blocks.Kee.setZero(m, m);
        m_blocks.dUde.setZero(m);
        m_blocks.volume = volume;
    }

    /// Add one term on M nodes (see the file comment for X, g, H).
    template <int M>
    void add(const std::array<Index, M>& nodes, const Eigen::Matrix<double, D, M>& X,
             const Eigen::Matrix<double, D * M, 1>& g, const Eigen::Matrix<double, D * M, D * M>& H,
             double energy) {
        m_blocks.energy += energy;
        const Index ms = m_strains.size();
        // strain-image vectors Y_a = M_a X  [D*M] for every strain a
        Eigen::Matrix<double, D * M, Eigen::Dynamic> Y(D * M, ms);
        for (Index a = 0; a < ms; ++a) {
            const Mat<D>& Ma = m_strains.generators[a];
            for (int k = 0; k < M; ++k) Y.col(a).template segment<D>(D * k) = Ma * X.col(k);
        }
        const Eigen::Matrix<double, D * M, Eigen::Dynamic> HY = H * Y;
        m_blocks.Kee.noalias() += Y.transpose() * HY;
        m_blocks.dUde.noalias() += Y.transpose() * g;
        for (int k = 0; k < M; ++k) {
            const Index dk = m_map.dof[nodes[k]];
            if (dk < 0) continue;
            for (Index a = 0; a < ms; ++a) {
                const Mat<D>& Ma = m_strains.generators[a];
                m_blocks.Kpe.col(a).template segment<D>(dk) +=
                    HY.col(a).template segment<D>(D * k) + Ma.transpose() * g.template segment<D>(D * k);
            }
            for (int l = 0; l < M; ++l) {
                const Index dl = m_map.dof[nodes[l]];
                if (dl < 0) continue;
                for (int b = 0; b < D; ++b)
                    for (int a = 0; a < D; ++a) {
                        const Index row = dk + a, col = dl + b;
                        if (row > col) continue;  // upper triangle
                        const double v = H(D * k + a, D * l + b);
                        if (v != 0.0 || row == col) m_triplets.emplace_back(row, col, v);
                    }
            }
        }
    }

    /// Pair term in relative coordinates: r = X_1 - X_0, gradient dU/dr, Hessian d2U/dr2.
    void addPair(Index i, Index j, const Vec<D>& r, const Vec<D>& dUdr, const Mat<D>& d2Udr2,
                 double energy) {
        Eigen::Matrix<double, D, 2> X;
        X.col(0).setZero();
        X.col(1) = r;
        Eigen::Matrix<double, 2 * D, 1> g;
        g << -dUdr, dUdr;
        Eigen::Matrix<double, 2 * D, 2 * D> H;
        H << d2Udr2, -d2Udr2, -d2Udr2, d2Udr2;
        add<2>({i, j}, X, g, H, energy);
    }

    HessianBlocks finish() {
        const Index n = m_map.nDofs;
        // make sure every diagonal entry exists (isolated DOFs give a zero pivot, not a gap)
        for (Index d = 0; d < n; ++d) m_triplets.emplace_back(d, d, 0.0);
        m_blocks.Kpp.resize(n, n);
        m_blocks.Kpp.setFromTriplets(m_triplets.begin(), m_triplets.end());
        m_blocks.Kpp.makeCompressed();
        m_triplets.clear();
        return std::move(m_blocks);
    }

private:
    const DofMap& m_map;
    const StrainColumns<D>& m_strains;
    HessianBlocks m_blocks;
    std::vector<Eigen::Triplet<double, int>> m_triplets;
};

}  // namespace marginal
