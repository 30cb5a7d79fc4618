// Benchmark driver of the dense normal-mode path (issue 4), used by bench/run-modes.sh:
// the unpinned Hessian K of a system (rattlers removed, exactly the matrix `marginal modes`
// diagonalizes) is written as a .npy file, so that numpy.linalg.eigh can be timed on the
// very same matrix, and marginal's LAPACK route (LAPACKE dsyevd / dsyevr over OpenBLAS) is
// timed here, best of --repeat runs, each on a fresh copy.
//
//   bench_modes_dense SYSTEM [--no-prestress] [--repeat R] [--npy OUT.npy] [--eigenvalues OUT.bin]
//
// Prints one JSON object: n, seconds per driver (min and all), modes per second, the
// workspace, and the eigenvalues' checksum; --eigenvalues writes them (float64) for the
// comparison with numpy.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/modes/DenseEigen.hpp"
#include "marginal/modes/ModeProblem.hpp"

using namespace marginal;

namespace {
double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// NumPy .npy version 1.0: magic, header length, a Python dict literal padded to 64 bytes.
void writeNpy(const std::string& path, const MatX& A) {
    std::string header = "{'descr': '<f8', 'fortran_order': True, 'shape': (" + std::to_string(A.rows()) + ", " +
                         std::to_string(A.cols()) + "), }";
    const size_t total = 10 + header.size() + 1;
    header.append((64 - total % 64) % 64, ' ');
    header.push_back('\n');
    std::ofstream out(path, std::ios::binary);
    MARGINAL_CHECK(out.good(), "cannot write {}", path);
    out.write("\x93NUMPY\x01\x00", 8);
    const std::uint16_t len = static_cast<std::uint16_t>(header.size());
    out.write(reinterpret_cast<const char*>(&len), 2);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(A.data()), static_cast<std::streamsize>(A.size() * sizeof(double)));
    MARGINAL_CHECK(out.good(), "failed writing {}", path);
}
}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Dense normal-mode benchmark driver (see bench/run-modes.sh)"};
    std::string input, npy, evOut;
    bool noPrestress = false;
    int repeat = 3;
    app.add_option("system", input, "packing or network")->required();
    app.add_flag("--no-prestress", noPrestress, "contacts as unstressed springs");
    app.add_option("--repeat", repeat, "timed runs per driver")->check(CLI::PositiveNumber);
    app.add_option("--npy", npy, "write K here (.npy)");
    app.add_option("--eigenvalues", evOut, "write the dsyevd eigenvalues here (raw float64)");
    CLI11_PARSE(app, argc, argv);
    try {
        const auto f = io::read(input);
        const auto terms = f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
        const ModeProblem<2> p = buildModeProblem<2>(terms, !noPrestress);
        const MatX K = MatX(p.K);
        if (!npy.empty()) writeNpy(npy, K);
        nlohmann::json rep;
        rep["input"] = input;
        rep["n"] = K.rows();
        rep["n_active"] = p.nActive;
        for (DenseDriver drv : {DenseDriver::Syevd, DenseDriver::Syevr}) {
            std::vector<double> times;
            DenseEigenStats st;
            VecX w;
            for (int r = 0; r < repeat; ++r) {
                MatX A = K;
                const double t0 = now();
                w = symmetricEigen(A, drv, &st);
                times.push_back(now() - t0);
            }
            const double best = *std::min_element(times.begin(), times.end());
            nlohmann::json j;
            j["seconds_min"] = best;
            j["seconds"] = times;
            j["modes_per_second"] = static_cast<double>(K.rows()) / best;
            j["workspace_bytes"] = st.workspaceBytes;
            j["matrix_bytes"] = st.matrixBytes;
            j["eigenvalue_sum"] = w.sum();
            rep[st.driver] = j;
            if (drv == DenseDriver::Syevd && !evOut.empty()) {
                std::ofstream out(evOut, std::ios::binary);
                out.write(reinterpret_cast<const char*>(w.data()), static_cast<std::streamsize>(w.size() * 8));
            }
        }
        rep["peak_rss_bytes"] = peakResidentBytes();
        std::cout << rep.dump() << std::endl;
    } catch (const std::exception& e) {
        std::cerr << "bench_modes_dense: error: " << e.what() << std::endl;
        return 1;
    }
    return 0;
}
