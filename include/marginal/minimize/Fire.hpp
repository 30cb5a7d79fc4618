// FIRE: Fast Inertial Relaxation Engine (Bitzek et al., PRL 97, 170201 (2006); thesis
// sec. 2.7.1, SPEC 3) and the FIRE 2.0 corrections (Guenole et al., Comput. Mater. Sci.
// 175, 109584 (2020)).
//
// Generic over an objective on a flat DOF vector (STYLE lesson 2): FIRE never sees a
// disk or a cell. The DOF vector may be split into blocks that each get their own FIRE
// state (dt, alpha, N_t, P), mass and velocity cap — the cell strains of stress control
// (thesis 2.7.3) are such a block.
//
// An Objective provides
//   double evaluate(const VecX& x, VecX& gradient);          // value, fills gradient
//   bool converged(const VecX& x, const VecX& gradient);      // stopping criterion
//   void rebase(VecX& x);                                     // after every position update
//   std::string describe(const VecX& x, const VecX& gradient);// diagnostics for errors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "marginal/core/Check.hpp"
#include "marginal/core/Types.hpp"

namespace marginal {

struct FireParams {
    int nMin = 5;           ///< N_min: steps with P > 0 before dt grows
    double fInc = 1.1;      ///< dt growth factor
    double fDec = 0.5;      ///< dt shrink factor on P <= 0
    double alpha0 = 0.1;    ///< initial mixing
    double fAlpha = 0.99;   ///< mixing decay
    double dt0 = 0.1;       ///< initial time step
    double dtMaxFactor = 10.0;  ///< dt_max = dtMaxFactor * dt0
    long maxIterations = 5'000'000;
    bool fire2 = false;     ///< FIRE 2.0: half step back on P < 0, delayed dt decrease
    double dtMinFactor = 0.02;  ///< FIRE 2.0: dt_min = dtMinFactor * dt0
    long maxUphill = 2000;  ///< FIRE 2.0: stop after this many consecutive P <= 0
};

/// A contiguous block of the DOF vector with its own FIRE state.
struct FireBlock {
    Index offset = 0;
    Index size = 0;
    double mass = 1.0;
    double vmax = std::numeric_limits<double>::infinity();  ///< cap per velocity component
};

struct FireResult {
    long iterations = 0;
    double value = 0.0;
    double maxGradient = 0.0;
};

/// Progress callback: (iteration, value, max |gradient component|).
using FireProgress = std::function<void(long, double, double)>;

template <class Obj>
FireResult fire(Obj& obj, VecX& x, const FireParams& prm, std::vector<FireBlock> blocks = {},
                const FireProgress& progress = {}) {
    const Index n = x.size();
    if (blocks.empty()) blocks.push_back({0, n, 1.0});
    struct State {
        double dt, alpha;
        long nPos = 0, nNeg = 0;
    };
    std::vector<State> st(blocks.size(), State{prm.dt0, prm.alpha0});
    const double dtMax = prm.dtMaxFactor * prm.dt0;
    const double dtMin = prm.dtMinFactor * prm.dt0;

    VecX g(n), v = VecX::Zero(n);
    double value = obj.evaluate(x, g);
    FireResult res;
    for (long it = 0;; ++it) {
        res.iterations = it;
        if (obj.converged(x, g)) break;
        if (it >= prm.maxIterations)
            throw ConvergenceError(fmt::format(
                "FIRE did not converge in {} iterations: {} (raise --max-iter or check the input)",
                prm.maxIterations, obj.describe(x, g)));
        if (progress && it % 1000 == 0) progress(it, value, g.cwiseAbs().maxCoeff());

        for (std::size_t b = 0; b < blocks.size(); ++b) {
            auto& s = st[b];
            const auto& bl = blocks[b];
            auto vb = v.segment(bl.offset, bl.size);
            auto gb = g.segment(bl.offset, bl.size);
            if (!prm.fire2) {
                // One pass for the power P = F . v (F = -g) and the two norms, one pass for
                // mixing, the semi-implicit Euler velocity update (v += F dt / m), the cap
                // and the position update (x += v dt).
                // The sums in kLanes fixed lanes (entry i in lane i mod kLanes), combined
                // in a fixed order: independent chains of additions (one chain is bound by
                // the latency of an addition), in SSE2 registers where there are any, with the
                // same result on every machine.
                constexpr int kLanes = 4;
                const double* gp = gb.data();
                const double* vp = vb.data();
                const Index whole = bl.size - bl.size % kLanes;
                std::array<double, kLanes> Pl{}, ggl{}, vvl{};
#if defined(__SSE2__)
                {  // lanes (0, 1) and (2, 3) in SSE2 registers (as plain arrays GCC kept them on the stack)
                    __m128d P01 = _mm_setzero_pd(), P23 = P01, G01 = P01, G23 = P01, V01 = P01, V23 = P01;
                    for (Index i = 0; i < whole; i += kLanes) {
                        const __m128d g01 = _mm_loadu_pd(gp + i), g23 = _mm_loadu_pd(gp + i + 2);
                        const __m128d v01 = _mm_loadu_pd(vp + i), v23 = _mm_loadu_pd(vp + i + 2);
                        P01 = _mm_sub_pd(P01, _mm_mul_pd(g01, v01));
                        P23 = _mm_sub_pd(P23, _mm_mul_pd(g23, v23));
                        G01 = _mm_add_pd(G01, _mm_mul_pd(g01, g01));
                        G23 = _mm_add_pd(G23, _mm_mul_pd(g23, g23));
                        V01 = _mm_add_pd(V01, _mm_mul_pd(v01, v01));
                        V23 = _mm_add_pd(V23, _mm_mul_pd(v23, v23));
                    }
                    _mm_storeu_pd(Pl.data(), P01);
                    _mm_storeu_pd(Pl.data() + 2, P23);
                    _mm_storeu_pd(ggl.data(), G01);
                    _mm_storeu_pd(ggl.data() + 2, G23);
                    _mm_storeu_pd(vvl.data(), V01);
                    _mm_storeu_pd(vvl.data() + 2, V23);
                }
#else
                for (Index i = 0; i < whole; i += kLanes)
                    for (int l = 0; l < kLanes; ++l) {
                        Pl[l] -= gp[i + l] * vp[i + l];
                        ggl[l] += gp[i + l] * gp[i + l];
                        vvl[l] += vp[i + l] * vp[i + l];
                    }
#endif
                for (Index i = whole; i < bl.size; ++i) {
                    Pl[i - whole] -= gp[i] * vp[i];
                    ggl[i - whole] += gp[i] * gp[i];
                    vvl[i - whole] += vp[i] * vp[i];
                }
                const double P = (Pl[0] + Pl[1]) + (Pl[2] + Pl[3]);
                const double gg = (ggl[0] + ggl[1]) + (ggl[2] + ggl[3]);
                const double vv = (vvl[0] + vvl[1]) + (vvl[2] + vvl[3]);
                double keep = 1.0, mix = 0.0;  // v <- keep v - mix g before the Euler step
                if (P > 0.0) {
                    if (gg > 0.0) {
                        keep = 1.0 - s.alpha;
                        mix = s.alpha * std::sqrt(vv) / std::sqrt(gg);
                    }
                    if (s.nPos > prm.nMin) {
                        s.dt = std::min(s.dt * prm.fInc, dtMax);
                        s.alpha *= prm.fAlpha;
                    }
                    ++s.nPos;
                } else {
                    keep = 0.0;  // v = 0
                    s.dt *= prm.fDec;
                    s.alpha = prm.alpha0;
                    s.nPos = 0;
                }
                const double kick = s.dt / bl.mass, dt = s.dt, cap = bl.vmax;
                const bool capped = std::isfinite(cap);
                auto xb = x.segment(bl.offset, bl.size);
                for (Index i = 0; i < bl.size; ++i) {
                    double vi = (keep * vb[i] - mix * gb[i]) - kick * gb[i];
                    if (capped) vi = std::clamp(vi, -cap, cap);
                    vb[i] = vi;
                    xb[i] += dt * vi;
                }
            } else {
                const double P = -gb.dot(vb);  // F . v with F = -g
                if (P > 0.0) {
                    ++s.nPos;
                    s.nNeg = 0;
                    if (s.nPos > prm.nMin) {
                        s.dt = std::min(s.dt * prm.fInc, dtMax);
                        s.alpha *= prm.fAlpha;
                    }
                } else {
                    s.nPos = 0;
                    if (++s.nNeg > prm.maxUphill)
                        throw ConvergenceError(fmt::format(
                            "FIRE 2.0 stopped after {} consecutive uphill steps at iteration {}: {}",
                            prm.maxUphill, it, obj.describe(x, g)));
                    if (it >= prm.nMin) {  // initial delay: no dt decrease in the first steps
                        if (s.dt * prm.fDec >= dtMin) s.dt *= prm.fDec;
                        s.alpha = prm.alpha0;
                    }
                    x.segment(bl.offset, bl.size) -= 0.5 * s.dt * vb;  // half step back
                    vb.setZero();
                }
                vb -= (s.dt / bl.mass) * gb;
                {  // mixing after the velocity update (FIRE 2.0, Algorithm 2)
                    const double fn = gb.norm();
                    if (fn > 0.0) vb = (1.0 - s.alpha) * vb - (s.alpha * vb.norm() / fn) * gb;
                }
                if (std::isfinite(bl.vmax)) vb = vb.cwiseMax(-bl.vmax).cwiseMin(bl.vmax);
                x.segment(bl.offset, bl.size) += s.dt * vb;
            }
        }
        obj.rebase(x);
        value = obj.evaluate(x, g);
        MARGINAL_CHECK(std::isfinite(value), "FIRE: the objective became non-finite at iteration {}", it);
    }
    res.value = value;
    res.maxGradient = n > 0 ? g.cwiseAbs().maxCoeff() : 0.0;
    return res;
}

}  // namespace marginal
