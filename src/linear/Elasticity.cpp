// Elasticity tensor, compliance and non-affine fields: see linear/Elasticity.hpp.
#include "marginal/linear/Elasticity.hpp"

#include <chrono>
#include <exception>

#include <Eigen/Eigenvalues>

#include "marginal/linear/LinearResponse.hpp"
#include "marginal/linear/SplitSchur.hpp"

#include <omp.h>

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Upper triangle of the extended matrix [[K_pp, K_pe], [K_ep, K_ee]] on (u, e_voigt),
// built column by column (K_pp's columns unchanged, then one column per strain).
SparseMat extendedMatrix(const HessianBlocks& H, Index nv) {
    const Index n = H.Kpp.rows();
    Index nnz = H.Kpp.nonZeros();
    for (Index a = 0; a < nv; ++a) nnz += (H.Kpe.col(a).array() != 0.0).count() + a + 1;
    SparseMat E(n + nv, n + nv);
    E.resizeNonZeros(nnz);
    int* outer = E.outerIndexPtr();
    int* inner = E.innerIndexPtr();
    double* val = E.valuePtr();
    std::copy(H.Kpp.outerIndexPtr(), H.Kpp.outerIndexPtr() + n + 1, outer);
    std::copy(H.Kpp.innerIndexPtr(), H.Kpp.innerIndexPtr() + H.Kpp.nonZeros(), inner);
    std::copy(H.Kpp.valuePtr(), H.Kpp.valuePtr() + H.Kpp.nonZeros(), val);
    Index pos = H.Kpp.nonZeros();
    for (Index a = 0; a < nv; ++a) {
        for (Index r = 0; r < n; ++r)
            if (H.Kpe(r, a) != 0.0) {
                inner[pos] = static_cast<int>(r);
                val[pos++] = H.Kpe(r, a);
            }
        for (Index b = 0; b <= a; ++b) {
            inner[pos] = static_cast<int>(n + b);
            val[pos++] = H.Kee(b, a);
        }
        outer[n + a + 1] = static_cast<int>(pos);
    }
    return E;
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
    res.strainNames = strains.names;
    constexpr int nv = kVoigt<D>;
    using Split = ElasticityOptions::Split;
    const bool trySplit = !opt.keepNonAffine &&
                          (opt.split == Split::Always ||
                           (opt.split == Split::Auto && opt.ordering == SparseCholesky::Ordering::Best &&
                            D == 2 && omp_get_max_threads() >= 2 && omp_get_max_threads() < 4));
    LinearResponse<D> resp(terms, strains, opt.assemble, opt.ordering, opt.rcondFloppy, /*deferFactor=*/trySplit);
    const auto& R = resp.hessian();
    const auto& H = R.blocks;
    res.assembleSeconds = R.seconds;
    res.nRattlers = R.nRattlers;
    res.nContacts = R.nContacts;
    res.nNodes = terms.nNodes;
    res.volume = H.volume;
    const Index nActive = terms.nNodes - res.nRattlers;
    res.z = nActive > 0 ? 2.0 * res.nContacts / nActive : 0.0;
    res.stress = R.stress;
    res.pressure = -res.stress.trace() / D;
    res.C_affine = H.Kee.topLeftCorner(nv, nv) / H.volume;
    res.G_simple_shear_affine = H.Kee(nv, nv) / H.volume;
    const Index n = H.Kpp.rows();
    // K_pe^T K_pp^-1 K_pe by the split, if it applies and finds K_pp positive definite
    MatX splitQuadratic;
    res.schurRoute = "one factorization of K_pp";
    if (trySplit && n > 0 && resp.coordinates().fractional.cols() > 0 &&
        (opt.split == Split::Always || n >= opt.splitMinDofs)) {
        SplitSchurResult sr;
        try {
            sr = splitQuadraticForm(H.Kpp, H.Kpe, D, resp.coordinates());
        } catch (const std::exception& e) {  // out of memory or a CHOLMOD error: the one factorization
            sr.note = fmt::format("the split failed: {}", e.what());
        }
        if (sr.done && sr.rcond >= opt.rcondFloppy) {
            splitQuadratic = sr.quadratic;
            res.cholesky = sr.stats;
            res.splitSeparatorNodes = sr.separatorNodes;
            res.schurRoute = sr.note;
        } else {
            res.schurRoute = fmt::format("one factorization of K_pp ({})",
                                         sr.done ? fmt::format("split rcond {:.3g} too small", sr.rcond) : sr.note);
        }
    }
    const bool split = splitQuadratic.size() > 0;
    if (!split) {
        resp.factorize();
        res.cholesky = resp.factor().stats();
    }
    res.factorSeconds = res.cholesky.factorSeconds;

    auto finish = [&]() {
        res.hessian = std::move(resp.hessian());
        res.seconds = now() - t0;
        return std::move(res);
    };
    if (n == 0 || (!split && !resp.rigid())) {
        // floppy: count what makes K_pp singular (no moduli)
        res.floppy = true;
        if (n > 0) {
            const auto zm = countZeroModes(H.Kpp, opt.zeroModes);
            res.nZeroModes = zm.zero;
            res.nNegativeModes = zm.negative;
            res.zeroModesComplete = zm.complete;
            res.zeroModeMethod = zm.method;
        } else {
            res.zeroModeMethod = "no degrees of freedom (every node a rattler, or a single node)";
        }
        return finish();
    }

    const double ts = now();
    // non-affine fields wanted: the full solve X = K_pp^-1 K_pe [n, m] (cached), else only
    // its forward half (strainQuadraticForm)
    if (opt.keepNonAffine) resp.strainSolution();
    const MatX schur = (H.Kee - (split ? splitQuadratic : resp.strainQuadraticForm())) / H.volume;
    res.C = schur.topLeftCorner(nv, nv);
    res.C = 0.5 * (res.C + res.C.transpose()).eval();  // symmetric to rounding (eval: no aliasing)
    res.G_simple_shear = schur(nv, nv);
    if constexpr (D == 2) {
        res.K = 0.5 * (res.C(0, 0) + res.C(0, 1));
        res.G = res.C(2, 2);
    } else {
        res.K = (res.C.topLeftCorner(3, 3).sum()) / 9.0;
        res.G = res.C.bottomRightCorner(3, 3).trace() / 3.0;
    }
    if (opt.keepNonAffine) {
        res.nonAffine = -resp.strainSolution();
        for (Index a = 0; a < strains.size(); ++a) res.nonAffineFields.push_back(resp.nonAffine(a));
    }
    res.solveSeconds = now() - ts;

    // stability of the strain response: eigenvalues of C
    Eigen::SelfAdjointEigenSolver<MatX> es(res.C, Eigen::EigenvaluesOnly);
    res.C_eigenvalues = es.eigenvalues();
    res.C_minEigenvalue = res.C_eigenvalues[0];
    const double cscale = std::max(res.C_eigenvalues.cwiseAbs().maxCoeff(), 1e-300);
    res.cSingular = std::abs(res.C_minEigenvalue) <= opt.singularC * cscale;
    res.stable = !res.cSingular && res.C_minEigenvalue > 0.0;

    if (opt.computeCompliance) {
        const double tc = now();
        if (res.cSingular) {
            res.complianceNote = fmt::format(
                "no compliance: C is singular (smallest eigenvalue {:.3e}, largest {:.3e}); a strain "
                "direction costs no energy, so stress control has no solution",
                res.C_minEigenvalue, cscale);
        } else {
            const SparseMat ext = extendedMatrix(H, nv);
            // K_pp's own fill-reducing ordering (after a split: its analysis alone), the
            // strain DOFs last
            std::vector<int> perm;
            if (resp.factored()) {
                perm = resp.factor().permutation();
            } else {
                SparseCholesky ordering;
                const auto& co = resp.coordinates();
                ordering.analyze(H.Kpp, opt.ordering, D, co.fractional.cols() > 0 ? &co : nullptr);
                perm = ordering.permutation();
            }
            for (Index a = 0; a < nv; ++a) perm.push_back(static_cast<int>(n + a));
            const auto kind = res.stable ? SparseCholesky::Kind::Cholesky : SparseCholesky::Kind::LDLT;
            SparseCholesky chol2(kind);
            chol2.analyze(ext, perm);
            if (!chol2.factorize(ext)) {
                res.complianceNote = fmt::format("no compliance: the extended matrix failed its {} factorization",
                                                 chol2.stats().method);
            } else {
                res.complianceCholesky = chol2.stats();
                res.complianceInertia = chol2.inertia();
                MatX rhs = MatX::Zero(n + nv, nv);
                for (Index a = 0; a < nv; ++a) rhs(n + a, a) = H.volume;
                const MatX sol = chol2.solve(rhs);
                res.S = sol.bottomRows(nv);
                res.hasCompliance = true;
                res.complianceResidual = (res.S * res.C - MatX::Identity(nv, nv)).cwiseAbs().maxCoeff();
                res.complianceNote = fmt::format("extended matrix, {} ({} negative pivots)", chol2.stats().method,
                                                 res.complianceInertia.negative);
            }
        }
        res.complianceSeconds = now() - tc;
    }
    return finish();
}

template ElasticityResult<2> elasticity<2>(const InteractionTerms<2>&, const ElasticityOptions&);
template ElasticityResult<3> elasticity<3>(const InteractionTerms<3>&, const ElasticityOptions&);

}  // namespace marginal
