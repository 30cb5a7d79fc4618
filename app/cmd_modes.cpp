// `marginal modes`: normal modes, densities of states, couplings to shear, sum rules and
// Grueneisen parameters of one system, or ensemble averages over many (SPEC 5; the physics
// lives in include/marginal/modes/, this file parses, calls and prints).
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "Cli.hpp"
#include "marginal/Version.hpp"
#include "marginal/modes/Gruneisen.hpp"
#include "marginal/modes/NormalModes.hpp"
#include "marginal/modes/Spectrum.hpp"

namespace marginal::cli {

namespace {

using nlohmann::json;

struct ModesArgs {
    std::vector<std::string> inputs;
    bool noPrestress = false;
    bool json = false;
    Index bins = 50;
    std::string binScale = "log";
    double omegaMin = 0.0, omegaMax = 0.0;
    bool vectors = false;
    std::string out;
    std::string method = "auto";
    Index denseMax = ModesOptions{}.denseMaxDofs;
    std::string driver = "syevd";
    bool noExtended = false;
    bool noGruneisen = false;
    double gruneisenCheck = 0.0;
    Index k = 20;
    double sigma = 0.0;
    Index lanczosSteps = 400;
    Index inverseSteps = ModesOptions{}.inverseSteps;
    Index slqInverseSteps = ModesOptions{}.slqInverseSteps;
    std::string reorth = "auto";
    Index slqVectors = 10;
    Index slqSteps = 300;
    long seed = 1;
    bool average = false;
};

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json vecJson(const VecX& v) { return v.size() ? toJson(v) : json::array(); }

double relDiff(double a, double b) { return std::abs(a - b) / std::abs(b); }

ModesOptions modesOptions(const ModesArgs& a) {
    ModesOptions o;
    o.prestress = !a.noPrestress;
    o.method = a.method == "dense" ? ModesMethod::Dense : a.method == "lanczos" ? ModesMethod::Lanczos : ModesMethod::Auto;
    o.denseMaxDofs = a.denseMax;
    o.driver = a.driver == "syevr" ? DenseDriver::Syevr : DenseDriver::Syevd;
    o.extended = !a.noExtended;
    o.gruneisen = !a.noGruneisen;
    o.keepVectors = a.vectors;
    o.lowest.k = a.k;
    o.lowest.sigma = a.sigma;
    o.measureSteps = a.lanczosSteps;
    o.inverseSteps = a.inverseSteps;
    o.slqInverseSteps = a.slqInverseSteps;
    o.measureReorth = a.reorth == "auto" ? -1 : a.reorth == "full" ? 1 : 0;
    o.slq.vectors = a.slqVectors;
    o.slq.steps = a.slqSteps;
    o.slq.seed = static_cast<std::uint64_t>(a.seed);
    o.slq.reorthogonalize = a.reorth == "full";
    return o;
}

VecX edgesFor(const ModesArgs& a, double lo, double hi) {
    const double l = a.omegaMin > 0.0 ? a.omegaMin : lo;
    const double h = a.omegaMax > 0.0 ? a.omegaMax : hi;
    return binEdges(l, h, a.bins, a.binScale == "linear" ? BinScale::Linear : BinScale::Log);
}

json estimateJson(const BinnedEstimate& e, const VecX& edges, bool exact) {
    json j;
    j["edges"] = toJson(edges);
    j["density"] = toJson(e.density);
    if (!exact) {
        j["error"] = toJson(e.error);
        j["stochastic_error"] = toJson(e.stochasticError);
        j["convergence_error"] = toJson(e.convergenceError);
        j["quadrature_bound"] = toJson(e.quadratureBound);
        j["resolution"] = e.resolution;
        j["resolved"] = e.resolved;
        j["nodes_per_bin"] = toJson(e.nodesPerBin);
        j["source"] = e.source;
    }
    return j;
}

json routesJson(const ModulusRoutes& r, bool extended) {
    json j;
    j["affine"] = num(r.affine);
    j["from_modes"] = num(r.fromModes);
    j["from_modes_bounds"] = {num(r.fromModesLower), num(r.fromModesUpper)};
    if (extended) j["from_extended_modes"] = num(r.fromExtendedModes);
    j["direct"] = num(r.direct);
    j["rel_err_modes"] = num(relDiff(r.fromModes, r.direct));
    if (extended) j["rel_err_extended"] = num(relDiff(r.fromExtendedModes, r.direct));
    return j;
}

// The report of one system (vectors excluded).
json report(const std::string& input, const io::SystemFile& f, const ModesAnalysis<2>& a, const ModesArgs& args,
            const VecX& edges) {
    json r;
    r["input"] = input;
    r["kind"] = f.isPacking() ? "packing" : "network";
    r["method"] = a.method;
    r["prestress"] = a.prestress;
    r["n"] = a.nNodes;
    r["n_active"] = a.nActive;
    r["n_rattlers"] = a.nRattlers;
    r["n_contacts"] = a.nContacts;
    r["n_dofs"] = a.nDofs;
    r["n_modes"] = a.nModes;
    r["n_listed"] = a.omega.size();
    r["n_translations_dropped"] = a.nTranslations;
    r["n_zero_modes"] = a.nZeroModes;
    r["n_negative"] = a.nNegative;
    r["floppy"] = a.floppy;
    r["dropped_eigenvalues"] = vecJson(a.droppedEigenvalues);
    r["volume"] = a.volume;
    r["omega"] = vecJson(a.omega);
    const bool has = a.couplings.rows() > 0;
    r["lambda_shear"] = has ? toJson(VecX(a.couplings.col(0))) : json::array();
    r["lambda_pure_shear"] = has ? toJson(VecX(a.couplings.col(1))) : json::array();
    r["lambda_volumetric"] = has ? toJson(VecX(a.couplings.col(2))) : json::array();
    r["participation"] = vecJson(a.participation);
    r["normal_fraction"] = vecJson(a.normalFraction);
    r["transverse_fraction"] = vecJson((1.0 - a.normalFraction.array()).matrix());
    r["gruneisen"] = vecJson(a.gruneisen);
    r["gruneisen_affine"] = vecJson(a.gruneisenAffine);
    r["omega_range"] = {num(a.omegaMin), num(a.omegaMax)};
    if (edges.size() > 1) {
        const SpectralCurves c = spectralCurves(a, edges);
        r["dos"] = estimateJson(c.dos, edges, a.exactMeasures);
        r["dos"]["scale"] = args.binScale;
        r["dos"]["normalization"] = "per unit omega; sum(density * width) = fraction of the modes inside the bins";
        if (a.exactMeasures) {
            const VecX counts = binMass({a.omega, VecX::Ones(a.omega.size())}, edges);
            r["dos"]["counts"] = toJson(counts);
        }
        r["dlambda2"] = estimateJson(c.dlambda2, edges, a.exactMeasures);
        r["dlambda2"]["normalization"] =
            "D(omega) <Lambda^2>(omega) = (1/M) sum_n Lambda_n^2 delta(omega - omega_n) binned per unit omega, "
            "Lambda_n = v_n . K_p,gamma (simple shear); G_affine - G = (M/V) int dlambda2 / omega^2";
    }
    if (!a.exactMeasures && a.dlambda2Run.steps() > 0 && a.nModes > 0) {
        // the D Lambda^2 measure itself: the Gauss rule of the Lanczos run from K_p,gamma
        const Quadrature q = gaussQuadrature(a.dlambda2Run);
        r["dlambda2_quadrature"] = {
            {"lambda", toJson(q.nodes)},
            {"omega", toJson(VecX(q.nodes.cwiseMax(0.0).cwiseSqrt()))},
            {"weights", toJson(VecX(q.weights / static_cast<double>(a.nModes)))},
            {"steps", a.dlambda2Run.steps()},
            {"normalization", "Gauss nodes lambda = omega^2 and weights of (1/M) sum_n Lambda_n^2 delta(lambda - "
                              "lambda_n); the weights sum to |K_p,gamma|^2 / M"}};
    }
    r["G_affine"] = num(a.G.affine);
    r["G_from_modes"] = num(a.G.fromModes);
    r["G_extended_modes"] = num(a.G.fromExtendedModes);
    r["G_direct"] = num(a.G.direct);
    r["G_pure_shear_from_modes"] = num(a.Gpure.fromModes);
    r["G_pure_shear_direct"] = num(a.Gpure.direct);
    r["K_from_modes"] = num(a.K.fromModes);
    r["K_direct"] = num(a.K.direct);
    r["sum_rules"] = {{"simple_shear", routesJson(a.G, a.method == "dense")},
                      {"pure_shear", routesJson(a.Gpure, false)},
                      {"bulk", routesJson(a.K, false)},
                      {"note", "simple_shear: G = d sigma_xy / d gamma; pure_shear: (C11 + C22 - 2 C12)/4; "
                               "bulk: sum of C_ab (a, b <= D) / D^2; direct = Schur complement (CHOLMOD)"}};
    r["residual"] = a.maxResidual;
    r["orthonormality"] = a.method == "dense" && a.nDofs > 4096 ? json(nullptr) : json(a.orthonormality);
    r["memory"] = {{"dense_bytes", a.denseBytes},
                   {"lanczos_bytes", a.lanczosBytes},
                   {"peak_rss_bytes", peakResidentBytes()}};
    r["timings"] = {{"eigen", a.eigenSeconds},     {"extended", a.extendedSeconds},
                    {"lowest_modes", a.lowestSeconds}, {"dlambda2_lanczos", a.measureSeconds},
                    {"dos_slq", a.dosSeconds},     {"direct", a.directSeconds},
                    {"dlambda2_lanczos_inverse", a.measureInverseSeconds},
                    {"dos_slq_inverse", a.dosInverseSeconds}};
    if (a.method == "dense") {
        r["driver"] = a.driver;
    } else {
        r["lanczos"] = {{"k", args.k},
                        {"sigma", args.sigma},
                        {"restarts", a.lowest.restarts},
                        {"solves", a.lowest.operations},
                        {"residual", a.lowest.maxResidual},
                        {"measure_steps", a.measureStepsDone},
                        {"reorthogonalized", a.measureReorthogonalized},
                        {"slq_vectors", args.slqVectors},
                        {"slq_steps", args.slqSteps},
                        {"slq_matvecs", a.slqMatvecs},
                        {"inverse_steps", args.inverseSteps},
                        {"slq_inverse_steps", args.slqInverseSteps},
                        {"slq_solves", a.slqSolves},
                        {"seed", args.seed}};
    }
    return r;
}

std::string fmtBytes(double b) { return fmt::format("{:.1f} MB", b / 1048576.0); }

std::string human(const json& r) {
    std::string s;
    auto line = [&](const std::string& k, const std::string& v) { s += fmt::format("  {:<16} {}\n", k, v); };
    const auto g = [&](const char* key) { return r[key].is_null() ? std::string("-") : fmt::format("{:.12g}", r[key].get<double>()); };
    line("input", r["input"].get<std::string>());
    line("system", fmt::format("{} of {} nodes, {} active ({} rattlers), {} contacts", r["kind"].get<std::string>(),
                               r["n"].get<long>(), r["n_active"].get<long>(), r["n_rattlers"].get<long>(),
                               r["n_contacts"].get<long>()));
    line("modes", fmt::format("{} non-zero of {} DOFs ({} listed); {} translations dropped; {} zero modes; {} "
                              "negative{}",
                              r["n_modes"].get<long>(), r["n_dofs"].get<long>(), r["n_listed"].get<long>(),
                              r["n_translations_dropped"].get<long>(), r["n_zero_modes"].get<long>(),
                              r["n_negative"].get<long>(), r["floppy"].get<bool>() ? "  -> FLOPPY" : ""));
    line("method", r["method"].get<std::string>() + (r.contains("driver") ? " (" + r["driver"].get<std::string>() + ")" : "") +
                       (r["prestress"].get<bool>() ? ", with pre-stress" : ", without pre-stress"));
    if (!r["omega_range"][0].is_null())
        line("omega range", fmt::format("{:.6g} .. {:.6g}", r["omega_range"][0].get<double>(),
                                        r["omega_range"][1].get<double>()));
    line("G (simple)", fmt::format("affine {}  from modes {}  extended {}  direct {}", g("G_affine"), g("G_from_modes"),
                                   g("G_extended_modes"), g("G_direct")));
    const auto& ss = r["sum_rules"]["simple_shear"];
    if (!ss["rel_err_modes"].is_null())
        line("sum rules", fmt::format("|modes - direct| / direct = {:.2e}{}", ss["rel_err_modes"].get<double>(),
                                      ss.contains("rel_err_extended") && !ss["rel_err_extended"].is_null()
                                          ? fmt::format(", |extended - direct| / direct = {:.2e}",
                                                        ss["rel_err_extended"].get<double>())
                                          : ""));
    if (r["method"] == "lanczos" && !ss["from_modes_bounds"][0].is_null())
        line("G bracket", fmt::format("[{:.12g}, {:.12g}] (Gauss-Radau, Gauss)", ss["from_modes_bounds"][0].get<double>(),
                                      ss["from_modes_bounds"][1].get<double>()));
    line("G (pure shear)", fmt::format("from modes {}  direct {}", g("G_pure_shear_from_modes"), g("G_pure_shear_direct")));
    line("K (bulk)", fmt::format("from modes {}  direct {}", g("K_from_modes"), g("K_direct")));
    line("residual", fmt::format("{:.3e}", r["residual"].get<double>()));
    line("memory", fmt::format("dense {}, Lanczos {}, peak RSS {}", fmtBytes(r["memory"]["dense_bytes"].get<double>()),
                               fmtBytes(r["memory"]["lanczos_bytes"].get<double>()),
                               fmtBytes(r["memory"]["peak_rss_bytes"].get<double>())));
    if (r.contains("gruneisen_check"))
        line("Grueneisen check", fmt::format("{} of {} modes, max rel. error {:.2e} (h = {})",
                                             r["gruneisen_check"]["n_checked"].get<long>(),
                                             r["gruneisen_check"]["n_modes"].get<long>(),
                                             r["gruneisen_check"]["max_rel_error"].get<double>(),
                                             r["gruneisen_check"]["step"].get<double>()));
    const auto& t = r["timings"];
    if (r["method"] == "dense")
        line("time", fmt::format("eigen {:.3f} s, extended {:.3f} s, direct {:.3f} s", t["eigen"].get<double>(),
                                 t["extended"].get<double>(), t["direct"].get<double>()));
    else
        line("time", fmt::format("lowest modes {:.3f} s, D Lambda^2 {:.3f} + {:.3f} s (K, K^+), DOS {:.3f} + {:.3f} s "
                                 "(K, K^+), direct {:.3f} s",
                                 t["lowest_modes"].get<double>(), t["dlambda2_lanczos"].get<double>(),
                                 t["dlambda2_lanczos_inverse"].get<double>(), t["dos_slq"].get<double>(),
                                 t["dos_slq_inverse"].get<double>(), t["direct"].get<double>()));
    line("seconds", fmt::format("{:.3f}", r["seconds"].get<double>()));
    return s;
}

// HDF5 output: the report as a JSON string dataset plus the arrays as datasets.
void writeDataset(hid_t file, const std::string& name, const double* data, std::vector<hsize_t> dims) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    const hid_t ds = H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    const herr_t st = ds >= 0 ? H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : -1;
    if (ds >= 0) H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
    MARGINAL_CHECK(st >= 0, "HDF5: failed to write dataset {}", name);
}

void writeString(hid_t file, const std::string& name, const std::string& text) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, text.size() + 1);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    const hid_t ds = H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    const herr_t st = ds >= 0 ? H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.c_str()) : -1;
    if (ds >= 0) H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Tclose(type);
    MARGINAL_CHECK(st >= 0, "HDF5: failed to write dataset {}", name);
}

void writeOutput(const std::string& path, const json& rep, const ModesAnalysis<2>& a) {
    std::vector<double> nodes(a.activeNodes.begin(), a.activeNodes.end());
    if (!io::isHdf5Path(path)) {
        json full = rep;
        full["nodes"] = nodes;
        if (a.vectors.size()) full["vectors"] = toJson(MatX(a.vectors.transpose()));
        io::writeFileAtomic(path, full.dump() + "\n");
        return;
    }
    io::writeAtomic(path, [&](const std::filesystem::path& tmp) {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
        H5Pset_obj_track_times(fcpl, 0);
        const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
        H5Pclose(fcpl);
        MARGINAL_CHECK(file >= 0, "cannot create HDF5 file {}", path);
        try {
            writeString(file, "report_json", rep.dump());
            const auto put = [&](const std::string& name, const VecX& v) {
                if (v.size()) writeDataset(file, name, v.data(), {static_cast<hsize_t>(v.size())});
            };
            put("omega", a.omega);
            if (a.couplings.rows()) {
                put("lambda_shear", a.couplings.col(0));
                put("lambda_pure_shear", a.couplings.col(1));
                put("lambda_volumetric", a.couplings.col(2));
            }
            put("participation", a.participation);
            put("normal_fraction", a.normalFraction);
            put("gruneisen", a.gruneisen);
            if (!nodes.empty()) writeDataset(file, "nodes", nodes.data(), {nodes.size()});
            if (a.vectors.size()) {
                // [k, n]: row-major on disk = column-major [n, k] in memory
                writeDataset(file, "vectors", a.vectors.data(),
                             {static_cast<hsize_t>(a.vectors.cols()), static_cast<hsize_t>(a.vectors.rows())});
            }
        } catch (...) {
            H5Fclose(file);
            throw;
        }
        MARGINAL_CHECK(H5Fclose(file) >= 0, "HDF5: failed to close {}", path);
    });
}

InteractionTerms<2> termsOfFile(const io::SystemFile& f) {
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}

// --vectors without -o: the eigenvectors go next to the input, IN with its extension
// replaced by ".modes.h5" (packing.h5 -> packing.modes.h5).
std::string defaultVectorsOutput(const std::string& input) {
    return std::filesystem::path(input).replace_extension(".modes.h5").string();
}

int runOne(ModesArgs args) {
    const double t0 = now();
    const std::string& in = args.inputs.front();
    if (args.vectors && args.out.empty()) args.out = defaultVectorsOutput(in);
    const auto f = io::read(in);
    const auto terms = termsOfFile(f);
    const auto a = analyzeModes<2>(terms, modesOptions(args));
    VecX edges;
    if (a.omega.size() && a.omegaMax > a.omegaMin) edges = edgesFor(args, a.omegaMin, a.omegaMax);
    json r = report(in, f, a, args, edges);
    if (args.gruneisenCheck > 0.0 && !a.floppy) {
        GruneisenCheckOptions go;
        go.step = args.gruneisenCheck;
        const auto c = checkGruneisenFiniteStrain<2>(terms, !args.noPrestress, go);
        r["gruneisen_check"] = {{"step", go.step},
                                {"n_checked", c.checked.size()},
                                {"n_modes", c.exact.size()},
                                {"max_rel_error", c.maxRelError},
                                {"max_force", c.maxForce},
                                {"newton_steps", c.newtonSteps},
                                {"relaxed", go.relaxed}};
    }
    r["parameters"] = {{"code_version", kVersion}, {"bins", args.bins}, {"bin_scale", args.binScale},
                       {"zero_tol", ModesOptions{}.zeroTol}};
    r["seconds"] = now() - t0;
    if (!args.out.empty()) {
        writeOutput(args.out, r, a);
        r["output"] = args.out;
    }
    emit(r, args.json, human(r) + (args.out.empty() ? "" : fmt::format("  {:<16} {}\n", "written", args.out)));
    return a.floppy ? kFloppy : kOk;
}

int runAverage(const ModesArgs& args) {
    const double t0 = now();
    std::vector<ModesAnalysis<2>> all;
    json files = json::array();
    Index floppy = 0;
    const ModesOptions opt = modesOptions(args);
    for (const auto& in : args.inputs) {
        const auto f = io::read(in);
        auto a = analyzeModes<2>(termsOfFile(f), opt);
        files.push_back({{"input", in},
                         {"n_active", a.nActive},
                         {"n_modes", a.nModes},
                         {"floppy", a.floppy},
                         {"G_from_modes", num(a.G.fromModes)},
                         {"G_direct", num(a.G.direct)},
                         {"omega_range", {num(a.omegaMin), num(a.omegaMax)}},
                         {"seconds", a.seconds}});
        if (stderrIsTerminal()) std::cerr << fmt::format("\rmodes --average: {} / {}", files.size(), args.inputs.size());
        if (a.floppy) {
            ++floppy;
            continue;
        }
        a.vectors.resize(0, 0);
        all.push_back(std::move(a));
    }
    if (stderrIsTerminal()) std::cerr << "\r" << std::string(60, ' ') << "\r";
    json r;
    r["n_files"] = args.inputs.size();
    r["n_averaged"] = all.size();
    r["n_floppy"] = floppy;
    r["files"] = files;
    r["prestress"] = !args.noPrestress;
    if (!all.empty()) {
        double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
        for (const auto& a : all) {
            lo = std::min(lo, a.omegaMin);
            hi = std::max(hi, a.omegaMax);
        }
        const VecX edges = edgesFor(args, lo, hi);
        std::vector<VecX> dos, dl2, dosErr, dl2Err;
        std::vector<VecX> G(3);
        for (auto& g : G) g.resize(static_cast<Index>(all.size()));
        for (size_t i = 0; i < all.size(); ++i) {
            const auto c = spectralCurves(all[i], edges);
            dos.push_back(c.dos.density);
            dl2.push_back(c.dlambda2.density);
            dosErr.push_back(c.dos.error);
            dl2Err.push_back(c.dlambda2.error);
            G[0][static_cast<Index>(i)] = all[i].G.fromModes;
            G[1][static_cast<Index>(i)] = all[i].G.direct;
            G[2][static_cast<Index>(i)] = all[i].G.affine;
        }
        const auto curve = [&](const std::vector<VecX>& s, const std::vector<VecX>& err) {
            const SampleMean m = sampleMean(s);
            json j = {{"edges", toJson(edges)}, {"density", toJson(m.mean)}, {"stderr", toJson(m.stderr_)}};
            if (!all.front().exactMeasures) j["mean_estimate_error"] = toJson(sampleMean(err).mean);
            return j;
        };
        r["dos"] = curve(dos, dosErr);
        r["dos"]["scale"] = args.binScale;
        r["dlambda2"] = curve(dl2, dl2Err);
        const auto scalar = [&](const VecX& v) {
            const double mean = v.mean();
            const double se = v.size() > 1 ? std::sqrt((v.array() - mean).square().sum() / (v.size() - 1) / v.size()) : 0.0;
            return json{{"mean", num(mean)}, {"stderr", num(se)}};
        };
        r["G_from_modes"] = scalar(G[0]);
        r["G_direct"] = scalar(G[1]);
        r["G_affine"] = scalar(G[2]);
    }
    r["seconds"] = now() - t0;
    std::string h = fmt::format("  {:<16} {} files, {} averaged, {} floppy\n", "ensemble", args.inputs.size(),
                                all.size(), floppy);
    if (r.contains("G_direct"))
        h += fmt::format("  {:<16} from modes {:.10g} +- {:.2g}, direct {:.10g} +- {:.2g}\n", "G",
                         r["G_from_modes"]["mean"].get<double>(), r["G_from_modes"]["stderr"].get<double>(),
                         r["G_direct"]["mean"].get<double>(), r["G_direct"]["stderr"].get<double>());
    h += fmt::format("  {:<16} {:.3f}\n", "seconds", r["seconds"].get<double>());
    if (!args.out.empty()) {
        io::writeFileAtomic(args.out, r.dump() + "\n");
        r["output"] = args.out;
        h += fmt::format("  {:<16} {}\n", "written", args.out);
    }
    emit(r, args.json, h);
    return all.empty() ? kFloppy : kOk;
}

}  // namespace

void addModes(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "modes",
        "Normal modes of a packing or network (unit masses, rattlers and the 2 rigid translations excluded):\n"
        "frequencies omega_n, coupling Lambda_n = v_n . K_p,gamma to simple (and pure) shear, the density of\n"
        "states and D Lambda^2 on log bins, participation ratios, normal/transverse contact motion, Grueneisen\n"
        "parameters, and the two sum rules that rebuild the shear modulus from the modes (compared with the\n"
        "Schur complement). Dense LAPACK up to --dense-max DOFs, else shift-invert Lanczos for the lowest --k\n"
        "modes plus Lanczos quadrature for D Lambda^2 and the DOS. Several inputs with --average: ensemble\n"
        "means with standard errors on common bins. Exit status 4 if the system is floppy.\n"
        "Example: marginal modes packing.h5 --json;  marginal modes s1.h5 s2.h5 s3.h5 --average --json");
    auto a = std::make_shared<ModesArgs>();
    sub->add_option("inputs", a->inputs, "packing(s) or network(s) (.h5 or text)")->required();
    sub->add_flag("--no-prestress", a->noPrestress,
                  "replace every contact by an unstressed spring at its current length (only k n n^T)");
    sub->add_flag("--json", a->json, "print one JSON object instead of the summary");
    sub->add_option("--bins", a->bins, "number of frequency bins of the DOS and D Lambda^2")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--bin-scale", a->binScale, "log: equal bins in ln omega; linear: equal bins in omega")
        ->capture_default_str()->check(CLI::IsMember({"log", "linear"}));
    sub->add_option("--omega-min", a->omegaMin,
                    "lower edge of the bins [sqrt(k/m)] (default: the lowest mode frequency)");
    sub->add_option("--omega-max", a->omegaMax,
                    "upper edge of the bins [sqrt(k/m)] (default: the highest mode frequency)");
    sub->add_flag("--vectors", a->vectors,
                  "write the eigenvectors [modes, D N_active] (dimensionless, unit norm) to the output file: -o OUT, "
                  "default IN with its extension replaced by .modes.h5");
    sub->add_option("-o,--output", a->out,
                    "output file: .h5/.hdf5 = HDF5 datasets (omega, lambda_shear, ..., vectors, nodes, report_json), "
                    "else the JSON report (with vectors and nodes); default: none (with --vectors: IN.modes.h5)");
    sub->add_option("--method", a->method, "auto | dense | lanczos (auto: dense up to --dense-max DOFs)")
        ->capture_default_str()->check(CLI::IsMember({"auto", "dense", "lanczos"}));
    sub->add_option("--dense-max", a->denseMax, "auto: largest number of DOFs (2 N_active) for the dense path")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--driver", a->driver, "dense LAPACK driver: syevd (divide and conquer) | syevr (MRRR)")
        ->capture_default_str()->check(CLI::IsMember({"syevd", "syevr"}));
    sub->add_flag("--no-extended", a->noExtended,
                  "dense: skip the second sum rule (eigen-decomposition of the extended Hessian on (u, gamma))");
    sub->add_flag("--no-gruneisen", a->noGruneisen, "skip the Grueneisen parameters");
    sub->add_option("--gruneisen-check", a->gruneisenCheck,
                    "also check the Grueneisen parameters against finite volumetric strain steps +-H (dense; "
                    "e.g. 1e-6); 0 = off")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--k", a->k, "lanczos: number of lowest modes by shift-invert Lanczos")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--sigma", a->sigma,
                    "lanczos: shift of the shift-invert (<= 0 [k/m]); 0 = exact pseudo-inverse via a pinned "
                    "factorization")
        ->capture_default_str();
    sub->add_option("--lanczos-steps", a->lanczosSteps, "lanczos: Lanczos steps of the D Lambda^2 measure")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--inverse-steps", a->inverseSteps,
                    "lanczos: Lanczos steps on K^+ from K_p,gamma (low-frequency D Lambda^2; 0 = off)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--slq-inverse-steps", a->slqInverseSteps,
                    "lanczos: SLQ steps on K^+ per random vector (low-frequency DOS; 0 = off)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--reorth", a->reorth,
                    "lanczos: reorthogonalization of the Lanczos bases: auto (the D Lambda^2 runs on K and K^+: "
                    "full when n * steps <= 1e7; SLQ on K: none; SLQ on K^+: full when n * steps <= 1e7 and "
                    "n * steps * vectors <= 5e7 doubles) | full (all runs) | none (no run)")
        ->capture_default_str()->check(CLI::IsMember({"auto", "full", "none"}));
    sub->add_option("--slq-vectors", a->slqVectors, "lanczos: random vectors of the stochastic Lanczos DOS")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--slq-steps", a->slqSteps, "lanczos: Lanczos steps per random vector")
        ->capture_default_str()->check(CLI::Range(2, 100000));
    sub->add_option("--seed", a->seed, "lanczos: seed of the random vectors")->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    sub->add_flag("--average", a->average,
                  "ensemble average over all inputs: DOS and D Lambda^2 on common bins with standard errors");
    cmds.push_back({sub, [=]() {
        const ModesArgs& args = *a;
        const auto usage = [](const std::string& msg) {
            std::cerr << "marginal modes: " << msg << " (see marginal modes --help)" << std::endl;
            return static_cast<int>(kUsage);
        };
        if (args.sigma > 0.0) return usage(fmt::format("--sigma must be <= 0 (got {})", args.sigma));
        if (args.omegaMin < 0.0 || args.omegaMax < 0.0) return usage("--omega-min / --omega-max must be positive");
        if (args.omegaMax > 0.0 && args.omegaMax <= args.omegaMin)
            return usage(fmt::format("--omega-max ({}) must exceed --omega-min ({})", args.omegaMax, args.omegaMin));
        if (args.inputs.size() > 1 && !args.average)
            return usage(fmt::format("{} inputs given: use one input, or several with --average", args.inputs.size()));
        if (args.average && args.vectors) return usage("--vectors is for a single input (not with --average)");
        return args.average ? runAverage(args) : runOne(args);
    }});
}

}  // namespace marginal::cli
