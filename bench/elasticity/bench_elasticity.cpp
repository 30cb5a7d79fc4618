// Benchmark of the exact elasticity tensor (issue 3): marginal's route (assembly of the
// extended Hessian, supernodal CHOLMOD with the better of AMD / METIS, all strain
// right-hand sides in one solve, Schur complement C = (K_ee - K_pe^T K_pp^-1 K_pe) / V,
// SPEC 4, thesis 2.23) against the thesis's solver, Eigen's SimplicialLDLT, applied to
// the very same K_pp and K_pe in the same program. Both must give the same C to 1e-10
// (relative to max |C_ij|) or the program fails.
//
// Sub-commands:
//   compare IN   the side-by-side timing (the N = 65536 benchmark), with CHOLMOD's flop
//                counts for AMD and METIS, achieved GFLOP/s and the BLAS actually linked;
//   tile IN      write a k x k periodic tiling of a packing (a valid equilibrium with the
//                same contact structure), the cheap way to build large test systems;
//   moduli IN    time one elasticity computation (what `marginal moduli` does), print
//                one JSON line with G, K, z, floppy, the timings and the peak RSS.
// The moduli of a tiling equal those of its tile exactly (the response of a periodic
// system is periodic with the tile), which `moduli --expect-from TILE` checks.
#include <dlfcn.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <Eigen/SparseCholesky>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <metis.h>
#include <omp.h>

#include "marginal/io/SystemFile.hpp"
#include "marginal/linear/Elasticity.hpp"
#include "marginal/linear/LinearResponse.hpp"

extern "C" {
// OpenBLAS's introspection API (cblas.h of libopenblas); declared here so the program
// also links where the header is not installed.
char* openblas_get_config(void);
char* openblas_get_corename(void);
int openblas_get_num_threads(void);
int openblas_get_parallel(void);
}

namespace {

using namespace marginal;

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Process CPU seconds (all threads): under an oversubscribed machine, CPU time of a
/// single-threaded run is the better estimate of its time on an idle core.
double cpuNow() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double peakRssGiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss in KiB
}

/// The shared object that the dynamic linker resolved a symbol to (which BLAS runs).
std::string libraryOf(const char* symbol) {
    void* f = dlsym(RTLD_DEFAULT, symbol);
    Dl_info info{};
    if (f && dladdr(f, &info) && info.dli_fname) return info.dli_fname;
    return "(unresolved)";
}

nlohmann::json blasInfo() {
    nlohmann::json j;
    j["openblas_config"] = openblas_get_config();
    j["openblas_corename"] = openblas_get_corename();
    j["openblas_threads"] = openblas_get_num_threads();
    j["openblas_parallel"] = openblas_get_parallel();  // 0 sequential, 1 pthreads, 2 OpenMP
    j["dgemm_from"] = libraryOf("dgemm_");
    j["dsyrk_from"] = libraryOf("dsyrk_");
    j["dpotrf_from"] = libraryOf("dpotrf_");
    const char* ct = std::getenv("OPENBLAS_CORETYPE");
    j["OPENBLAS_CORETYPE"] = ct ? ct : "";
    j["omp_max_threads"] = omp_get_max_threads();
    j["cores"] = std::thread::hardware_concurrency();
    return j;
}

Packing<2> readPacking(const std::string& path) {
    auto f = io::read(path);
    MARGINAL_CHECK(f.isPacking(), "{}: expected a packing, found a network", path);
    return f.packing();
}

/// k x k periodic tiling: cell h -> k h, copies of the wrapped positions shifted by the
/// lattice vectors (positions may lie in any image, so each is wrapped first).
Packing<2> tile(const Packing<2>& p, int k) {
    const Index n = p.size();
    Packing<2> t;
    const Mat<2>& h = p.cell.matrix();
    t.cell = Cell<2>(h * static_cast<double>(k));
    t.positions.resize(2, n * k * k);
    t.radii.resize(n * k * k);
    Index q = 0;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
            const Vec<2> shift = h * Vec<2>(a, b);
            for (Index i = 0; i < n; ++i, ++q) {
                t.positions.col(q) = p.cell.wrap(p.positions.col(i)) + shift;
                t.radii[q] = p.radii[i];
            }
        }
    return t;
}

/// A fill-reducing ordering of K_pp computed by METIS on the *node* graph (one vertex per
/// particle, D DOFs each) and expanded to the DOFs (node order, components consecutive).
/// A probe of how much of CHOLMOD's analysis a D-times smaller graph saves: CHOLMOD runs
/// METIS on the scalar DOF graph, whose D x D blocks make it D^2 times denser.
std::vector<int> nodeGraphMetis(const SparseMat& upper, int dim) {
    const SparseMat full = upper.selfadjointView<Eigen::Upper>();
    const idx_t nn = static_cast<idx_t>(full.rows() / dim);
    std::vector<idx_t> xadj(nn + 1, 0), adj;
    for (idx_t v = 0; v < nn; ++v) {
        std::vector<idx_t> nb;
        for (int c = 0; c < dim; ++c)
            for (SparseMat::InnerIterator it(full, v * dim + c); it; ++it) {
                const idx_t w = static_cast<idx_t>(it.row() / dim);
                if (w != v) nb.push_back(w);
            }
        std::sort(nb.begin(), nb.end());
        nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
        adj.insert(adj.end(), nb.begin(), nb.end());
        xadj[v + 1] = static_cast<idx_t>(adj.size());
    }
    std::vector<idx_t> perm(nn), iperm(nn);
    idx_t n = nn;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    MARGINAL_CHECK(METIS_NodeND(&n, xadj.data(), adj.data(), nullptr, options, perm.data(), iperm.data()) == METIS_OK,
                   "METIS_NodeND failed on the node graph");
    std::vector<int> dofPerm;
    dofPerm.reserve(full.rows());
    for (idx_t k = 0; k < nn; ++k)
        for (int c = 0; c < dim; ++c) dofPerm.push_back(static_cast<int>(perm[k] * dim + c));
    return dofPerm;
}

/// The thesis's route on the same matrices: Eigen SimplicialLDLT (AMD ordering) of K_pp,
/// all strain columns solved, Schur complement. Returns the [m, m] Schur complement / V.
struct EigenRun {
    MatX schur;
    double factorSeconds = 0.0, solveSeconds = 0.0;
    double nnzL = 0.0;
};

EigenRun eigenSchur(const HessianBlocks& H) {
    EigenRun r;
    const double t0 = now();
    Eigen::SimplicialLDLT<SparseMat, Eigen::Upper> ldlt;
    ldlt.compute(H.Kpp);
    MARGINAL_CHECK(ldlt.info() == Eigen::Success, "Eigen SimplicialLDLT failed on K_pp");
    const double t1 = now();
    const MatX X = ldlt.solve(H.Kpe);
    r.schur = (H.Kee - H.Kpe.transpose() * X) / H.volume;
    r.factorSeconds = t1 - t0;
    r.solveSeconds = now() - t1;
    r.nnzL = static_cast<double>(ldlt.matrixL().nestedExpression().nonZeros());
    return r;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

int compare(const std::string& in, int repeat, bool json) {
    const Packing<2> p = readPacking(in);
    const double tc = now();
    const auto terms = termsOf(p);
    const double contactSeconds = now() - tc;
    ElasticityOptions opt;
    opt.computeCompliance = false;  // C only: one factorization, as in the Eigen route
    const auto strains = StrainColumns<2>::voigtAndSimpleShear();

    std::vector<double> tm, tmFactor, te, teFactor, teAssemble, cm, ce;
    ElasticityResult<2> res;
    EigenRun er;
    for (int r = 0; r < repeat; ++r) {
        // marginal: the whole C tensor (assembly + CHOLMOD analyze/factorize + solves)
        const double c0 = cpuNow();
        res = elasticity<2>(terms, opt);
        cm.push_back(cpuNow() - c0);
        MARGINAL_CHECK(!res.floppy, "{}: the packing is floppy; no benchmark", in);
        tm.push_back(res.seconds);
        tmFactor.push_back(res.cholesky.analyzeSeconds + res.cholesky.factorSeconds);
        // Eigen: the same assembly, then SimplicialLDLT on the same K_pp
        const double t0 = now(), c1 = cpuNow();
        const auto red = assemble<2>(terms, strains, opt.assemble);
        const double ta = now() - t0;
        er = eigenSchur(red.blocks);
        te.push_back(now() - t0);
        ce.push_back(cpuNow() - c1);
        teFactor.push_back(er.factorSeconds);
        teAssemble.push_back(ta);
    }
    // where CHOLMOD's time goes: each ordering's analysis alone, then the factorization
    nlohmann::json orderings;
    {
        const SparseMat& A = res.hessian.blocks.Kpp;
        // analyze (by `how`), then factorize, each timed in wall and CPU seconds
        auto probe = [&](const char* name, auto&& how) {
            SparseCholesky ch;
            const double w0 = now(), c0 = cpuNow();
            nlohmann::json extra = how(ch);
            const double wa = now() - w0, ca = cpuNow() - c0;
            const double w1 = now(), c1 = cpuNow();
            ch.factorize(A);
            nlohmann::json j = {{"analyze_wall", wa}, {"analyze_cpu", ca}, {"factorize_wall", now() - w1},
                                {"factorize_cpu", cpuNow() - c1}, {"flops", ch.stats().flops},
                                {"nnzL", ch.stats().nnzL}};
            j.update(extra);
            orderings[name] = j;
        };
        // CHOLMOD's orderings on the DOF graph
        for (auto [name, o] : {std::pair{"amd", SparseCholesky::Ordering::Amd},
                               std::pair{"metis", SparseCholesky::Ordering::Metis},
                               std::pair{"best", SparseCholesky::Ordering::Best}})
            probe(name, [&, o = o](SparseCholesky& ch) {
                ch.analyze(A, o);
                return nlohmann::json::object();
            });
        // METIS on the node graph, given to CHOLMOD (CHOLMOD_GIVEN)
        probe("metis_node_graph", [&](SparseCholesky& ch) {
            const double w0 = now(), c0 = cpuNow();
            const auto perm = nodeGraphMetis(A, 2);
            nlohmann::json m = {{"metis_wall", now() - w0}, {"metis_cpu", cpuNow() - c0}};
            ch.analyze(A, perm);
            return m;
        });
        // AMD and the geometric nested dissection (node coordinates) on the node graph
        const auto coords = nodeCoordinates(terms, res.hessian.map);
        for (auto [name, o] : {std::pair{"amd_nodes", SparseCholesky::Ordering::Amd},
                               std::pair{"geometric", SparseCholesky::Ordering::Geometric}})
            probe(name, [&, o = o](SparseCholesky& ch) {
                ch.analyze(A, o, 2, &coords);
                return nlohmann::json::object();
            });
        // CHOLMOD's own OpenMP regions (num_threads(4) in Debian's build) as built against
        // serial, the same analysis factorized alternately, fastest of each kept
        SparseCholesky cf;
        cf.analyze(A, SparseCholesky::Ordering::Amd, 2);
        cf.factorize(A);  // first touch of the factor's memory, not timed
        double asBuilt = 1e300, serial = 1e300;
        for (int r = 0; r < std::max(repeat, 3); ++r)
            for (auto t : {SparseCholesky::CholmodThreads::AsBuilt, SparseCholesky::CholmodThreads::Serial}) {
                cf.setCholmodThreads(t);
                const double f0 = now();
                cf.factorize(A);
                const double f = now() - f0;
                double& best = t == SparseCholesky::CholmodThreads::AsBuilt ? asBuilt : serial;
                best = std::min(best, f);
            }
        orderings["cholmod_openmp"] = {{"as_built_factorize_min", asBuilt}, {"serial_factorize_min", serial},
                                       {"auto_is_serial", SparseCholesky::cholmodRegionsSerial(SparseCholesky::CholmodThreads::Auto)}};
        // the whole C by one factorization of K_pp against the two-way split (SplitSchur.hpp),
        // alternately in this process, medians
        std::vector<double> one, two;
        for (int r = 0; r < std::max(repeat, 3); ++r)
            for (auto sp : {ElasticityOptions::Split::Never, ElasticityOptions::Split::Always}) {
                ElasticityOptions o = opt;
                o.split = sp;
                const auto e = elasticity<2>(terms, o);
                (sp == ElasticityOptions::Split::Never ? one : two).push_back(e.seconds);
            }
        orderings["split"] = {{"one_factorization_median", median(one)}, {"split_median", median(two)},
                              {"threads", omp_get_max_threads()}};
    }
    const MatX Ce = er.schur.topLeftCorner(kVoigt<2>, kVoigt<2>);
    const MatX Cm = res.C;
    const double scale = Cm.cwiseAbs().maxCoeff();
    const double diffC = (0.5 * (Ce + Ce.transpose()) - Cm).cwiseAbs().maxCoeff() / scale;
    const double diffGs = std::abs(er.schur(kVoigt<2>, kVoigt<2>) - res.G_simple_shear) / scale;

    const auto& cs = res.cholesky;
    nlohmann::json j;
    j["input"] = in;
    j["n"] = p.size();
    j["n_dofs"] = res.hessian.blocks.Kpp.rows();
    j["nnz_Kpp_upper"] = res.hessian.blocks.Kpp.nonZeros();
    j["n_rattlers"] = res.nRattlers;
    j["n_contacts"] = res.nContacts;
    j["pressure"] = res.pressure;
    j["z"] = res.z;
    j["G"] = res.G;
    j["K"] = res.K;
    j["repeat"] = repeat;
    j["contact_detection_seconds"] = contactSeconds;
    j["marginal_seconds_min"] = *std::min_element(tm.begin(), tm.end());
    j["marginal_seconds_median"] = median(tm);
    j["marginal_factor_seconds_median"] = median(tmFactor);
    j["cholmod_analyze_seconds"] = cs.analyzeSeconds;
    j["cholmod_factorize_seconds"] = cs.factorSeconds;
    j["eigen_seconds_min"] = *std::min_element(te.begin(), te.end());
    j["eigen_seconds_median"] = median(te);
    j["eigen_factor_seconds_median"] = median(teFactor);
    j["assembly_seconds_median"] = median(teAssemble);
    j["marginal_cpu_seconds_median"] = median(cm);
    j["eigen_cpu_seconds_median"] = median(ce);
    j["ratio_total"] = median(te) / median(tm);
    j["ratio_total_cpu"] = median(ce) / median(cm);
    j["orderings"] = orderings;
    j["ratio_factor"] = median(teFactor) / median(tmFactor);
    j["cholmod_ordering"] = cs.ordering;
    j["schur_route"] = res.schurRoute;
    j["cholmod_flops_amd"] = cs.flopsAmd;
    j["cholmod_flops_metis"] = cs.flopsMetis;
    j["cholmod_flops"] = cs.flops;
    j["cholmod_nnzL"] = cs.nnzL;
    j["eigen_nnzL"] = er.nnzL;
    j["cholmod_gflops_per_s"] = cs.flops / cs.factorSeconds * 1e-9;
    j["max_rel_diff_C"] = diffC;
    j["max_rel_diff_G_simple_shear"] = diffGs;
    j["blas"] = blasInfo();
    j["peak_rss_gib"] = peakRssGiB();
    const bool ok = diffC <= 1e-10 && diffGs <= 1e-10;
    j["equal_C_1e-10"] = ok;
    if (json) {
        std::cout << j.dump() << "\n";
    } else {
        std::cout << fmt::format(
            "packing            {} (N = {}, {} DOFs, {} rattlers, z = {:.4f}, p = {:.4g})\n"
            "cores              {} (OpenMP max threads {}, OpenBLAS threads {})\n"
            "BLAS               {} [core {}]\n"
            "  dgemm_ from      {}\n"
            "  OPENBLAS_CORETYPE '{}'\n"
            "marginal (CHOLMOD) {:.3f} s median of {} (min {:.3f}; analyze {:.3f} + factorize {:.3f})\n"
            "Eigen SimplicialLDLT {:.3f} s median (min {:.3f}; factorize {:.3f}; assembly {:.3f})\n"
            "ratio              {:.1f}x (total), {:.1f}x (factorization only); CPU time {:.3f} s vs {:.3f} s: {:.1f}x\n"
            "CHOLMOD stages     analyze AMD {:.3f} s (cpu {:.3f}), METIS {:.3f} s (cpu {:.3f}), both {:.3f} s (cpu {:.3f}); "
            "factorize after METIS {:.3f} s (cpu {:.3f})\n"
            "probe              METIS on the node graph: analyze {:.3f} s (cpu {:.3f}), flops {:.4g}, nnz(L) {:.4g}\n"
            "CHOLMOD flops      AMD {:.4g}, METIS {:.4g}; used {} ({:.4g} flops, nnz(L) {:.4g}; Eigen nnz(L) {:.4g})\n"
            "probe              node graph: AMD analyze {:.3f} + factorize {:.3f} s ({:.4g} flops); geometric analyze {:.3f} + factorize {:.3f} s ({:.4g} flops)\n"
            "CHOLMOD OpenMP     refactorization (AMD), fastest of {}: regions as built (4 threads) {:.3f} s, serial {:.3f} s: {:.2f}x (used: {})\n"
            "Schur route        {} (alternately, median of {}: one factorization {:.3f} s, split {:.3f} s: {:.2f}x on {} thread(s))\n"
            "achieved           {:.2f} GFLOP/s in the numeric factorization\n"
            "C (marginal)       [{:.10g} {:.10g} {:.10g}; {:.10g} {:.10g}; {:.10g}]\n"
            "max |C_e - C_m| / max|C| = {:.3g} (G_simple_shear {:.3g})  -> {}\n"
            "peak RSS           {:.2f} GiB\n",
            in, p.size(), res.hessian.blocks.Kpp.rows(), res.nRattlers, res.z, res.pressure,
            std::thread::hardware_concurrency(), omp_get_max_threads(), openblas_get_num_threads(),
            openblas_get_config(), openblas_get_corename(), libraryOf("dgemm_"),
            std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "", median(tm), repeat,
            *std::min_element(tm.begin(), tm.end()), cs.analyzeSeconds, cs.factorSeconds, median(te),
            *std::min_element(te.begin(), te.end()), median(teFactor), median(teAssemble),
            median(te) / median(tm), median(teFactor) / median(tmFactor), median(cm), median(ce),
            median(ce) / median(cm), orderings["amd"]["analyze_wall"].get<double>(),
            orderings["amd"]["analyze_cpu"].get<double>(), orderings["metis"]["analyze_wall"].get<double>(),
            orderings["metis"]["analyze_cpu"].get<double>(), orderings["best"]["analyze_wall"].get<double>(),
            orderings["best"]["analyze_cpu"].get<double>(), orderings["metis"]["factorize_wall"].get<double>(),
            orderings["metis"]["factorize_cpu"].get<double>(), orderings["metis_node_graph"]["analyze_wall"].get<double>(),
            orderings["metis_node_graph"]["analyze_cpu"].get<double>(),
            orderings["metis_node_graph"]["flops"].get<double>(), orderings["metis_node_graph"]["nnzL"].get<double>(),
            cs.flopsAmd, cs.flopsMetis,
            cs.ordering, cs.flops, cs.nnzL, er.nnzL, orderings["amd_nodes"]["analyze_wall"].get<double>(),
            orderings["amd_nodes"]["factorize_wall"].get<double>(), orderings["amd_nodes"]["flops"].get<double>(),
            orderings["geometric"]["analyze_wall"].get<double>(), orderings["geometric"]["factorize_wall"].get<double>(),
            orderings["geometric"]["flops"].get<double>(), std::max(repeat, 3),
            orderings["cholmod_openmp"]["as_built_factorize_min"].get<double>(),
            orderings["cholmod_openmp"]["serial_factorize_min"].get<double>(),
            orderings["cholmod_openmp"]["as_built_factorize_min"].get<double>() /
                orderings["cholmod_openmp"]["serial_factorize_min"].get<double>(),
            orderings["cholmod_openmp"]["auto_is_serial"].get<bool>() ? "serial" : "as built",
            res.schurRoute, std::max(repeat, 3), orderings["split"]["one_factorization_median"].get<double>(),
            orderings["split"]["split_median"].get<double>(),
            orderings["split"]["one_factorization_median"].get<double>() / orderings["split"]["split_median"].get<double>(),
            orderings["split"]["threads"].get<int>(), cs.flops / cs.factorSeconds * 1e-9, Cm(0, 0), Cm(0, 1),
            Cm(0, 2), Cm(1, 1), Cm(1, 2), Cm(2, 2), diffC, diffGs, ok ? "EQUAL" : "MISMATCH", peakRssGiB());
    }
    if (!ok) {
        std::cerr << fmt::format("bench_elasticity: C differs between CHOLMOD and SimplicialLDLT by {:.3g} > 1e-10\n",
                                 std::max(diffC, diffGs));
        return 1;
    }
    return 0;
}

int moduli(const std::string& in, int k, bool compliance, const std::string& expectFrom) {
    const double t0 = now();
    Packing<2> p = readPacking(in);
    if (k > 1) p = tile(p, k);
    const double tr = now();
    const auto terms = termsOf(p);
    const double tt = now();
    ElasticityOptions opt;
    opt.computeCompliance = compliance;
    const auto res = elasticity<2>(terms, opt);
    const double te = now();
    nlohmann::json j;
    j["input"] = in;
    j["tile"] = k;
    j["n"] = p.size();
    j["n_dofs"] = res.hessian.blocks.Kpp.rows();
    j["floppy"] = res.floppy;
    j["n_zero_modes"] = res.nZeroModes;
    j["G"] = res.G;
    j["K"] = res.K;
    j["G_simple_shear"] = res.G_simple_shear;
    j["z"] = res.z;
    j["pressure"] = res.pressure;
    j["n_rattlers"] = res.nRattlers;
    j["n_contacts"] = res.nContacts;
    j["compliance"] = compliance;
    j["compliance_residual"] = res.complianceResidual;
    j["read_and_tile_seconds"] = tr - t0;
    j["contact_detection_seconds"] = tt - tr;
    j["elasticity_seconds"] = res.seconds;
    j["factor_seconds"] = res.factorSeconds;
    j["cholmod_ordering"] = res.cholesky.ordering;
    j["cholmod_flops_amd"] = res.cholesky.flopsAmd;
    j["cholmod_flops_metis"] = res.cholesky.flopsMetis;
    j["cholmod_flops"] = res.cholesky.flops;
    j["cholmod_nnzL"] = res.cholesky.nnzL;
    j["cholmod_gflops_per_s"] =
        res.cholesky.factorSeconds > 0 ? res.cholesky.flops / res.cholesky.factorSeconds * 1e-9 : 0.0;
    j["total_seconds"] = te - t0;
    j["peak_rss_gib"] = peakRssGiB();
    int status = res.floppy ? 4 : 0;
    if (!expectFrom.empty() && !res.floppy) {
        // the tile's own moduli: a periodic tiling has exactly the same C
        ElasticityOptions ro;
        ro.computeCompliance = false;
        const auto ref = elasticity<2>(termsOf(readPacking(expectFrom)), ro);
        const double scale = ref.C.cwiseAbs().maxCoeff();
        const double d = (ref.C - res.C).cwiseAbs().maxCoeff() / scale;
        j["max_rel_diff_C_vs_tile"] = d;
        if (!(d <= 1e-8)) status = 1;
    }
    std::cout << j.dump() << "\n";
    return status;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Benchmark of the exact elasticity tensor: marginal (CHOLMOD) vs Eigen SimplicialLDLT"};
    app.require_subcommand(1);
    std::string in, out, expect;
    int repeat = 3, k = 1;
    bool json = false, compliance = false;
    auto* cmp = app.add_subcommand("compare", "time C by CHOLMOD and by Eigen SimplicialLDLT on the same K_pp");
    cmp->add_option("input", in, "packing (.h5 or text)")->required();
    cmp->add_option("--repeat", repeat, "repetitions of each route (median reported)")->capture_default_str();
    cmp->add_flag("--json", json, "print one JSON object");
    auto* til = app.add_subcommand("tile", "write a k x k periodic tiling of a packing");
    til->add_option("input", in, "packing (.h5 or text)")->required();
    til->add_option("--k", k, "tiles along each lattice vector")->required()->check(CLI::PositiveNumber);
    til->add_option("-o,--output", out, "output file")->required();
    auto* mod = app.add_subcommand("moduli", "time one elasticity computation, print one JSON line");
    mod->add_option("input", in, "packing (.h5 or text)")->required();
    mod->add_option("--tile", k, "tile the packing k x k in memory first (default 1: as read)")->capture_default_str();
    mod->add_flag("--compliance", compliance, "also the stress-control route (second factorization), as `marginal moduli`");
    mod->add_option("--expect-from", expect, "tile file: check C equals the tile's C to 1e-8");
    CLI11_PARSE(app, argc, argv);
    try {
        if (*cmp) return compare(in, repeat, json);
        if (*til) {
            io::SystemFile f;
            f.system = tile(readPacking(in), k);
            f.parameters = {{"protocol", "tile"}, {"source", in}, {"k", k}};
            io::write(out, f);
            return 0;
        }
        if (*mod) return moduli(in, k, compliance, expect);
    } catch (const std::exception& e) {
        std::cerr << "bench_elasticity: " << e.what() << "\n";
        return 1;
    }
    return 2;
}
