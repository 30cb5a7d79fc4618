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

// A Gauss rule of K^+ (nodes mu) as a rule on the eigenvalue axis: lambda = 1/mu, ascending.
Quadrature toEigenvalueAxis(const Quadrature& q) {
    const Index m = q.nodes.size();
    Quadrature out;
    out.nodes.resize(m);
    out.weights.resize(m);
    for (Index k = 0; k < m; ++k) {
        const double mu = q.nodes[m - 1 - k];
        out.nodes[k] = mu > 0.0 ? 1.0 / mu : std::numeric_limits<double>::infinity();
        out.weights[k] = q.weights[m - 1 - k];
    }
    return out;
}

// Random vector v of the SLQ estimate: independent +-1 entries (stream 1000 + v of the seed).
VecX rademacher(Index n, std::uint64_t seed, Index v) {
    Rng rng(seed, 1000 + static_cast<std::uint64_t>(v));
    VecX z(n);
    for (Index i = 0; i < n; ++i) z[i] = (rng.raw() >> 63) ? 1.0 : -1.0;
    return z;
}

SlqResult prepare(Index n, int dim, const SlqOptions& opt, LanczosOptions& lo) {
    MARGINAL_CHECK(opt.vectors >= 1, "SLQ needs at least one random vector (got {})", opt.vectors);
    MARGINAL_CHECK(opt.steps >= 2, "SLQ needs at least two Lanczos steps (got {})", opt.steps);
    SlqResult res;
    res.nModes = n - dim;
    MARGINAL_CHECK(res.nModes > 0, "SLQ: no modes besides the translations");
    lo.steps = opt.steps;
    lo.reorthogonalize = opt.reorthogonalize;
    lo.projectTranslations = dim;
    res.lambdaMin = std::numeric_limits<double>::infinity();
    return res;
}

void record(SlqResult& res, LanczosResult&& l) {
    res.matvecs += l.steps();
    const Quadrature q = gaussQuadrature(l);
    res.lambdaMax = std::max(res.lambdaMax, q.nodes.maxCoeff());
    res.lambdaMin = std::min(res.lambdaMin, q.nodes.minCoeff());
    res.runs.push_back(std::move(l));
}
}  // namespace

SlqResult stochasticLanczosQuadrature(const LinearOperator& K, Index n, int dim, const SlqOptions& opt) {
    const double t0 = now();
    LanczosOptions lo;
    SlqResult res = prepare(n, dim, opt, lo);
    for (Index v = 0; v < opt.vectors; ++v) record(res, lanczos(K, rademacher(n, opt.seed, v), lo));
    res.seconds = now() - t0;
    return res;
}

SlqResult stochasticLanczosQuadrature(const BlockOperator& K, Index n, int dim, const SlqOptions& opt) {
    const double t0 = now();
    LanczosOptions lo;
    SlqResult res = prepare(n, dim, opt, lo);
    MatX Z(n, opt.vectors);
    for (Index v = 0; v < opt.vectors; ++v) Z.col(v) = rademacher(n, opt.seed, v);
    for (auto& l : lanczosLockstep(K, Z, lo)) record(res, std::move(l));
    res.seconds = now() - t0;
    return res;
}

BinnedEstimate binLanczosMeasures(const std::vector<LanczosResult>& runs, double weightScale, const VecX& edges,
                                  bool inverse) {
    MARGINAL_CHECK(!runs.empty(), "binLanczosMeasures: no Lanczos runs");
    std::vector<VecX> full, half;
    const Index nb = edges.size() - 1;
    VecX bound = VecX::Zero(nb), nodes = VecX::Zero(nb);
    double thetaMax = 0.0;
    Index steps = runs.front().steps();
    const auto rule = [&](const LanczosResult& l) {
        Quadrature q = gaussQuadrature(l);
        if (inverse) q = toEigenvalueAxis(q);
        q.weights *= weightScale;
        return q;
    };
    for (const auto& l : runs) {
        const Quadrature q = rule(l);
        thetaMax = std::max(thetaMax, q.nodes.maxCoeff());
        steps = std::min(steps, l.steps());
        const PointMeasure pm = onOmegaAxis(q);
        full.push_back(binMass(pm, edges));
        nodes += binMass({pm.omega, VecX::Ones(pm.omega.size())}, edges);
        bound += quadratureBinBound(q.nodes, q.weights, edges);
        half.push_back(binMass(onOmegaAxis(rule(truncated(l, std::max<Index>(1, l.steps() / 2)))), edges));
    }
    const double nr = static_cast<double>(runs.size());
    bound /= nr;
    const SampleMean s = sampleMean(full);
    const SampleMean h = sampleMean(half);
    BinnedEstimate b;
    b.density = perUnitOmega(s.mean, edges);
    b.stochasticError = perUnitOmega(s.stderr_, edges);
    b.convergenceError = perUnitOmega((s.mean - h.mean).cwiseAbs(), edges);
    b.quadratureBound = perUnitOmega(bound, edges);
    b.error = 2.0 * b.stochasticError + b.convergenceError;
    b.nodesPerBin = nodes / nr;
    if (!inverse)
        b.resolution = 0.5 * std::numbers::pi * std::sqrt(std::max(thetaMax, 0.0)) / static_cast<double>(steps);
    for (Index k = 0; k < nb; ++k) b.resolved.push_back(b.nodesPerBin[k] >= 1.0);
    b.source.assign(nb, inverse ? 1 : 0);
    return b;
}

BinnedEstimate combineEstimates(const BinnedEstimate& onK, const BinnedEstimate& onInverse) {
    BinnedEstimate c = onK;
    for (Index k = 0; k < c.density.size(); ++k) {
        if (!(onInverse.quadratureBound[k] < onK.quadratureBound[k])) continue;
        c.density[k] = onInverse.density[k];
        c.stochasticError[k] = onInverse.stochasticError[k];
        c.convergenceError[k] = onInverse.convergenceError[k];
        c.quadratureBound[k] = onInverse.quadratureBound[k];
        c.error[k] = onInverse.error[k];
        c.nodesPerBin[k] = onInverse.nodesPerBin[k];
        c.resolved[k] = onInverse.resolved[k];
        c.source[k] = 1;
    }
    return c;
}

BinnedEstimate binExactMeasure(const Quadrature& q, const VecX& edges) {
    BinnedEstimate b;
    b.density = binDensity(onOmegaAxis(q), edges);
    b.stochasticError = b.convergenceError = b.quadratureBound = b.error = VecX::Zero(b.density.size());
    b.resolved.assign(b.density.size(), true);
    b.source.assign(b.density.size(), 0);
    return b;
}

}  // namespace marginal
