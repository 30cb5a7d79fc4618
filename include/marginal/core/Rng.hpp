// One seeded random generator for the whole toolkit.
//
// std::mt19937_64's output sequence is fixed by the C++ standard, but the standard
// distributions are not: their results differ between library implementations. So we
// take raw 64-bit words from the engine and map them to numbers ourselves; the same seed
// gives the same numbers on every platform and compiler.
//
// Streams: Rng(seed, stream) gives an independent generator per purpose (initial
// positions, tie breaking in network cutting, ...) so that adding draws to one purpose
// never shifts another's numbers.
#pragma once

#include <cstdint>
#include <random>

namespace marginal {

class Rng {
public:
    explicit Rng(std::uint64_t seed, std::uint64_t stream = 0)
        : m_engine(mix(seed) ^ mix(stream + 0x9E3779B97F4A7C15ULL)) {}

    /// Uniform double in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(m_engine() >> 11) * 0x1.0p-53; }

    /// Uniform double in [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

    /// Uniform integer in [0, n), n > 0 (Lemire-free rejection: exact and portable).
    std::uint64_t below(std::uint64_t n) {
        const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
        std::uint64_t x;
        do { x = m_engine(); } while (x >= limit);
        return x % n;
    }

    /// Standard normal deviate (Box-Muller with our own uniforms; portable).
    double normal();

    std::uint64_t raw() { return m_engine(); }

private:
    // SplitMix64 finalizer: decorrelates nearby seeds.
    static std::uint64_t mix(std::uint64_t z) {
        z += 0x9E3779B97F4A7C15ULL;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31);
    }
    std::mt19937_64 m_engine;
};

}  // namespace marginal

#include <cmath>
inline double marginal::Rng::normal() {
    double u1;
    do { u1 = uniform(); } while (u1 <= 0.0);
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586476925 * u2);
}
