// Direct and rational Krylov frequency sweeps: see rheology/Transfer.hpp.
#include "marginal/rheology/Transfer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/LU>

#include "marginal/rheology/CholeskyFamily.hpp"

namespace marginal {

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

MatX symMul(const SparseMat& upper, const MatX& X) { return upper.selfadjointView<Eigen::Upper>() * X; }

// K + s B on the common pattern of K and B.
SparseMat shifted(const SparseMat& K, const SparseMat& B, double s) {
    SparseMat A = K;
    Eigen::Map<VecX>(A.valuePtr(), A.nonZeros()) += s * Eigen::Map<const VecX>(B.valuePtr(), B.nonZeros());
    return A;
}

void checkPencil(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega) {
    MARGINAL_CHECK(K.rows() == K.cols() && B.rows() == K.rows() && B.cols() == K.cols(),
                   "pencil: K is {}x{}, B is {}x{}", K.rows(), K.cols(), B.rows(), B.cols());
    MARGINAL_CHECK(K.nonZeros() == B.nonZeros() && K.isCompressed() && B.isCompressed(),
                   "pencil: K and B must share one compressed pattern");
    MARGINAL_CHECK(b.size() == K.rows(), "pencil: b has {} entries, expected {}", b.size(), K.rows());
    MARGINAL_CHECK(omega.size() > 0, "frequency sweep: no frequencies");
    for (Index k = 0; k < omega.size(); ++k)
        MARGINAL_CHECK(omega[k] > 0.0 && std::isfinite(omega[k]), "frequency sweep: omega must be positive (got {})",
                       omega[k]);
}

// The growing rational Krylov space and its reduced pencil. Each shift keeps its
// factorization and the last vector of its chain (A^-1 B)^m A^-1 b, so the chain can be
// extended later at the cost of solves only.
class KrylovSpace {
public:
    KrylovSpace(const SparseMat& K, const SparseMat& B, const VecX& b) : m_K(K), m_B(B), m_b(b) {
        m_family.analyze(K);
        m_V.resize(K.rows(), 0);
        m_KV.resize(K.rows(), 0);
        m_BV.resize(K.rows(), 0);
    }

    /// Factor K + s B and add the first `moments` vectors of its chain. False: the
    /// matrix is not positive definite (nothing added).
    bool addShift(double s, int moments) {
        if (!m_family.factor(shifted(m_K, m_B, s))) return false;
        Shift sh;
        sh.factor = m_family.size() - 1;
        const VecX x = m_family.solve(sh.factor, MatX(m_b)).col(0);
        m_shifts.emplace(s, sh);
        push(s, x);
        extend(s, moments - 1);
        return true;
    }

    /// Extend the chain of shift s by m vectors; returns how many were new.
    int extend(double s, int m) {
        Shift& sh = m_shifts.at(s);
        int added = 0;
        for (int k = 0; k < m; ++k) {
            const VecX x = m_family.solve(sh.factor, symMul(m_B, MatX(sh.last))).col(0);
            added += push(s, x);
        }
        return added;
    }

    Index dim() const { return m_V.cols(); }
    std::vector<double> shifts() const {
        std::vector<double> s;
        for (const auto& kv : m_shifts) s.push_back(kv.first);
        return s;
    }
    const CholeskyFamily& family() const { return m_family; }

    /// Reduced solutions y(omega) [k, m] and H_r(omega).
    void reduced(const VecX& omega, MatXcd& Y, VecXcd& H) const {
        const Index k = dim();
        Y.resize(k, omega.size());
        H.resize(omega.size());
        const VecXcd br = m_br.cast<std::complex<double>>();
        for (Index w = 0; w < omega.size(); ++w) {
            MatXcd A = m_Kr.cast<std::complex<double>>() + std::complex<double>(0.0, omega[w]) * m_Br;
            Y.col(w) = A.partialPivLu().solve(br);
            H[w] = br.transpose() * Y.col(w);
        }
    }

    /// Relative error bound sqrt(2) c r^H (K + sigma B)^-1 r / |H_r| at each frequency:
    /// the smaller of the bounds from the nearest shift below (c = 1) and the nearest
    /// shift above (c = sigma / omega). The first is tight for modes that relax faster
    /// than omega, the second for the slower ones.
    VecX bound(const VecX& omega, const MatXcd& Y, const VecXcd& H) const {
        const Index m = omega.size();
        const MatX Yr = Y.real(), Yi = Y.imag();
        // r = b - KV y - i omega BV y
        MatX Rr = -m_KV * Yr + m_BV * Yi * omega.asDiagonal();
        MatX Ri = -m_KV * Yi - m_BV * Yr * omega.asDiagonal();
        Rr.colwise() += m_b;
        // (frequency, factor c) pairs grouped by the factorization that bounds them
        std::map<Index, std::vector<std::pair<Index, double>>> groups;
        for (Index w = 0; w < m; ++w) {
            auto above = m_shifts.upper_bound(omega[w]);
            if (above != m_shifts.begin()) groups[std::prev(above)->second.factor].emplace_back(w, 1.0);
            if (above != m_shifts.end()) groups[above->second.factor].emplace_back(w, above->first / omega[w]);
        }
        VecX est = VecX::Constant(m, std::numeric_limits<double>::infinity());
        for (const auto& [f, list] : groups) {
            MatX R(m_K.rows(), 2 * static_cast<Index>(list.size()));
            for (size_t q = 0; q < list.size(); ++q) {
                R.col(2 * q) = Rr.col(list[q].first);
                R.col(2 * q + 1) = Ri.col(list[q].first);
            }
            const MatX Z = m_family.solve(f, R);
            for (size_t q = 0; q < list.size(); ++q) {
                const double quad = R.col(2 * q).dot(Z.col(2 * q)) + R.col(2 * q + 1).dot(Z.col(2 * q + 1));
                const Index w = list[q].first;
                est[w] = std::min(est[w], std::sqrt(2.0) * list[q].second * std::abs(quad) / std::abs(H[w]));
            }
        }
        return est;
    }

private:
    struct Shift {
        Index factor = -1;
        VecX last;  ///< last vector of the chain (orthonormalized, or normalized if deflated)
    };

    // Orthogonalize x against the basis (classical Gram-Schmidt, twice) and append it
    // unless it is numerically in the span; the chain continues from it either way.
    bool push(double s, const VecX& x) {
        const double norm0 = x.norm();
        VecX v = x;
        for (int pass = 0; pass < 2; ++pass) v -= m_V * (m_V.transpose() * v);
        const double norm1 = v.norm();
        Shift& sh = m_shifts.at(s);
        if (!(norm1 > 1e-13 * norm0)) {
            sh.last = x / norm0;
            return false;
        }
        v /= norm1;
        sh.last = v;
        append(v);
        return true;
    }

    void append(const VecX& v) {
        const Index k = dim();
        const VecX Kv = symMul(m_K, MatX(v)).col(0), Bv = symMul(m_B, MatX(v)).col(0);
        m_V.conservativeResize(Eigen::NoChange, k + 1);
        m_KV.conservativeResize(Eigen::NoChange, k + 1);
        m_BV.conservativeResize(Eigen::NoChange, k + 1);
        m_V.col(k) = v;
        m_KV.col(k) = Kv;
        m_BV.col(k) = Bv;
        m_Kr.conservativeResize(k + 1, k + 1);
        m_Br.conservativeResize(k + 1, k + 1);
        m_br.conservativeResize(k + 1);
        const VecX kcol = m_V.transpose() * Kv, bcol = m_V.transpose() * Bv;
        m_Kr.col(k) = kcol;
        m_Kr.row(k) = kcol.transpose();
        m_Br.col(k) = bcol;
        m_Br.row(k) = bcol.transpose();
        m_br[k] = v.dot(m_b);
    }

    const SparseMat& m_K;
    const SparseMat& m_B;
    const VecX& m_b;
    CholeskyFamily m_family;
    std::map<double, Shift> m_shifts;
    MatX m_V, m_KV, m_BV, m_Kr, m_Br;
    VecX m_br;
};

}  // namespace

VecX logSpaced(double lo, double hi, Index count) {
    MARGINAL_CHECK(count >= 1, "frequency sweep: COUNT must be >= 1 (got {})", count);
    MARGINAL_CHECK(lo > 0.0 && hi >= lo, "frequency sweep: need 0 < MIN <= MAX (got {}:{})", lo, hi);
    VecX w(count);
    for (Index k = 0; k < count; ++k)
        w[k] = count == 1 ? lo : std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * k / (count - 1));
    return w;
}

FullPattern FullPattern::of(const SparseMat& upper) {
    using Triplet = Eigen::Triplet<double, int>;
    std::vector<Triplet> t;
    t.reserve(2 * upper.nonZeros());
    for (int c = 0; c < upper.outerSize(); ++c)
        for (SparseMat::InnerIterator it(upper, c); it; ++it) {
            const double slot = static_cast<double>(&it.value() - upper.valuePtr());
            t.emplace_back(it.row(), it.col(), slot);
            if (it.row() != it.col()) t.emplace_back(it.col(), it.row(), slot);
        }
    FullPattern p;
    p.full.resize(upper.rows(), upper.cols());
    p.full.setFromTriplets(t.begin(), t.end());
    p.full.makeCompressed();
    p.fromUpper.resize(static_cast<size_t>(p.full.nonZeros()));
    for (Index k = 0; k < p.full.nonZeros(); ++k) p.fromUpper[k] = static_cast<int>(p.full.valuePtr()[k]);
    return p;
}

VecX FullPattern::gather(const SparseMat& upper) const {
    VecX v(full.nonZeros());
    for (Index k = 0; k < v.size(); ++k) v[k] = upper.valuePtr()[fromUpper[k]];
    return v;
}

TransferSweep directTransfer(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega,
                             MatXcd* solutions) {
    checkPencil(K, B, b, omega);
    const double t0 = now();
    TransferSweep s;
    s.method = "direct";
    s.omega = omega;
    s.H.resize(omega.size());
    s.estimate = VecX::Zero(omega.size());
    const FullPattern fp = FullPattern::of(K);
    const VecX kv = fp.gather(K), bv = fp.gather(B);
    ComplexLU lu;
    lu.analyze(fp.full);
    const VecXcd bc = b.cast<std::complex<double>>();
    if (solutions) solutions->resize(K.rows(), omega.size());
    for (Index w = 0; w < omega.size(); ++w) {
        lu.factorize(kv, omega[w] * bv);
        const VecXcd x = lu.solve(bc);
        s.H[w] = bc.transpose() * x;
        if (solutions) solutions->col(w) = x;
    }
    s.factorizations = omega.size();
    s.factorSeconds = lu.factorSeconds() + lu.analyzeSeconds();
    s.solveSeconds = lu.solveSeconds();
    s.nnzFactor = lu.nnzLU();
    s.ordering = "umfpack";
    s.seconds = now() - t0;
    return s;
}

TransferSweep rationalKrylovTransfer(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega,
                                     const RationalKrylovOptions& opt) {
    checkPencil(K, B, b, omega);
    MARGINAL_CHECK(opt.tol > 0.0, "fast method: tolerance must be positive (got {})", opt.tol);
    MARGINAL_CHECK(opt.moments >= 1, "fast method: moments per shift must be >= 1 (got {})", opt.moments);
    const double t0 = now();
    TransferSweep s;
    s.method = "fast";
    s.omega = omega;
    const double lo = omega.minCoeff(), hi = omega.maxCoeff();

    KrylovSpace space(K, B, b);
    if (!space.addShift(lo, opt.moments)) {
        s.indefinite = true;  // K + lo B not positive definite: G' < 0 somewhere (unstable)
        s.seconds = now() - t0;
        return s;
    }
    if (hi > lo) MARGINAL_CHECK(space.addShift(hi, opt.moments), "fast method: K + {} B is not positive definite", hi);

    // Gaps between consecutive shifts (in log omega), ranked by the bound at their
    // geometric midpoints. A value computed with a smaller space is stale and is
    // re-evaluated before its gap is refined. A wide gap is split by a new shift; a
    // narrow one (hi/lo <= splitRatio) gets one more vector on the chain of each end,
    // which costs solves only (more shifts close together would add little: their
    // chains span nearly the same space, and the shifts are real while the
    // frequencies are imaginary). A gap whose chains no longer grow is saturated.
    struct Gap {
        double lo, hi, value;
        bool fresh, saturated;
    };
    auto midBound = [&](double a, double c) {
        VecX w(1);
        w[0] = std::sqrt(a * c);
        MatXcd Y;
        VecXcd H;
        space.reduced(w, Y, H);
        return space.bound(w, Y, H)[0];
    };
    std::vector<Gap> gaps;
    if (hi > lo) gaps.push_back({lo, hi, midBound(lo, hi), true, false});
    const Index maxBasis = std::min<Index>(K.rows(), 4000);
    auto refine = [&](size_t g) {
        const Gap old = gaps[g];
        for (auto& x : gaps) x.fresh = false;
        const int nShifts = static_cast<int>(space.shifts().size());
        MARGINAL_CHECK(nShifts < opt.maxShifts && space.dim() < maxBasis,
                       "fast method: no convergence to {:.1e} with {} shifts (basis {}); use --method direct or a "
                       "looser tolerance",
                       opt.tol, nShifts, space.dim());
        if (old.hi / old.lo > opt.splitRatio) {
            const double sigma = std::sqrt(old.lo * old.hi);
            MARGINAL_CHECK(space.addShift(sigma, opt.moments), "fast method: K + {} B is not positive definite",
                           sigma);
            gaps.erase(gaps.begin() + static_cast<long>(g));
            gaps.push_back({old.lo, sigma, midBound(old.lo, sigma), true, false});
            gaps.push_back({sigma, old.hi, midBound(sigma, old.hi), true, false});
        } else {
            const int added = space.extend(old.lo, 1) + space.extend(old.hi, 1);
            gaps[g].value = midBound(old.lo, old.hi);
            gaps[g].fresh = true;
            gaps[g].saturated = added == 0;
        }
    };

    MatXcd Y;
    VecXcd H;
    VecX est;
    for (;;) {
        // refine the worst gap until every midpoint bound is below the tolerance
        for (;;) {
            size_t worst = gaps.size();
            for (size_t g = 0; g < gaps.size(); ++g)
                if (!gaps[g].saturated && gaps[g].value > opt.tol && (worst == gaps.size() || gaps[g].value > gaps[worst].value))
                    worst = g;
            if (worst == gaps.size()) break;
            if (!gaps[worst].fresh) {
                gaps[worst].value = midBound(gaps[worst].lo, gaps[worst].hi);
                gaps[worst].fresh = true;
                continue;
            }
            refine(worst);
        }
        // the bound at every requested frequency; refine the gap of the worst one
        space.reduced(omega, Y, H);
        est = space.bound(omega, Y, H);
        Index wmax = 0;
        est.maxCoeff(&wmax);
        if (est[wmax] <= opt.tol) break;
        size_t g = 0;
        while (g < gaps.size() && !(gaps[g].lo <= omega[wmax] && omega[wmax] <= gaps[g].hi)) ++g;
        if (g == gaps.size()) {
            // a single frequency (no gap): lengthen the one chain
            MARGINAL_CHECK(space.dim() < maxBasis, "fast method: no convergence to {:.1e} (basis {})", opt.tol,
                           space.dim());
            if (space.extend(lo, 1) == 0) break;  // saturated: reported as not converged
            continue;
        }
        if (gaps[g].saturated) break;  // reported as not converged
        refine(g);
    }
    s.H = H;
    s.estimate = est;
    s.maxEstimate = est.maxCoeff();
    s.converged = s.maxEstimate <= opt.tol;
    s.shifts = space.shifts();
    s.basis = space.dim();
    s.factorizations = space.family().size();
    s.factorSeconds = space.family().factorSeconds() + space.family().analyzeSeconds();
    s.solveSeconds = space.family().solveSeconds();
    s.nnzFactor = space.family().nnzL();
    s.ordering = space.family().ordering();

    // Control check: direct complex solves at the ends and at the worst estimate.
    if (opt.controls > 0) {
        // priority: the worst estimate, the two ends, then log-spaced frequencies
        Index worst = 0;
        est.maxCoeff(&worst);
        std::vector<Index> order = {worst, 0, omega.size() - 1};
        const VecX extra = logSpaced(lo, hi, std::max(opt.controls - 3, 0) + 2);
        for (Index q = 1; q + 1 < extra.size(); ++q) {
            Index best = 0;
            (omega.array().log() - std::log(extra[q])).abs().minCoeff(&best);
            order.push_back(best);
        }
        std::vector<Index> picks;
        for (Index w : order)
            if (static_cast<int>(picks.size()) < opt.controls && std::find(picks.begin(), picks.end(), w) == picks.end())
                picks.push_back(w);
        std::sort(picks.begin(), picks.end());
        VecX wc(static_cast<Index>(picks.size()));
        for (size_t q = 0; q < picks.size(); ++q) wc[static_cast<Index>(q)] = omega[picks[q]];
        const TransferSweep d = directTransfer(K, B, b, wc);
        for (size_t q = 0; q < picks.size(); ++q) {
            const Index w = picks[q];
            s.controlOmega.push_back(omega[w]);
            s.controlError.push_back(std::abs(H[w] - d.H[static_cast<Index>(q)]) / std::abs(d.H[static_cast<Index>(q)]));
        }
        s.maxControlError = *std::max_element(s.controlError.begin(), s.controlError.end());
    }
    s.seconds = now() - t0;
    return s;
}

}  // namespace marginal
