// Elasticity tensor, compliance and non-affine fields: see linear/Elasticity.hpp.
#include "marginal/linear/Elasticity.hpp"

#include <chrono>

#include <Eigen/Eigenvalues>

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Index countZeroModesDense(const SparseMat& upper, double tol) {
    const SparseMat full = upper.selfadjointView<Eigen::Upper>();
    const MatX K = MatX(full);
    Eigen::SelfAdjointEigenSolver<MatX> es(K, Eigen::EigenvaluesOnly);
    const VecX& ev = es.eigenvalues();
    const double scale = std::max(ev.cwiseAbs().maxCoeff(), 1e-300);
    Index n = 0;
    for (Index i = 0; i < ev.size(); ++i) n += (ev[i] < tol * scale);
    return n;
}

template <int D>
ElasticityResult<D> elasticity(const InteractionTerms<D>& terms, const ElasticityOptions& opt) {
    const double t0 = now();
    ElasticityResult<D> res;
    res.prestress = opt.assemble.prestress;
    const auto strains = StrainColumns<D>::voigtAndSimpleShear();
    constexpr int nv = kVoigt<D>;
    res.hessian = assemble<D>(terms, strains, opt.assemble);
    const auto& H = res.hessian.blocks;
    res.nRattlers = res.hessian.nRattlers;
    res.nContacts = res.hessian.nContacts;
    res.nNodes = terms.nNodes;
    res.volume = H.volume;
    const Index nActive = terms.nNodes - res.nRattlers;
    res.z = nActive > 0 ? 2.0 * res.nContacts / nActive : 0.0;
    // stress from the first derivatives of the Voigt strains: dU/de = V (sxx, syy, sxy)
    // (the shear column is 2 e_xy, whose derivative is sigma_xy)
    {
        Eigen::Matrix<double, nv, 1> sv = H.dUde.head(nv) / H.volume;
        if constexpr (D == 2) {
            res.stress << sv[0], sv[2], sv[2], sv[1];
        } else {
            res.stress << sv[0], sv[5], sv[4], sv[5], sv[1], sv[3], sv[4], sv[3], sv[2];
        }
        res.pressure = -res.stress.trace() / D;
    }
    res.C_affine = H.Kee.topLeftCorner(nv, nv) / H.volume;
    res.G_simple_shear_affine = H.Kee(nv, nv) / H.volume;

    const Index n = H.Kpp.rows();
    if (n == 0) {
        res.floppy = true;
        res.seconds = now() - t0;
        return res;
    }
    SparseCholesky chol;
    const double tf = now();
    chol.compute(H.Kpp);
    res.factorSeconds = now() - tf;
    res.cholesky = chol.stats();
    if (!chol.ok() || chol.rcond() < opt.rcondFloppy) {
        res.floppy = true;
        res.nZeroModes = n <= 6000 ? countZeroModesDense(H.Kpp) : -1;
        if (res.nZeroModes == 0) res.nZeroModes = -1;  // numerically singular but not resolved
        res.seconds = now() - t0;
        return res;
    }
    const MatX X = chol.solve(H.Kpe);  // K_pp^-1 K_pe  [n, m]
    const MatX schur = (H.Kee - H.Kpe.transpose() * X) / H.volume;
    res.C = schur.topLeftCorner(nv, nv);
    res.C = 0.5 * (res.C + res.C.transpose());  // symmetric to rounding
    res.G_simple_shear = schur(nv, nv);
    if constexpr (D == 2) {
        res.K = 0.5 * (res.C(0, 0) + res.C(0, 1));
        res.G = res.C(2, 2);
    } else {
        res.K = (res.C.topLeftCorner(3, 3).sum()) / 9.0;
        res.G = res.C.bottomRightCorner(3, 3).trace() / 3.0;
    }
    if (opt.keepNonAffine) res.nonAffine = -X;

    if (opt.computeCompliance) {
        // Extended matrix on (u, e_voigt), upper triangle: [[K_pp, K_pe], [., K_ee]].
        SparseMat ext(n + nv, n + nv);
        std::vector<Eigen::Triplet<double, int>> tr;
        tr.reserve(H.Kpp.nonZeros() + n * nv + nv * nv);
        for (int c = 0; c < H.Kpp.outerSize(); ++c)
            for (SparseMat::InnerIterator it(H.Kpp, c); it; ++it) tr.emplace_back(it.row(), it.col(), it.value());
        for (Index a = 0; a < nv; ++a) {
            for (Index r = 0; r < n; ++r)
                if (H.Kpe(r, a) != 0.0) tr.emplace_back(r, n + a, H.Kpe(r, a));
            for (Index b = 0; b <= a; ++b) tr.emplace_back(n + b, n + a, H.Kee(b, a));
        }
        ext.setFromTriplets(tr.begin(), tr.end());
        SparseCholesky chol2;
        chol2.compute(ext);
        if (!chol2.ok()) {
            res.floppy = true;  // C not positive definite: unstable under stress control
            res.nZeroModes = -1;
            res.seconds = now() - t0;
            return res;
        }
        MatX rhs = MatX::Zero(n + nv, nv);
        for (Index a = 0; a < nv; ++a) rhs(n + a, a) = H.volume;
        const MatX sol = chol2.solve(rhs);
        res.S = sol.bottomRows(nv);
        res.complianceResidual = (res.S * res.C - MatX::Identity(nv, nv)).cwiseAbs().maxCoeff();
    }
    res.seconds = now() - t0;
    return res;
}

template ElasticityResult<2> elasticity<2>(const InteractionTerms<2>&, const ElasticityOptions&);
template ElasticityResult<3> elasticity<3>(const InteractionTerms<3>&, const ElasticityOptions&);

}  // namespace marginal
