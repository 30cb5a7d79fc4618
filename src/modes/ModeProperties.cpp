// Per-mode observables: see include/marginal/modes/ModeProperties.hpp.
#include "marginal/modes/ModeProperties.hpp"

namespace marginal {

template <int D>
MatX modeCouplings(const ModeProblem<D>& p, const MatX& V) {
    return V.transpose() * p.hessian.blocks.Kpe;
}

template <int D>
VecX participationRatios(const MatX& V) {
    const Index nb = V.rows() / D;
    VecX pr(V.cols());
    for (Index k = 0; k < V.cols(); ++k) {
        const auto blocks = V.col(k).reshaped(D, nb);
        const Eigen::Array<double, 1, Eigen::Dynamic> w = blocks.colwise().squaredNorm().array();
        const double s = w.sum();
        const double s2 = w.square().sum();
        pr[k] = s2 > 0.0 ? s * s / (static_cast<double>(nb) * s2) : 0.0;
    }
    return pr;
}

template <int D>
VecX contactNormalFractions(const ModeProblem<D>& p, const MatX& V) {
    VecX f(V.cols());
    std::vector<Vec<D>> normals;
    normals.reserve(p.pairs.size());
    for (const auto& c : p.pairs) normals.push_back(c.r.normalized());
    for (Index k = 0; k < V.cols(); ++k) {
        const auto v = V.col(k);
        double normal = 0.0, total = 0.0;
        for (size_t c = 0; c < p.pairs.size(); ++c) {
            const Vec<D> dv = v.template segment<D>(p.pairs[c].dj) - v.template segment<D>(p.pairs[c].di);
            const double dn = normals[c].dot(dv);
            normal += dn * dn;
            total += dv.squaredNorm();
        }
        f[k] = total > 0.0 ? normal / total : 0.0;
    }
    return f;
}

template <int D>
double maxResidual(const ModeProblem<D>& p, const MatX& V, const VecX& lambda) {
    double r = 0.0;
    for (Index k = 0; k < V.cols(); ++k) {
        const VecX res = p.K * V.col(k) - lambda[k] * V.col(k);
        r = std::max(r, res.norm());
    }
    return r;
}

double orthonormalityDefect(const MatX& V) {
    if (V.cols() == 0) return 0.0;
    MatX G = V.transpose() * V;
    G.diagonal().array() -= 1.0;
    return G.cwiseAbs().maxCoeff();
}

double schurFromModes(double born, const VecX& lambdaCoupling, const VecX& eigenvalues) {
    return born - (lambdaCoupling.array().square() / eigenvalues.array()).sum();
}

template MatX modeCouplings<2>(const ModeProblem<2>&, const MatX&);
template MatX modeCouplings<3>(const ModeProblem<3>&, const MatX&);
template VecX participationRatios<2>(const MatX&);
template VecX participationRatios<3>(const MatX&);
template VecX contactNormalFractions<2>(const ModeProblem<2>&, const MatX&);
template VecX contactNormalFractions<3>(const ModeProblem<3>&, const MatX&);
template double maxResidual<2>(const ModeProblem<2>&, const MatX&, const VecX&);
template double maxResidual<3>(const ModeProblem<3>&, const MatX&, const VecX&);

}  // namespace marginal
