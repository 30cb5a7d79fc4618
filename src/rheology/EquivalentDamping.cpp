// Period average of the method of equivalent damping: see interactions/DampingLaws.hpp.
#include <array>
#include <cmath>

#include "marginal/interactions/DampingLaws.hpp"

namespace marginal {

namespace {

// Gauss-Legendre nodes and weights on [0, 1] (Newton iteration on P_n).
template <int N>
struct GaussLegendre {
    std::array<double, N> x{}, w{};
    GaussLegendre() {
        for (int i = 0; i < N; ++i) {
            double z = std::cos(M_PI * (i + 0.75) / (N + 0.5));
            double dp = 1.0;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1.0, p1 = z;
                for (int k = 2; k <= N; ++k) {
                    const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = N * (z * p1 - p0) / (z * z - 1.0);
                const double dz = p1 / dp;
                z -= dz;
                if (std::abs(dz) < 1e-16) break;
            }
            x[i] = 0.5 * (1.0 - z);
            w[i] = 1.0 / ((1.0 - z * z) * dp * dp);  // = (2 / ((1 - z^2) P'^2)) / 2
        }
    }
};

}  // namespace

double equivalentDampingFactor(double alpha, const Vec<2>& a, const Vec<2>& b) {
    static const GaussLegendre<96> gl;
    const double aa = a.squaredNorm(), bb = b.squaredNorm();
    const double m = std::max(0.5 * (aa + bb), 1e-300);
    const double c = std::min(std::hypot(0.5 * (aa - bb), a.dot(b)), m);
    const double q = 0.5 * (alpha + 1.0);
    // <(m + c cos s)^q> over s in [0, pi]; s = pi (1 - cos(pi x)) / 2 clusters the nodes
    // at both ends, where the linearly polarized integrand has its (integrable) kink.
    double sum = 0.0;
    for (int k = 0; k < 96; ++k) {
        const double x = gl.x[k];
        const double s = 0.5 * M_PI * (1.0 - std::cos(M_PI * x));
        const double ds = 0.5 * M_PI * M_PI * std::sin(M_PI * x);
        sum += gl.w[k] * ds * std::pow(std::max(m + c * std::cos(s), 0.0), q);
    }
    return (sum / M_PI) / m;
}

}  // namespace marginal
