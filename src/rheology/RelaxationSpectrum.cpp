// Dense relaxation spectrum and creep: see rheology/RelaxationSpectrum.hpp.
#include "marginal/rheology/RelaxationSpectrum.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <lapacke.h>

namespace marginal {

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

RelaxationSpectrum relaxationSpectrum(const DampedSystem<2>& sys, Index maxDofs) {
    const double t0 = now();
    const Index n = sys.nDofs;
    MARGINAL_CHECK(n <= maxDofs,
                   "relaxation spectrum: {} generalized coordinates exceed the dense limit {} (use a smaller system)",
                   n, maxDofs);
    const MatX K = MatX(symmetricFromUpper(sys.K));
    const MatX B = MatX(symmetricFromUpper(sys.B));
    const double trB = B.trace();
    MARGINAL_CHECK(trB > 0.0, "relaxation spectrum: the damping matrix is zero");
    const double c = std::max(K.trace() / trB, 1e-300);
    // LAPACK works on column-major copies: A = B, M = K + c B (overwritten)
    MatX A = B, M = K + c * B;
    VecX mu(n);
    const lapack_int info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'U', static_cast<lapack_int>(n), A.data(),
                                           static_cast<lapack_int>(n), M.data(), static_cast<lapack_int>(n), mu.data());
    MARGINAL_CHECK(info == 0,
                   "relaxation spectrum: LAPACK dsygvd failed (info {}){}", info,
                   info > n ? ": K + c B is not positive definite (the system is unstable under simple shear)" : "");
    // A holds the eigenvectors x (columns), normalized x^T (K + c B) x = 1
    RelaxationSpectrum s;
    const double V = sys.volume, g = static_cast<double>(sys.gammaDof);
    const Index gi = static_cast<Index>(g);
    const double muMax = mu.cwiseAbs().maxCoeff();
    std::vector<std::pair<double, double>> modes;  // (rate, weight)
    for (Index k = 0; k < n; ++k) {
        const VecX x = A.col(k);
        const double xg = x[gi];
        const double xBx = x.dot(B * x), xKx = x.dot(K * x);
        if (mu[k] <= 1e-13 * muMax) {  // B-null: instantaneous response
            ++s.nInfinite;
            s.instantaneous += V * xg * xg;
            continue;
        }
        const double rate = xKx / xBx;
        if (rate <= 1e-12 * c) {  // null mode of K: not excited by a stress on gamma
            ++s.nullModes;
            s.maxNullWeight = std::max(s.maxNullWeight, V * xg * xg);
            continue;
        }
        modes.emplace_back(rate, V * xg * xg / mu[k]);
    }
    std::sort(modes.begin(), modes.end());
    s.rates.resize(static_cast<Index>(modes.size()));
    s.weights.resize(static_cast<Index>(modes.size()));
    for (size_t k = 0; k < modes.size(); ++k) {
        s.rates[static_cast<Index>(k)] = modes[k].first;
        s.weights[static_cast<Index>(k)] = modes[k].second;
    }
    s.seconds = now() - t0;
    return s;
}

VecX RelaxationSpectrum::creep(const VecX& times) const {
    VecX J(times.size());
    for (Index t = 0; t < times.size(); ++t) {
        double sum = instantaneous;
        for (Index k = 0; k < rates.size(); ++k) sum += weights[k] / rates[k] * -std::expm1(-rates[k] * times[t]);
        J[t] = sum;
    }
    return J;
}

VecXcd RelaxationSpectrum::compliance(const VecX& omega) const {
    VecXcd J(omega.size());
    for (Index w = 0; w < omega.size(); ++w) {
        std::complex<double> sum = instantaneous;
        for (Index k = 0; k < rates.size(); ++k) sum += weights[k] / std::complex<double>(rates[k], omega[w]);
        J[w] = sum;
    }
    return J;
}

double RelaxationSpectrum::staticCompliance() const {
    return instantaneous + (weights.array() / rates.array()).sum();
}

}  // namespace marginal
