// Single-core streaming bandwidth probe for the FIRE benchmark's roofline estimate
// (docs/bench-fire.md): a read-modify-write pass y += a x over two arrays of doubles,
// timed for working sets from L2-resident to DRAM-resident sizes. The fastest of several
// repetitions is reported, as bytes moved (read x, read y, write y) per second.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
    const double budget = argc > 1 ? std::atof(argv[1]) : 4e9;  // bytes streamed per size
    std::printf("# working_set_bytes  GB_per_s\n");
    for (std::size_t bytes : {std::size_t(256) << 10, std::size_t(1) << 20, std::size_t(4) << 20,
                              std::size_t(16) << 20, std::size_t(256) << 20}) {
        const std::size_t n = bytes / (2 * sizeof(double));
        std::vector<double> x(n, 1.0), y(n, 0.0);
        const int reps = std::max<int>(3, static_cast<int>(budget / (3.0 * 8.0 * n)));
        double best = 1e30;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            const double a = 1e-9 * (r + 1);
            for (std::size_t i = 0; i < n; ++i) y[i] += a * x[i];
            const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (t < best) best = t;
        }
        volatile double sink = y[n / 2];
        (void)sink;
        std::printf("%zu %.2f\n", bytes, 3.0 * 8.0 * n / best / 1e9);
    }
    return 0;
}
