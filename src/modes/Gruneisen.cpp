// Grueneisen parameters and their finite-strain check: see include/marginal/modes/Gruneisen.hpp.
#include "marginal/modes/Gruneisen.hpp"

#include <cmath>
#include <limits>
#include <memory>

#include "marginal/modes/DenseEigen.hpp"
#include "marginal/modes/PseudoInverse.hpp"

namespace marginal {

template <int D>
Mat<D> pairHessianDerivative(const Vec<D>& r, double stiffness, double restLength, const Vec<D>& dr) {
    const double d = r.norm();
    const Vec<D> n = r / d;
    const Mat<D> P = Mat<D>::Identity() - n * n.transpose();
    const Vec<D> s = P * dr;
    return (stiffness * restLength / (d * d)) * (s * n.transpose() + n * s.transpose() + n.dot(dr) * P);
}

template <int D>
std::vector<Vec<D>> volumetricPairRates(const ModeProblem<D>& p, bool relaxed, const PseudoInverse<D>* pinv) {
    std::vector<Vec<D>> rates;
    rates.reserve(p.pairs.size());
    VecX u;
    if (relaxed) {
        std::unique_ptr<PseudoInverse<D>> own;
        if (!pinv) {
            own = std::make_unique<PseudoInverse<D>>(p);
            pinv = own.get();
        }
        MARGINAL_CHECK(pinv->ok(), "Grueneisen parameters: the Hessian is floppy (singular beyond the translations)");
        u = -pinv->solve(VecX(p.coupling(ModeProblem<D>::kVolumetric)));
    }
    for (const auto& c : p.pairs) {
        Vec<D> dr = c.r;
        if (relaxed) dr += u.template segment<D>(c.dj) - u.template segment<D>(c.di);
        rates.push_back(dr);
    }
    return rates;
}

template <int D>
VecX eigenvalueStrainDerivatives(const ModeProblem<D>& p, const MatX& V, const std::vector<Vec<D>>& rates) {
    MARGINAL_CHECK(!p.hasAngles, "Grueneisen parameters are implemented for pair interactions only "
                                 "(this system has bending angles)");
    MARGINAL_CHECK(rates.size() == p.pairs.size(), "Grueneisen: {} pair rates for {} pairs", rates.size(),
                   p.pairs.size());
    std::vector<Mat<D>> dH;
    dH.reserve(p.pairs.size());
    for (size_t c = 0; c < p.pairs.size(); ++c) {
        const auto& pr = p.pairs[c];
        // without pre-stress: unstressed springs at their current length (l0 = d)
        const double l0 = p.prestress ? pr.restLength : pr.r.norm();
        dH.push_back(pairHessianDerivative<D>(pr.r, pr.stiffness, l0, rates[c]));
    }
    VecX out(V.cols());
    for (Index k = 0; k < V.cols(); ++k) {
        const auto v = V.col(k);
        double s = 0.0;
        for (size_t c = 0; c < p.pairs.size(); ++c) {
            const Vec<D> dv = v.template segment<D>(p.pairs[c].dj) - v.template segment<D>(p.pairs[c].di);
            s += dv.dot(dH[c] * dv);
        }
        out[k] = s;
    }
    return out;
}

VecX gruneisenFromDerivatives(const VecX& dLambda, const VecX& lambda) {
    return -0.5 * dLambda.array() / lambda.array();
}

namespace {

// The springs of the check: active pairs only, l0 as the mode problem interprets it.
template <int D>
InteractionTerms<D> springsOf(const InteractionTerms<D>& terms, bool prestress) {
    MARGINAL_CHECK(terms.angles.empty(), "Grueneisen check: pair interactions only (bending angles present)");
    const auto rattler = findRattlers<D>(terms.nNodes, terms.pairs);
    InteractionTerms<D> s;
    s.cell = terms.cell;
    s.nNodes = terms.nNodes;
    s.isPacking = false;  // a fixed set of springs: contacts may not open under the strain steps
    for (auto c : terms.pairs) {
        if (rattler[c.i] || rattler[c.j]) continue;
        if (!prestress) c.restLength = c.r.norm();
        s.pairs.push_back(c);
    }
    return s;
}

template <int D>
double maxPairForce(const InteractionTerms<D>& t, const DofMap& map, VecX* gradient) {
    VecX g = VecX::Zero(static_cast<Index>(t.nNodes) * D);
    for (const auto& c : t.pairs) {
        const double d = c.r.norm();
        const Vec<D> f = c.stiffness * (d - c.restLength) / d * c.r;  // dU/dr
        g.template segment<D>(D * c.i) -= f;
        g.template segment<D>(D * c.j) += f;
    }
    if (gradient) {
        gradient->setZero(map.nDofs);
        for (Index i = 0; i < t.nNodes; ++i)
            if (map.dof[i] >= 0) gradient->template segment<D>(map.dof[i]) = g.template segment<D>(D * i);
    }
    return g.cwiseAbs().maxCoeff();
}

// Newton iterations at fixed cell on the springs (first active node pinned).
template <int D>
int newtonRelax(InteractionTerms<D>& t, const GruneisenCheckOptions& opt, double& maxForce) {
    AssembleOptions ao;
    ao.prestress = true;
    ao.pin = true;
    const StrainColumns<D> none;
    int steps = 0;
    VecX g;
    for (;;) {
        auto red = assemble<D>(t, none, ao);
        maxForce = maxPairForce<D>(t, red.map, &g);
        if (maxForce <= opt.forceTol || steps >= opt.maxNewton) break;
        SparseCholesky chol;
        MARGINAL_CHECK(chol.compute(red.blocks.Kpp), "Grueneisen check: Newton step on a floppy configuration");
        const VecX du = -chol.solve(g);
        for (auto& c : t.pairs) {
            const Index di = red.map.dof[c.i], dj = red.map.dof[c.j];
            if (dj >= 0) c.r += du.template segment<D>(dj);
            if (di >= 0) c.r -= du.template segment<D>(di);
        }
        ++steps;
    }
    MARGINAL_CHECK(maxForce <= 1e3 * opt.forceTol,
                   "Grueneisen check: Newton did not reach the force tolerance {} (max force {:.3e} after {} steps)",
                   opt.forceTol, maxForce, steps);
    return steps;
}

struct DenseSpectrum {
    VecX lambda;
    MatX V;
};

template <int D>
DenseSpectrum modesOf(const ModeProblem<D>& p) {
    MatX A = MatX(p.K);
    VecX w = symmetricEigen(A);
    const Index M = p.modeCount();
    return {w.tail(M), A.rightCols(M)};
}

}  // namespace

template <int D>
GruneisenCheck checkGruneisenFiniteStrain(const InteractionTerms<D>& terms, bool prestress,
                                          const GruneisenCheckOptions& opt) {
    GruneisenCheck out;
    InteractionTerms<D> ref = springsOf(terms, prestress);
    if (opt.relaxed) out.newtonSteps += newtonRelax(ref, opt, out.maxForce);
    // From here on the springs carry their rest lengths explicitly (prestress = true).
    const ModeProblem<D> p0 = buildModeProblem<D>(ref, true);
    const DenseSpectrum s0 = modesOf(p0);
    const Index M = s0.lambda.size();
    out.omega = s0.lambda.cwiseSqrt();
    out.exact = gruneisenFromDerivatives(
        eigenvalueStrainDerivatives(p0, s0.V, volumetricPairRates(p0, opt.relaxed)), s0.lambda);

    VecX omegaAt[2];
    VecX overlapAt[2];
    for (int side = 0; side < 2; ++side) {
        const double eps = side == 0 ? opt.step : -opt.step;
        InteractionTerms<D> t = ref;
        for (auto& c : t.pairs) c.r *= 1.0 + eps;
        if (opt.relaxed) {
            double f = 0.0;
            out.newtonSteps += newtonRelax(t, opt, f);
            out.maxForce = std::max(out.maxForce, f);
        }
        const ModeProblem<D> ps = buildModeProblem<D>(t, true);
        MARGINAL_CHECK(ps.dofs() == p0.dofs(), "Grueneisen check: the rattler set changed under strain");
        const DenseSpectrum ss = modesOf(ps);
        const MatX overlap = (s0.V.transpose() * ss.V).cwiseAbs();  // [M, M]
        omegaAt[side].resize(M);
        overlapAt[side].resize(M);
        for (Index n = 0; n < M; ++n) {
            Index best = 0;
            overlapAt[side][n] = overlap.row(n).maxCoeff(&best);
            omegaAt[side][n] = std::sqrt(ss.lambda[best]);
        }
    }
    out.finite = VecX::Constant(M, std::numeric_limits<double>::quiet_NaN());
    for (Index n = 0; n < M; ++n) {
        if (overlapAt[0][n] < opt.overlapTol || overlapAt[1][n] < opt.overlapTol) continue;
        out.finite[n] = -(omegaAt[0][n] - omegaAt[1][n]) / (2.0 * opt.step * out.omega[n]);
        const double lam = s0.lambda[n];
        const double gapBelow = n > 0 ? lam - s0.lambda[n - 1] : lam;
        const double gapAbove = n + 1 < M ? s0.lambda[n + 1] - lam : lam;
        if (std::min(gapBelow, gapAbove) < opt.gapTol * lam) continue;
        out.checked.push_back(n);
        const double err = std::abs(out.finite[n] - out.exact[n]) / std::max(std::abs(out.exact[n]), 1.0);
        out.maxRelError = std::max(out.maxRelError, err);
    }
    return out;
}

template Mat<2> pairHessianDerivative<2>(const Vec<2>&, double, double, const Vec<2>&);
template Mat<3> pairHessianDerivative<3>(const Vec<3>&, double, double, const Vec<3>&);
template std::vector<Vec<2>> volumetricPairRates<2>(const ModeProblem<2>&, bool, const PseudoInverse<2>*);
template std::vector<Vec<3>> volumetricPairRates<3>(const ModeProblem<3>&, bool, const PseudoInverse<3>*);
template VecX eigenvalueStrainDerivatives<2>(const ModeProblem<2>&, const MatX&, const std::vector<Vec<2>>&);
template VecX eigenvalueStrainDerivatives<3>(const ModeProblem<3>&, const MatX&, const std::vector<Vec<3>>&);
template GruneisenCheck checkGruneisenFiniteStrain<2>(const InteractionTerms<2>&, bool, const GruneisenCheckOptions&);
template GruneisenCheck checkGruneisenFiniteStrain<3>(const InteractionTerms<3>&, bool, const GruneisenCheckOptions&);

}  // namespace marginal
