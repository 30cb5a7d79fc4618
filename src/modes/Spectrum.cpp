// Binning of spectral measures: see include/marginal/modes/Spectrum.hpp.
#include "marginal/modes/Spectrum.hpp"

#include <algorithm>
#include <cmath>

#include "marginal/core/Check.hpp"

namespace marginal {

VecX binEdges(double lo, double hi, Index bins, BinScale scale) {
    MARGINAL_CHECK(bins >= 1, "--bins must be at least 1 (got {})", bins);
    MARGINAL_CHECK(std::isfinite(lo) && std::isfinite(hi) && hi > lo,
                   "frequency range for the bins must satisfy omega_min < omega_max (got {} .. {})", lo, hi);
    VecX e(bins + 1);
    if (scale == BinScale::Log) {
        MARGINAL_CHECK(lo > 0.0, "log bins need omega_min > 0 (got {})", lo);
        const double a = std::log(lo), b = std::log(hi);
        for (Index k = 0; k <= bins; ++k) e[k] = std::exp(a + (b - a) * static_cast<double>(k) / bins);
    } else {
        for (Index k = 0; k <= bins; ++k) e[k] = lo + (hi - lo) * static_cast<double>(k) / bins;
    }
    e[0] = lo;  // exact ends, so that the extreme points fall inside
    e[bins] = hi;
    return e;
}

VecX binMass(const PointMeasure& m, const VecX& edges) {
    const Index nb = edges.size() - 1;
    VecX mass = VecX::Zero(nb);
    const double* first = edges.data();
    const double* last = edges.data() + edges.size();
    for (Index k = 0; k < m.omega.size(); ++k) {
        const double w = m.omega[k];
        if (!(w >= edges[0] && w <= edges[nb])) continue;
        Index b = std::upper_bound(first, last, w) - first - 1;
        if (b >= nb) b = nb - 1;  // the last bin is closed
        mass[b] += m.weight[k];
    }
    return mass;
}

VecX perUnitOmega(const VecX& mass, const VecX& edges) {
    VecX d(mass.size());
    for (Index b = 0; b < mass.size(); ++b) d[b] = mass[b] / (edges[b + 1] - edges[b]);
    return d;
}

VecX binDensity(const PointMeasure& m, const VecX& edges) { return perUnitOmega(binMass(m, edges), edges); }

VecX quadratureBinBound(const VecX& lambda, const VecX& weight, const VecX& edges) {
    const Index m = lambda.size();
    // error of the distribution function at x (lambda axis): max(w_k, w_{k+1}) with
    // theta_k <= x < theta_{k+1}, w_0 = w_{m+1} = 0.
    auto edgeError = [&](double omega) {
        const double x = omega * omega;
        const Index k = std::upper_bound(lambda.data(), lambda.data() + m, x) - lambda.data();  // nodes <= x
        const double below = k > 0 ? weight[k - 1] : 0.0;
        const double above = k < m ? weight[k] : 0.0;
        return std::max(below, above);
    };
    const Index nb = edges.size() - 1;
    VecX bound(nb);
    for (Index b = 0; b < nb; ++b) bound[b] = edgeError(edges[b]) + edgeError(edges[b + 1]);
    return bound;
}

SampleMean sampleMean(const std::vector<VecX>& samples) {
    SampleMean s;
    MARGINAL_CHECK(!samples.empty(), "sampleMean: no samples");
    const Index n = samples.front().size();
    s.mean = VecX::Zero(n);
    s.stderr_ = VecX::Zero(n);
    for (const auto& x : samples) {
        MARGINAL_CHECK(x.size() == n, "sampleMean: samples of different lengths ({} vs {})", x.size(), n);
        s.mean += x;
    }
    const double ns = static_cast<double>(samples.size());
    s.mean /= ns;
    if (samples.size() > 1) {
        for (const auto& x : samples) s.stderr_ += (x - s.mean).cwiseAbs2();
        s.stderr_ = (s.stderr_ / (ns - 1.0) / ns).cwiseSqrt();
    }
    return s;
}

}  // namespace marginal
