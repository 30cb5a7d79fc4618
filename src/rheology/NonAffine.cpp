// Correlations and statistics of the non-affine motion: see rheology/NonAffine.hpp.
#include "marginal/rheology/NonAffine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace marginal {

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    const size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(h), v.end());
    const double upper = v[h];
    if (v.size() % 2 == 1) return upper;
    const double lower = *std::max_element(v.begin(), v.begin() + static_cast<long>(h));
    return 0.5 * (lower + upper);
}

namespace {

using C2 = Eigen::Matrix<std::complex<double>, 2, 1>;

LaneCorrelation laneCorrelation(const DampedSystem<2>& sys, const std::vector<Index>& nodes,
                                const std::vector<double>& uy, const NonAffineOptions& opt) {
    const Mat<2>& h = sys.cell;
    const double Lx = h(0, 0), Ly = h(1, 1);
    const Mat<2> hinv = h.inverse();
    const Index nLanes = std::max<Index>(1, static_cast<Index>(std::floor(Ly / opt.laneWidth)));
    const Index nBins = std::max<Index>(1, static_cast<Index>(std::ceil(0.5 * Lx / opt.binWidth)));
    std::vector<std::vector<std::pair<double, double>>> lanes(static_cast<size_t>(nLanes));  // (s_x, u_y)
    double norm = 0.0;
    for (size_t k = 0; k < nodes.size(); ++k) {
        Vec<2> s = hinv * sys.positions.col(nodes[k]);
        s -= s.array().floor().matrix();
        const Index lane = std::min<Index>(nLanes - 1, static_cast<Index>(s.y() * nLanes));
        lanes[static_cast<size_t>(lane)].emplace_back(s.x(), uy[k]);
        norm += uy[k] * uy[k];
    }
    norm /= std::max<size_t>(nodes.size(), 1);
    VecX sum = VecX::Zero(nBins), cnt = VecX::Zero(nBins);
    for (const auto& lane : lanes)
        for (size_t a = 0; a < lane.size(); ++a)
            for (size_t b = a + 1; b < lane.size(); ++b) {
                double ds = lane[b].first - lane[a].first;
                ds -= std::round(ds);
                const double delta = std::abs(ds) * Lx;
                const Index bin = std::min<Index>(nBins - 1, static_cast<Index>(delta / opt.binWidth));
                sum[bin] += lane[a].second * lane[b].second;
                cnt[bin] += 1.0;
            }
    LaneCorrelation c;
    c.delta.resize(nBins);
    c.C.resize(nBins);
    c.pairs = cnt;
    for (Index k = 0; k < nBins; ++k) {
        c.delta[k] = (k + 0.5) * opt.binWidth;
        c.C[k] = (cnt[k] > 0 && norm > 0) ? sum[k] / cnt[k] / norm : std::numeric_limits<double>::quiet_NaN();
    }
    Index prev = -1;
    for (Index k = 0; k < nBins; ++k) {
        if (!std::isfinite(c.C[k])) continue;
        if (prev >= 0 && c.C[prev] > 0.0 && c.C[k] <= 0.0) {
            const double f = c.C[prev] / (c.C[prev] - c.C[k]);
            c.zeroCrossing = c.delta[prev] + f * (c.delta[k] - c.delta[prev]);
            break;
        }
        prev = k;
    }
    return c;
}

}  // namespace

NonAffineAnalysis nonAffineAnalysis(const DampedSystem<2>& sys, const VecXcd& Q, const NonAffineOptions& opt) {
    MARGINAL_CHECK(Q.size() == sys.nDofs, "non-affine analysis: motion has {} entries, expected {}", Q.size(),
                   sys.nDofs);
    MARGINAL_CHECK(opt.laneWidth > 0.0 && opt.binWidth > 0.0, "lane and bin widths must be positive");
    MARGINAL_CHECK(sys.cell(1, 0) == 0.0, "lane correlations need an upper-triangular cell (h21 = 0)");
    // node displacements (pinned node: zero), centre-of-mass frame
    std::vector<Index> nodes;
    std::vector<C2> u;
    C2 mean = C2::Zero();
    for (Index i = 0; i < sys.nNodes; ++i) {
        if (sys.rattler[static_cast<size_t>(i)]) continue;
        C2 ui = C2::Zero();
        const Index d = sys.uDof[static_cast<size_t>(i)];
        if (d >= 0) ui << Q[d], Q[d + 1];
        nodes.push_back(i);
        u.push_back(ui);
        mean += ui;
    }
    if (!nodes.empty()) mean /= static_cast<double>(nodes.size());
    for (auto& ui : u) ui -= mean;
    std::vector<Index> index(static_cast<size_t>(sys.nNodes), -1);
    for (size_t k = 0; k < nodes.size(); ++k) index[static_cast<size_t>(nodes[k])] = static_cast<Index>(k);

    NonAffineAnalysis out;
    std::vector<double> re(u.size()), im(u.size()), na(u.size());
    for (size_t k = 0; k < u.size(); ++k) {
        re[k] = u[k].y().real();
        im[k] = u[k].y().imag();
        na[k] = u[k].norm();
    }
    out.real = laneCorrelation(sys, nodes, re, opt);
    out.imag = laneCorrelation(sys, nodes, im, opt);

    const Mat<2> M = simpleShearGenerator<2>();
    const std::complex<double> gamma = Q[sys.gammaDof];
    std::vector<double> par, perp, slide;
    for (const auto& c : sys.pairs) {
        const Vec<2> n = c.r.normalized();
        const Vec<2> t(n.y(), -n.x());
        const C2 du = u[static_cast<size_t>(index[static_cast<size_t>(c.j)])] -
                      u[static_cast<size_t>(index[static_cast<size_t>(c.i)])] +
                      (M * c.r).cast<std::complex<double>>() * gamma;
        const std::complex<double> dn = n.cast<std::complex<double>>().dot(du);
        const std::complex<double> dt = t.cast<std::complex<double>>().dot(du);
        par.push_back(std::abs(dn));
        perp.push_back(std::abs(dt));
        if (sys.nTheta > 0) {
            const std::complex<double> roll = sys.radii[c.i] * Q[sys.thetaDof[static_cast<size_t>(c.i)]] +
                                              sys.radii[c.j] * Q[sys.thetaDof[static_cast<size_t>(c.j)]];
            slide.push_back(std::abs(dt + roll));
        }
    }
    out.stats.medianParallel = median(par);
    out.stats.medianPerpendicular = median(perp);
    out.stats.medianSliding = slide.empty() ? out.stats.medianPerpendicular : median(slide);
    out.stats.medianNonAffine = median(na);
    out.stats.nContacts = static_cast<Index>(par.size());
    out.stats.nNodes = static_cast<Index>(nodes.size());
    return out;
}

}  // namespace marginal
