// Stochastic Lanczos quadrature: see include/marginal/modes/StochasticDos.hpp.
#include "marginal/modes/StochasticDos.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "marginal/core/Check.hpp"
#include "marginal/core/Rng.hpp"
#include "marginal/modes/Spectrum.hpp"

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

PointMeasure onOmegaAxis(const Quadrature& q) {
    PointMeasure m;
    m.omega = q.nodes.cwiseMax(0.0).cwiseSqrt();
    m.weight = q.weights;
    return m;
}
}  // namespace

SlqResult stochasticLanczosQuadrature(const LinearOperator& K, Index n, int dim, const SlqOptions& opt) {
    const double t0 = now();
    MARGINAL_CHECK(opt.vectors >= 1, "SLQ needs at least one random vector (got {})", opt.vectors);
    MARGINAL_CHECK(opt.steps >= 2, "SLQ needs at least two Lanczos steps (got {})", opt.steps);
    SlqResult res;
    res.nModes = n - dim;
    MARGINAL_CHECK(res.nModes > 0, "SLQ: no modes besides the translations");
    LanczosOptions lo;
    lo.steps = opt.steps;
    lo.reorthogonalize = opt.reorthogonalize;
    lo.projectTranslations = dim;
    res.lambdaMin = std::numeric_limits<double>::infinity();
    for (Index v = 0; v < opt.vectors; ++v) {
        Rng rng(opt.seed, 1000 + static_cast<std::uint64_t>(v));
        VecX z(n);
        for (Index i = 0; i < n; ++i) z[i] = (rng.raw() >> 63) ? 1.0 : -1.0;
        LanczosResult l = lanczos(K, z, lo);
        res.matvecs += l.steps();
        const Quadrature q = gaussQuadrature(l);
        res.lambdaMax = std::max(res.lambdaMax, q.nodes.maxCoeff());
        res.lambdaMin = std::min(res.lambdaMin, q.nodes.minCoeff());
        res.runs.push_back(std::move(l));
    }
    res.seconds = now() - t0;
    return res;
}

BinnedEstimate binLanczosMeasures(const std::vector<LanczosResult>& runs, double weightScale, const VecX& edges) {
    MARGINAL_CHECK(!runs.empty(), "binLanczosMeasures: no Lanczos runs");
    std::vector<VecX> full, half;
    VecX bound = VecX::Zero(edges.size() - 1);
    double thetaMax = 0.0;
    Index steps = runs.front().steps();
    for (const auto& l : runs) {
        Quadrature q = gaussQuadrature(l);
        q.weights *= weightScale;
        thetaMax = std::max(thetaMax, q.nodes.maxCoeff());
        steps = std::min(steps, l.steps());
        full.push_back(binMass(onOmegaAxis(q), edges));
        bound += quadratureBinBound(q.nodes, q.weights, edges);
        Quadrature qh = gaussQuadrature(truncated(l, std::max<Index>(1, l.steps() / 2)));
        qh.weights *= weightScale;
        half.push_back(binMass(onOmegaAxis(qh), edges));
    }
    bound /= static_cast<double>(runs.size());
    const SampleMean s = sampleMean(full);
    const SampleMean h = sampleMean(half);
    BinnedEstimate b;
    b.density = perUnitOmega(s.mean, edges);
    b.stochasticError = perUnitOmega(s.stderr_, edges);
    b.convergenceError = perUnitOmega((s.mean - h.mean).cwiseAbs(), edges);
    b.quadratureBound = perUnitOmega(bound, edges);
    b.error = 2.0 * b.stochasticError + b.convergenceError;
    b.resolution = 0.5 * std::numbers::pi * std::sqrt(std::max(thetaMax, 0.0)) / static_cast<double>(steps);
    for (Index k = 0; k + 1 < edges.size(); ++k) b.resolved.push_back(edges[k + 1] - edges[k] >= b.resolution);
    return b;
}

BinnedEstimate binExactMeasure(const Quadrature& q, const VecX& edges) {
    BinnedEstimate b;
    b.density = binDensity(onOmegaAxis(q), edges);
    b.stochasticError = b.convergenceError = b.quadratureBound = b.error = VecX::Zero(b.density.size());
    b.resolved.assign(b.density.size(), true);
    return b;
}

}  // namespace marginal
