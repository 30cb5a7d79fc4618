// Benchmark of the frequency sweep of G*(omega) (issue 5): marginal's fast method
// (rational Krylov reduction of the pencil (K, B) with real CHOLMOD shifts and an error
// bound, rheology/Transfer.hpp) against two per-frequency complex sparse LU baselines
// on the very same K and B, in one program:
//   - Eigen SparseLU (COLAMD ordering, the thesis's method), symbolic analysis once;
//   - UMFPACK (umfpack_zi), symbolic analysis once (marginal's direct method).
// Reports the wall times, the ratios, the maximum relative difference |dG*| / |G*|
// between every pair of methods, the fast method's own error estimate and control check,
// the matrix sizes and the core count. A baseline can be timed on a subset of the
// frequencies (--baseline-count) when a full sweep would take too long; its time is then
// extrapolated linearly to all frequencies and marked as such (per-frequency
// factorizations of one pattern cost the same at every frequency); with
// --umfpack-count 0 the fast method's control solves (UMFPACK at the ends and at the
// worst estimate) are the UMFPACK sample.
#include <chrono>
#include <cmath>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <Eigen/SparseLU>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/rheology/Rheology.hpp"

using namespace marginal;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Indices of `count` frequencies spread evenly over the sweep (all if count >= m).
std::vector<Index> subset(Index m, Index count) {
    std::vector<Index> idx;
    if (count >= m) {
        for (Index k = 0; k < m; ++k) idx.push_back(k);
        return idx;
    }
    for (Index k = 0; k < count; ++k) idx.push_back(count == 1 ? 0 : k * (m - 1) / (count - 1));
    return idx;
}

struct Baseline {
    double seconds = 0.0;      // measured
    double fullSeconds = 0.0;  // extrapolated to every frequency
    std::vector<Index> idx;
    VecXcd H;
};

Baseline eigenSparseLU(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega, Index count) {
    using CMat = Eigen::SparseMatrix<std::complex<double>, Eigen::ColMajor, int>;
    Baseline r;
    r.idx = subset(omega.size(), count);
    const double t0 = now();
    const SparseMat Kf = symmetricFromUpper(K), Bf = symmetricFromUpper(B);
    CMat A = Kf.cast<std::complex<double>>();
    A.makeCompressed();
    const VecX kv = Eigen::Map<const VecX>(Kf.valuePtr(), Kf.nonZeros());
    const VecX bv = Eigen::Map<const VecX>(Bf.valuePtr(), Bf.nonZeros());
    MARGINAL_CHECK(Kf.nonZeros() == Bf.nonZeros(), "K and B must share a pattern");
    Eigen::SparseLU<CMat, Eigen::COLAMDOrdering<int>> lu;
    lu.analyzePattern(A);
    const Eigen::VectorXcd bc = b.cast<std::complex<double>>();
    r.H.resize(static_cast<Index>(r.idx.size()));
    for (size_t q = 0; q < r.idx.size(); ++q) {
        const double w = omega[r.idx[q]];
        for (Index k = 0; k < A.nonZeros(); ++k) A.valuePtr()[k] = std::complex<double>(kv[k], w * bv[k]);
        lu.factorize(A);
        MARGINAL_CHECK(lu.info() == Eigen::Success, "Eigen SparseLU failed at omega = {}", w);
        const Eigen::VectorXcd x = lu.solve(bc);
        r.H[static_cast<Index>(q)] = bc.dot(x);
    }
    r.seconds = now() - t0;
    r.fullSeconds = r.seconds * static_cast<double>(omega.size()) / static_cast<double>(r.idx.size());
    return r;
}

Baseline umfpack(const SparseMat& K, const SparseMat& B, const VecX& b, const VecX& omega, Index count) {
    Baseline r;
    r.idx = subset(omega.size(), count);
    VecX w(static_cast<Index>(r.idx.size()));
    for (size_t q = 0; q < r.idx.size(); ++q) w[static_cast<Index>(q)] = omega[r.idx[q]];
    const double t0 = now();
    const TransferSweep s = directTransfer(K, B, b, w);
    r.seconds = now() - t0;
    r.fullSeconds = r.seconds * static_cast<double>(omega.size()) / static_cast<double>(r.idx.size());
    r.H = s.H;
    return r;
}

double maxRelDiff(const VecXcd& Ha, const std::vector<Index>& ia, const VecXcd& Hb, const std::vector<Index>& ib) {
    // compare G* = 1 / (V H): |dG| / |G| = |dH| / |H_a| to first order; exact form used
    double m = 0.0;
    for (size_t p = 0; p < ia.size(); ++p)
        for (size_t q = 0; q < ib.size(); ++q)
            if (ia[p] == ib[q]) {
                const std::complex<double> ga = 1.0 / Ha[static_cast<Index>(p)], gb = 1.0 / Hb[static_cast<Index>(q)];
                m = std::max(m, std::abs(ga - gb) / std::abs(gb));
            }
    return m;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"bench_rheology: fast rational Krylov sweep vs per-frequency complex LU (Eigen SparseLU, UMFPACK)"};
    std::string input, law = "contact", sweep = "1e-8:1e2:100";
    double beta = 1.0, etaF = 1.0, tol = 1e-8;
    long luCount = 100, umfCount = 100;
    int controls = 3;
    bool noPrestress = false;
    app.add_option("input", input, "packing or network file")->required();
    app.add_option("--damping", law, "contact | stokes")->capture_default_str();
    app.add_option("--beta", beta, "contact damping beta")->capture_default_str();
    app.add_option("--eta-f", etaF, "Stokes fluid viscosity")->capture_default_str();
    app.add_option("--omega", sweep, "MIN:MAX:COUNT log-spaced")->capture_default_str();
    app.add_option("--tol", tol, "fast method tolerance")->capture_default_str();
    app.add_option("--controls", controls, "fast method control solves (timed separately)")->capture_default_str();
    app.add_option("--lu-count", luCount, "frequencies timed with Eigen SparseLU (rest extrapolated)")
        ->capture_default_str();
    app.add_option("--umfpack-count", umfCount,
                   "frequencies timed with UMFPACK (rest extrapolated); 0 = time the control solves")
        ->capture_default_str();
    app.add_flag("--no-prestress", noPrestress, "springs at rest instead of contacts");
    CLI11_PARSE(app, argc, argv);
    try {
        double lo = 0, hi = 0;
        long count = 0;
        MARGINAL_CHECK(std::sscanf(sweep.c_str(), "%lf:%lf:%ld", &lo, &hi, &count) == 3, "--omega MIN:MAX:COUNT");
        const VecX omega = logSpaced(lo, hi, count);
        const double t0 = now();
        const auto f = io::read(input);
        DampingOptions o;
        o.law = law == "stokes" ? DampingLawKind::Stokes : DampingLawKind::Contact;
        o.beta = beta;
        o.etaF = etaF;
        o.prestress = !noPrestress;
        const DampedSystem<2> s = f.isPacking()
                                      ? buildDampedSystem<2>(termsOf(f.packing()), f.packing().positions, o)
                                      : buildDampedSystem<2>(termsOf(f.network()), f.network().positions, o);
        const double tAssemble = now() - t0;
        VecX b = VecX::Zero(s.nDofs);
        b[s.gammaDof] = 1.0;
        std::cerr << fmt::format("bench_rheology: {} dofs ({} rotations), {} stored entries; fast method...\n",
                                 s.nDofs, s.nTheta, s.K.nonZeros());

        RationalKrylovOptions ro;
        ro.tol = tol;
        ro.controls = 0;
        double t1 = now();
        const TransferSweep fast = rationalKrylovTransfer(s.K, s.B, b, omega, ro);
        const double tFast = now() - t1;
        MARGINAL_CHECK(!fast.indefinite, "K + omega B not positive definite: fast method not applicable");
        std::cerr << fmt::format("  fast {:.2f} s ({} shifts, basis {}, estimate {:.1e}); {} control solves...\n",
                                 tFast, fast.shifts.size(), fast.basis, fast.maxEstimate, controls);
        // the control check that `marginal rheology` adds, timed on its own
        t1 = now();
        std::vector<Index> cidx;
        {
            Index worst = 0;
            fast.estimate.maxCoeff(&worst);
            for (Index k : {Index(0), omega.size() - 1, worst})
                if (static_cast<int>(cidx.size()) < controls && std::find(cidx.begin(), cidx.end(), k) == cidx.end())
                    cidx.push_back(k);
        }
        VecX wc(static_cast<Index>(cidx.size()));
        for (size_t q = 0; q < cidx.size(); ++q) wc[static_cast<Index>(q)] = omega[cidx[q]];
        const TransferSweep check = cidx.empty() ? TransferSweep{} : directTransfer(s.K, s.B, b, wc);
        const double tControl = now() - t1;
        double controlErr = 0.0;
        for (size_t q = 0; q < cidx.size(); ++q)
            controlErr = std::max(controlErr, std::abs(fast.H[cidx[q]] - check.H[static_cast<Index>(q)]) /
                                                  std::abs(check.H[static_cast<Index>(q)]));

        // --umfpack-count 0: the control solves are the UMFPACK sample (the same per-frequency
        // complex LU, symbolic analysis included), which saves their cost on a slow machine
        Baseline umf;
        if (umfCount == 0) {
            MARGINAL_CHECK(!cidx.empty(), "--umfpack-count 0 needs --controls > 0");
            umf.seconds = tControl;
            umf.idx = cidx;
            umf.H = check.H;
            umf.fullSeconds = tControl * static_cast<double>(omega.size()) / static_cast<double>(cidx.size());
        } else {
            std::cerr << fmt::format("  control {:.2f} s; UMFPACK on {} frequencies...\n", tControl,
                                     std::min<long>(umfCount, omega.size()));
            umf = umfpack(s.K, s.B, b, omega, umfCount);
        }
        std::cerr << fmt::format("  UMFPACK {:.2f} s; Eigen SparseLU on {} frequencies...\n", umf.seconds,
                                 std::min<long>(luCount, omega.size()));
        const Baseline elu = eigenSparseLU(s.K, s.B, b, omega, luCount);
        std::cerr << fmt::format("  Eigen SparseLU {:.2f} s\n", elu.seconds);

        std::vector<Index> all = subset(omega.size(), omega.size());
        nlohmann::json j;
        j["input"] = input;
        j["n"] = s.nNodes;
        j["n_rattlers"] = s.nRattlers;
        j["n_dofs"] = s.nDofs;
        j["n_rotations"] = s.nTheta;
        j["nnz_upper"] = s.K.nonZeros();
        j["law"] = s.lawName();
        j["beta"] = beta;
        j["prestress"] = !noPrestress;
        j["frequencies"] = omega.size();
        j["omega_range"] = {lo, hi};
        j["cores"] = std::thread::hardware_concurrency();
        j["assemble_seconds"] = tAssemble;
        j["fast"] = {{"seconds", tFast},
                     {"seconds_with_control", tFast + tControl},
                     {"control_seconds", tControl},
                     {"control_frequencies", cidx.size()},
                     {"control_max_rel_diff", controlErr},
                     {"shifts", fast.shifts.size()},
                     {"basis", fast.basis},
                     {"factor_seconds", fast.factorSeconds},
                     {"solve_seconds", fast.solveSeconds},
                     {"nnz_L", fast.nnzFactor},
                     {"ordering", fast.ordering},
                     {"max_error_estimate", fast.maxEstimate},
                     {"tol", tol}};
        j["umfpack"] = {{"seconds_measured", umf.seconds},
                        {"frequencies_timed", umf.idx.size()},
                        {"seconds", umf.fullSeconds},
                        {"extrapolated", umf.idx.size() < static_cast<size_t>(omega.size())},
                        {"max_rel_diff_vs_fast", maxRelDiff(umf.H, umf.idx, fast.H, all)}};
        j["eigen_sparselu"] = {{"seconds_measured", elu.seconds},
                               {"frequencies_timed", elu.idx.size()},
                               {"seconds", elu.fullSeconds},
                               {"extrapolated", elu.idx.size() < static_cast<size_t>(omega.size())},
                               {"max_rel_diff_vs_fast", maxRelDiff(elu.H, elu.idx, fast.H, all)},
                               {"max_rel_diff_vs_umfpack", maxRelDiff(elu.H, elu.idx, umf.H, umf.idx)}};
        j["ratio_sparselu_over_fast"] = elu.fullSeconds / tFast;
        j["ratio_umfpack_over_fast"] = umf.fullSeconds / tFast;
        j["ratio_sparselu_over_fast_with_control"] = elu.fullSeconds / (tFast + tControl);
        j["ratio_umfpack_over_fast_with_control"] = umf.fullSeconds / (tFast + tControl);
        std::cout << j.dump() << std::endl;
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "bench_rheology: error: " << e.what() << std::endl;
        return 1;
    }
}
