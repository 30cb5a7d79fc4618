// Verbs of the linear area (registered from main.cpp; docs/cli-linear.md):
//   marginal moduli IN [--no-prestress] [--json] [-o FIELDS]   elasticity tensor, compliance
//   marginal hessian IN -o DIR [--no-prestress]                 the factored matrices, MatrixMarket
//   marginal network pd IN -o OUT                               packing-derived network
//   marginal network rc IN --z Z [--seed S] -o OUT              biased random cutting
// No physics here: the library computes, this file parses, prints and writes.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include <hdf5.h>

#include "Cli.hpp"
#include "marginal/Version.hpp"
#include "marginal/linear/Elasticity.hpp"
#include "marginal/protocols/Networks.hpp"

namespace marginal::cli {

namespace {

namespace fs = std::filesystem;

InteractionTerms<2> termsOfFile(const io::SystemFile& f) {
    return f.isPacking() ? termsOf(f.packing()) : termsOf(f.network());
}

nlohmann::json choleskyJson(const CholeskyStats& s) {
    return {{"ordering", s.ordering},
            {"ordering_graph", s.blockSize > 1 ? fmt::format("nodes ({0} x {0} blocks)", s.blockSize) : "dofs"},
            {"method", s.method},
            {"flops", s.flops},
            {"flops_amd", s.flopsAmd},
            {"flops_metis", s.flopsMetis},
            {"flops_geometric", s.flopsGeometric},
            {"nnz_L", s.nnzL},
            {"nnz_L_amd", s.lnzAmd},
            {"nnz_L_metis", s.lnzMetis},
            {"nnz_L_geometric", s.lnzGeometric},
            {"analyze_seconds", s.analyzeSeconds},
            {"factor_seconds", s.factorSeconds},
            {"gflops_per_second", s.factorSeconds > 0 ? s.flops / s.factorSeconds * 1e-9 : 0.0}};
}

nlohmann::json numberOrNull(bool have, double v) { return have ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json matrixOrNull(bool have, const MatX& m) { return have ? toJson(m) : nlohmann::json(nullptr); }

// ---------------------------------------------------------------- fields file

// Non-affine displacement fields [N, D] per unit strain, next to the system they belong
// to. HDF5 layout (plain datasets, h5py-readable):
//   /            attrs format = "marginal-fields", format_version = 1, kind, prestress,
//                code_version, moduli (the JSON report without fields)
//   /cell [D, D], /positions [N, D], /rattler [N] (1 = rattler, zero displacement)
//   /nonaffine/<strain> [N, D] for strain in e_xx, e_yy, 2e_xy, gamma
// Any other extension: a text table, one line per node.
void writeDoubles(hid_t loc, const std::string& name, const double* data, std::vector<hsize_t> dims) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    const hid_t ds = H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    const herr_t st = ds >= 0 ? H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : -1;
    if (ds >= 0) H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
    MARGINAL_CHECK(st >= 0, "HDF5: cannot write dataset {}", name);
}

void writeStringAttr(hid_t loc, const std::string& name, const std::string& value) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, value.size() + 1);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t st = attr >= 0 ? H5Awrite(attr, type, value.c_str()) : -1;
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    MARGINAL_CHECK(st >= 0, "HDF5: cannot write attribute {}", name);
}

void writeFields(const std::string& path, const io::SystemFile& f, const ElasticityResult<2>& r,
                 const nlohmann::json& report) {
    const Cell<2>& cell = f.isPacking() ? f.packing().cell : f.network().cell;
    const Points<2>& x = f.isPacking() ? f.packing().positions : f.network().positions;
    const Index n = x.cols();
    std::vector<double> rattler(n);
    for (Index i = 0; i < n; ++i) rattler[i] = r.hessian.rattler[i] ? 1.0 : 0.0;
    if (io::isHdf5Path(path)) {
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        io::writeAtomic(path, [&](const fs::path& tmp) {
            const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
            H5Pset_obj_track_times(fcpl, 0);
            const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
            H5Pclose(fcpl);
            MARGINAL_CHECK(file >= 0, "cannot create HDF5 file {}", path);
            try {
                writeStringAttr(file, "format", "marginal-fields");
                writeStringAttr(file, "format_version", "1");
                writeStringAttr(file, "kind", f.isPacking() ? "packing" : "network");
                writeStringAttr(file, "prestress", r.prestress ? "true" : "false");
                writeStringAttr(file, "code_version", std::string(kVersion));
                writeStringAttr(file, "moduli", report.dump());
                const Eigen::Matrix<double, 2, 2, Eigen::RowMajor> h = cell.matrix();
                writeDoubles(file, "cell", h.data(), {2, 2});
                writeDoubles(file, "positions", x.data(), {static_cast<hsize_t>(n), 2});
                writeDoubles(file, "rattler", rattler.data(), {static_cast<hsize_t>(n)});
                const hid_t g = H5Gcreate2(file, "nonaffine", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                MARGINAL_CHECK(g >= 0, "HDF5: cannot create group nonaffine");
                for (std::size_t a = 0; a < r.nonAffineFields.size(); ++a)
                    writeDoubles(g, r.strainNames[a], r.nonAffineFields[a].data(), {static_cast<hsize_t>(n), 2});
                H5Gclose(g);
            } catch (...) {
                H5Fclose(file);
                throw;
            }
            MARGINAL_CHECK(H5Fclose(file) >= 0, "HDF5: cannot close {}", path);
        });
        return;
    }
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out),
                   "# marginal-fields 1: non-affine displacement per unit strain ({} pre-stress)\n"
                   "# columns: node x y rattler",
                   r.prestress ? "with" : "without");
    for (const auto& s : r.strainNames) fmt::format_to(std::back_inserter(out), " u[{0}]_x u[{0}]_y", s);
    fmt::format_to(std::back_inserter(out), "\n");
    for (Index i = 0; i < n; ++i) {
        fmt::format_to(std::back_inserter(out), "{} {:.17g} {:.17g} {}", i, x(0, i), x(1, i), int(rattler[i]));
        for (const auto& fld : r.nonAffineFields)
            fmt::format_to(std::back_inserter(out), " {:.17g} {:.17g}", fld(0, i), fld(1, i));
        fmt::format_to(std::back_inserter(out), "\n");
    }
    io::writeFileAtomic(path, fmt::to_string(out));
}

// ---------------------------------------------------------------- moduli

std::string fmtMatrix(const MatX& m, const std::string& indent) {
    std::string s;
    for (Index i = 0; i < m.rows(); ++i) {
        s += indent + "[";
        for (Index j = 0; j < m.cols(); ++j) s += fmt::format("{}{:>16.9e}", j ? ", " : "", m(i, j));
        s += "]\n";
    }
    return s;
}

nlohmann::json modulusReport(const io::SystemFile& f, const ElasticityResult<2>& r) {
    const bool ok = !r.floppy;
    nlohmann::json j;
    j["kind"] = f.isPacking() ? "packing" : "network";
    j["n"] = r.nNodes;
    j["n_rattlers"] = r.nRattlers;
    j["n_contacts"] = r.nContacts;
    j["z"] = r.z;
    j["pressure"] = r.pressure;
    j["stress"] = toJson(r.stress);
    j["stress_voigt"] = {r.stress(0, 0), r.stress(1, 1), r.stress(0, 1)};
    j["volume"] = r.volume;
    j["prestress"] = r.prestress;
    j["floppy"] = r.floppy;
    j["n_zero_modes"] = r.nZeroModes;
    j["n_negative_modes"] = r.nNegativeModes;
    j["zero_modes_complete"] = r.zeroModesComplete;
    j["zero_mode_method"] = r.floppy ? nlohmann::json(r.zeroModeMethod) : nlohmann::json(nullptr);
    j["strain_order"] = {"e_xx", "e_yy", "2e_xy"};
    j["C"] = matrixOrNull(ok, r.C);
    j["C_affine"] = matrixOrNull(ok, r.C_affine);
    j["C_eigenvalues"] = ok ? toJson(r.C_eigenvalues) : nlohmann::json(nullptr);
    j["C_min_eigenvalue"] = numberOrNull(ok, r.C_minEigenvalue);
    j["stable"] = ok && r.stable;
    j["S"] = matrixOrNull(ok && r.hasCompliance, r.S);
    j["compliance_residual"] = numberOrNull(ok && r.hasCompliance, r.complianceResidual);
    j["compliance_note"] = r.complianceNote;
    j["K"] = numberOrNull(ok, r.K);
    j["G"] = numberOrNull(ok, r.G);
    j["Gd"] = numberOrNull(ok, ok ? 0.5 * (r.C(0, 0) - r.C(0, 1)) : 0.0);
    j["G_simple_shear"] = numberOrNull(ok, r.G_simple_shear);
    j["G_simple_shear_affine"] = numberOrNull(ok, r.G_simple_shear_affine);
    j["K_affine"] = numberOrNull(ok, ok ? 0.5 * (r.C_affine(0, 0) + r.C_affine(0, 1)) : 0.0);
    j["G_affine"] = numberOrNull(ok, ok ? r.C_affine(2, 2) : 0.0);
    j["n_dofs"] = r.hessian.blocks.Kpp.rows();
    j["nnz_K_pp"] = r.hessian.blocks.Kpp.nonZeros();
    j["cholesky"] = choleskyJson(r.cholesky);
    j["schur_route"] = r.schurRoute;
    j["split_separator_nodes"] = r.splitSeparatorNodes;
    j["compliance_cholesky"] = r.hasCompliance ? choleskyJson(r.complianceCholesky) : nlohmann::json(nullptr);
    j["seconds"] = r.seconds;
    j["assemble_seconds"] = r.assembleSeconds;
    j["factor_seconds"] = r.factorSeconds;
    j["solve_seconds"] = r.solveSeconds;
    j["compliance_seconds"] = r.complianceSeconds;
    return j;
}

std::string modulusHuman(const nlohmann::json& j, const ElasticityResult<2>& r) {
    std::string s;
    auto line = [&](const std::string& k, const std::string& v) { s += fmt::format("  {:<16} {}\n", k, v); };
    line("system", fmt::format("{} of {} {}", j["kind"].get<std::string>(), r.nNodes,
                               j["kind"] == "packing" ? "particles" : "nodes"));
    line("z", fmt::format("{:.6f}  ({} contacts, {} rattlers excluded)", r.z, r.nContacts, r.nRattlers));
    line("pressure", fmt::format("{:.8e}", r.pressure));
    line("stress (Voigt)", fmt::format("[{:.6e}, {:.6e}, {:.6e}]", r.stress(0, 0), r.stress(1, 1), r.stress(0, 1)));
    line("pre-stress", r.prestress ? "yes (full Hessian)" : "no (each contact a spring at its current length)");
    if (r.floppy) {
        line("FLOPPY", fmt::format("K_pp is singular or indefinite: {}{} zero modes, {} negative modes ({})",
                                   r.zeroModesComplete ? "" : "at least ", r.nZeroModes, r.nNegativeModes,
                                   r.zeroModeMethod));
        line("moduli", "none (the linear response of a floppy system is undefined)");
    } else {
        s += "  C (Voigt e_xx, e_yy, 2e_xy)\n" + fmtMatrix(r.C, "    ");
        s += "  C_affine (Born)\n" + fmtMatrix(r.C_affine, "    ");
        line("K", fmt::format("{:.12e}", r.K));
        line("G = C33", fmt::format("{:.12e}", r.G));
        line("G_simple_shear", fmt::format("{:.12e}", r.G_simple_shear));
        line("eig(C)", fmt::format("[{:.6e}, {:.6e}, {:.6e}]{}", r.C_eigenvalues[0], r.C_eigenvalues[1],
                                   r.C_eigenvalues[2], r.stable ? "" : "  NOT positive definite: unstable"));
        if (r.hasCompliance) {
            s += "  S (compliance, stress control)\n" + fmtMatrix(r.S, "    ");
            line("||S C - 1||", fmt::format("{:.3e}", r.complianceResidual));
        } else if (!r.complianceNote.empty()) {
            line("S", r.complianceNote);
        }
    }
    std::string tried = fmt::format("AMD {:.3g}", r.cholesky.flopsAmd);
    if (r.cholesky.flopsMetis > 0) tried += fmt::format(", METIS {:.3g}", r.cholesky.flopsMetis);
    if (r.cholesky.flopsGeometric > 0) tried += fmt::format(", geometric {:.3g}", r.cholesky.flopsGeometric);
    line("K_pp", fmt::format("{} DOFs, nnz(L) {:.4g}, {} ordering ({:.3g} flop; {})", r.hessian.blocks.Kpp.rows(),
                             r.cholesky.nnzL, r.cholesky.ordering, r.cholesky.flops, tried));
    if (!r.schurRoute.empty()) line("Schur route", r.schurRoute);
    line("seconds", fmt::format("{:.3f} (factor {:.3f})", r.seconds, r.factorSeconds));
    return s;
}

void addModuli(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "moduli",
        "Exact linear elasticity of a packing or network (SPEC 1, 4): the Voigt elasticity tensor C\n"
        "(strains e_xx, e_yy, 2 e_xy; Schur complement of the extended Hessian), the Born term, the\n"
        "compliance S from stress control with ||S C - 1||, K, G, the simple-shear modulus. Rattlers\n"
        "are removed. Units: k/d^(D-2) (k = 1, d = 1). Exit status 4 if the system is floppy (K_pp\n"
        "singular or indefinite): the report is still printed, with floppy = true and no moduli.\n"
        "Example: marginal moduli packing.h5 --json");
    auto in = std::make_shared<std::string>();
    auto noPrestress = std::make_shared<bool>(false);
    auto json = std::make_shared<bool>(false);
    auto out = std::make_shared<std::string>();
    auto noCompliance = std::make_shared<bool>(false);
    auto ordering = std::make_shared<std::string>("best");
    auto denseLimit = std::make_shared<long>(1000);
    sub->add_option("input", *in, "packing or network (.h5 or text)")->required();
    sub->add_flag("--no-prestress", *noPrestress,
                  "drop the pre-stress: every contact/bond a spring at its current length (default: full Hessian)");
    sub->add_flag("--json", *json, "print one JSON object instead of the summary");
    sub->add_option("-o,--output", *out,
                    "also write the non-affine displacement fields per unit strain [d] (.h5: HDF5, else text)");
    sub->add_flag("--no-compliance", *noCompliance, "skip the stress-control route (S, ||S C - 1||)");
    sub->add_option("--ordering", *ordering,
                    "fill-reducing ordering of K_pp, on the node graph: best (AMD; if its factor needs more than\n"
                    "1e10 flops, also the geometric nested dissection, and the one with fewer flops is kept), amd,\n"
                    "metis, geometric (nested dissection from the positions). With best, on 2-3 threads and\n"
                    "at least 20000 DOFs, the two halves of a split K_pp are factored at once instead (exact;\n"
                    "schur_route in --json says which route ran)")
        ->capture_default_str()->check(CLI::IsMember({"best", "amd", "metis", "geometric"}));
    sub->add_option("--dense-limit", *denseLimit,
                    "floppy systems: count zero modes densely up to this many DOFs, beyond by shift-invert Lanczos")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    cmds.push_back({sub, [=]() {
        const auto f = io::read(*in);
        ElasticityOptions opt;
        opt.assemble.prestress = !*noPrestress;
        opt.computeCompliance = !*noCompliance;
        opt.keepNonAffine = !out->empty();
        opt.ordering = *ordering == "amd"         ? SparseCholesky::Ordering::Amd
                       : *ordering == "metis"     ? SparseCholesky::Ordering::Metis
                       : *ordering == "geometric" ? SparseCholesky::Ordering::Geometric
                                                  : SparseCholesky::Ordering::Best;
        opt.zeroModes.denseLimit = *denseLimit;
        const auto r = elasticity<2>(termsOfFile(f), opt);
        auto report = modulusReport(f, r);
        report["input"] = *in;
        std::string human = modulusHuman(report, r);
        if (!out->empty()) {
            if (r.floppy) {
                report["fields_output"] = nullptr;
                human += fmt::format("  {:<16} {}\n", "fields", "not written (floppy: no non-affine response)");
            } else {
                writeFields(*out, f, r, report);
                report["fields_output"] = *out;
                human += fmt::format("  {:<16} {}\n", "written", *out);
            }
        }
        emit(report, *json, human);
        return r.floppy ? kFloppy : kOk;
    }});
}

// ---------------------------------------------------------------- hessian

// MatrixMarket (NIST): K_pp as 'coordinate real symmetric' (lower triangle entries,
// i >= j, 1-based, which is the transpose of our stored upper triangle); dense blocks as
// 'array real general' (column-major). 17 significant digits: exact round trip.
std::string mtxSymmetric(const SparseMat& upper) {
    fmt::memory_buffer b;
    fmt::format_to(std::back_inserter(b),
                   "%%MatrixMarket matrix coordinate real symmetric\n"
                   "% K_pp of marginal (lower triangle; the matrix is symmetric)\n{} {} {}\n",
                   upper.rows(), upper.cols(), upper.nonZeros());
    for (int c = 0; c < upper.outerSize(); ++c)
        for (SparseMat::InnerIterator it(upper, c); it; ++it)
            fmt::format_to(std::back_inserter(b), "{} {} {:.17g}\n", it.col() + 1, it.row() + 1, it.value());
    return fmt::to_string(b);
}

std::string mtxArray(const MatX& m, const std::string& comment) {
    fmt::memory_buffer b;
    fmt::format_to(std::back_inserter(b), "%%MatrixMarket matrix array real general\n% {}\n{} {}\n", comment, m.rows(),
                   m.cols());
    for (Index j = 0; j < m.cols(); ++j)
        for (Index i = 0; i < m.rows(); ++i) fmt::format_to(std::back_inserter(b), "{:.17g}\n", m(i, j));
    return fmt::to_string(b);
}

// Write the files into a fresh directory next to `dir`, then move it into place (an
// existing directory is replaced only once the new one is complete).
void writeDirectoryAtomic(const fs::path& dir, const std::vector<std::pair<std::string, std::string>>& files) {
    const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
    MARGINAL_CHECK(fs::is_directory(parent), "cannot write {}: directory {} does not exist", dir.string(),
                   parent.string());
    MARGINAL_CHECK(!fs::exists(dir) || fs::is_directory(dir), "cannot write {}: it exists and is not a directory",
                   dir.string());
    const std::string base = dir.filename().string();
    const fs::path tmp = parent / fmt::format(".{}.tmp{}", base, ::getpid());
    const fs::path old = parent / fmt::format(".{}.old{}", base, ::getpid());
    std::error_code ec;
    fs::remove_all(tmp, ec);
    try {
        fs::create_directory(tmp);
        for (const auto& [name, text] : files) {
            std::ofstream o(tmp / name, std::ios::binary);
            o << text;
            o.close();
            MARGINAL_CHECK(o.good(), "cannot write {}", (dir / name).string());
        }
        if (fs::exists(dir)) fs::rename(dir, old);
        fs::rename(tmp, dir);
    } catch (...) {
        fs::remove_all(tmp, ec);
        if (fs::exists(old) && !fs::exists(dir)) fs::rename(old, dir, ec);
        throw;
    }
    fs::remove_all(old, ec);
}

void addHessian(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "hessian",
        "Write the matrices that `marginal moduli` factors (rattlers removed, first non-rattler pinned), so\n"
        "that C = (K_ee - K_pe^T K_pp^-1 K_pe) / V: K_pp.mtx (n x n, MatrixMarket coordinate real symmetric,\n"
        "lower triangle), K_pe.mtx (n x 3, array; columns e_xx, e_yy, 2 e_xy), K_ee.mtx (3 x 3, array),\n"
        "volume.txt (V [d^2]), dofs.txt (node and component of every row) and info.json. Units: k = 1, d = 1.\n"
        "Example: marginal hessian packing.h5 -o hessian/");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto noPrestress = std::make_shared<bool>(false);
    auto json = std::make_shared<bool>(false);
    sub->add_option("input", *in, "packing or network (.h5 or text)")->required();
    sub->add_option("-o,--output", *out, "output directory (created, or replaced once complete)")->required();
    sub->add_flag("--no-prestress", *noPrestress,
                  "each contact a spring at its current length (default: full Hessian)");
    sub->add_flag("--json", *json, "print one JSON object instead of the summary");
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const auto f = io::read(*in);
        AssembleOptions ao;
        ao.prestress = !*noPrestress;
        const auto R = assemble<2>(termsOfFile(f), StrainColumns<2>::voigt(), ao);
        const auto& H = R.blocks;
        std::string dofs = "# row node component (0 = x, 1 = y); 0-based rows of K_pp and K_pe\n";
        for (Index i = 0; i < static_cast<Index>(R.map.dof.size()); ++i)
            if (R.map.dof[i] >= 0)
                for (int a = 0; a < 2; ++a) dofs += fmt::format("{} {} {}\n", R.map.dof[i] + a, i, a);
        nlohmann::json report = summaryJson(f);
        report["input"] = *in;
        report["output"] = *out;
        report["prestress"] = ao.prestress;
        report["n_dofs"] = H.Kpp.rows();
        report["nnz_upper"] = H.Kpp.nonZeros();
        report["pinned"] = R.pinned;
        report["n_rattlers"] = R.nRattlers;
        report["n_contacts"] = R.nContacts;
        report["volume"] = H.volume;
        report["strain_order"] = {"e_xx", "e_yy", "2e_xy"};
        report["K_pp_format"] = "MatrixMarket coordinate real symmetric (lower triangle stored)";
        report["files"] = {"K_pp.mtx", "K_pe.mtx", "K_ee.mtx", "volume.txt", "dofs.txt", "info.json"};
        std::vector<std::pair<std::string, std::string>> files = {
            {"K_pp.mtx", mtxSymmetric(H.Kpp)},
            {"K_pe.mtx", mtxArray(H.Kpe, "K_pe of marginal: columns e_xx, e_yy, 2 e_xy (Voigt)")},
            {"K_ee.mtx", mtxArray(H.Kee, "K_ee of marginal: rows/columns e_xx, e_yy, 2 e_xy (Voigt)")},
            {"volume.txt", fmt::format("{:.17g}\n", H.volume)},
            {"dofs.txt", dofs},
        };
        report["seconds"] = now() - t0;
        files.push_back({"info.json", report.dump(1) + "\n"});
        writeDirectoryAtomic(*out, files);
        emit(report, *json,
             humanSummary(report) + fmt::format("  {:<14} {} ({} DOFs, {} stored entries of K_pp)\n", "written", *out,
                                                H.Kpp.rows(), H.Kpp.nonZeros()));
        return kOk;
    }});
}

// ---------------------------------------------------------------- network

int writeNetwork(const std::string& path, Network<2> net, nlohmann::json parameters, nlohmann::json extra,
                 bool json, double t0) {
    io::SystemFile out;
    out.system = std::move(net);
    parameters["code_version"] = kVersion;
    out.parameters = parameters;
    auto report = summaryJson(out);
    for (auto it = extra.begin(); it != extra.end(); ++it) report[it.key()] = it.value();
    report["seconds"] = now() - t0;
    out.results = report;
    io::write(path, out);
    report["output"] = path;
    std::string human = humanSummary(report);
    for (auto it = extra.begin(); it != extra.end(); ++it)
        human += fmt::format("  {:<14} {}\n", it.key(), it.value().dump());
    emit(report, json, human + fmt::format("  {:<14} {}\n", "written", path));
    return kOk;
}

void addNetwork(CLI::App& app, std::vector<Command>& cmds) {
    auto* net = app.add_subcommand("network",
                                   "Build spring networks (SPEC 2.2): `network pd` (packing-derived) and `network rc`\n"
                                   "(biased random cutting). Run `marginal network pd --help` etc.");
    net->require_subcommand(1);

    auto* pd = net->add_subcommand(
        "pd",
        "Packing-derived network: one node per non-rattler, one bond per contact (explicit periodic image\n"
        "offsets), rest length = current contact length, stiffness = contact stiffness k = 1: unstressed.\n"
        "Example: marginal network pd packing.h5 -o pd.h5");
    auto pin = std::make_shared<std::string>();
    auto pout = std::make_shared<std::string>();
    auto pkappa = std::make_shared<double>(0.0);
    auto pjson = std::make_shared<bool>(false);
    pd->add_option("input", *pin, "packing (.h5 or text)")->required();
    pd->add_option("-o,--output", *pout, "output network (.h5: HDF5, else the FORMATS.md text format)")->required();
    pd->add_option("--kappa", *pkappa,
                   "bending stiffness [k d^2]: add angle springs at rest between angularly adjacent bonds (0 = none)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    pd->add_flag("--json", *pjson, "print one JSON object instead of the summary");
    cmds.push_back({pd, [=]() {
        const double t0 = now();
        const auto f = io::read(*pin);
        MARGINAL_CHECK(f.isPacking(), "{}: `network pd` needs a packing (this file holds a network)", *pin);
        auto n = pdNetwork(f.packing());
        const Index angles = *pkappa > 0 ? addBendingAngles(n, *pkappa) : 0;
        const Index removed = f.packing().size() - n.size();
        return writeNetwork(*pout, std::move(n), {{"protocol", "network pd"}, {"input", *pin}, {"kappa", *pkappa}},
                            {{"source_rattlers_removed", removed}, {"angles_added", angles}}, *pjson, t0);
    }});

    auto* rc = net->add_subcommand(
        "rc",
        "Randomly cut network (SPEC 2.2): from a packing (its PD network is made first) or a network, remove\n"
        "bonds one at a time, always one with the largest z_i + z_j (ties broken at random with --seed),\n"
        "never leaving a node with fewer than 3 bonds (unless --allow-low), until z <= Z.\n"
        "Example: marginal network rc packing-p1e-1.h5 --z 4.4 --seed 3 -o rc.h5");
    auto rin = std::make_shared<std::string>();
    auto rout = std::make_shared<std::string>();
    auto z = std::make_shared<double>(0.0);
    auto seed = std::make_shared<long>(1);
    auto allowLow = std::make_shared<bool>(false);
    auto rkappa = std::make_shared<double>(0.0);
    auto rjson = std::make_shared<bool>(false);
    rc->add_option("input", *rin,
                   "packing or network (.h5 or text); a strongly compressed packing (p = 0.1 gives z ~ 5.5) "
                   "reaches any z between 4 and its own")
        ->required();
    rc->add_option("--z", *z, "target coordination z = 2 N_bonds / N_nodes (dimensionless)")->required();
    rc->add_option("--seed", *seed, "random seed of the tie breaking (Rng stream 2)")->capture_default_str();
    rc->add_flag("--allow-low", *allowLow, "allow nodes with fewer than D + 1 = 3 bonds (they become rattlers)");
    rc->add_option("--kappa", *rkappa,
                   "bending stiffness [k d^2]: after cutting, add angle springs at rest between angularly adjacent "
                   "bonds (0 = none)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    rc->add_option("-o,--output", *rout, "output network (.h5: HDF5, else the FORMATS.md text format)")->required();
    rc->add_flag("--json", *rjson, "print one JSON object instead of the summary");
    cmds.push_back({rc, [=]() {
        const double t0 = now();
        MARGINAL_CHECK(*seed >= 0, "--seed must be >= 0 (got {})", *seed);
        MARGINAL_CHECK(*z > 0.0 && std::isfinite(*z), "--z must be positive (got {})", *z);
        const auto f = io::read(*rin);
        Network<2> n = f.isPacking() ? pdNetwork(f.packing()) : f.network();
        n.resolveImages();
        CutOptions co;
        co.targetZ = *z;
        co.seed = static_cast<std::uint64_t>(*seed);
        co.allowLow = *allowLow;
        MARGINAL_CHECK(co.targetZ <= 2.0 * n.bonds.size() / std::max<Index>(1, n.size()) + 1e-12,
                       "--z {} is above the input's z = {:.6f}: cutting only lowers z", *z,
                       2.0 * n.bonds.size() / std::max<Index>(1, n.size()));
        const auto rep = cutNetwork(n, co);
        const Index angles = *rkappa > 0 ? addBendingAngles(n, *rkappa) : 0;
        return writeNetwork(*rout, std::move(n),
                            {{"protocol", "network rc"}, {"input", *rin}, {"z_target", *z}, {"seed", *seed},
                             {"allow_low", *allowLow}, {"kappa", *rkappa}},
                            {{"z_initial", rep.zInitial}, {"z_final", rep.zFinal}, {"bonds_removed", rep.removed},
                             {"nodes_below_minimum", rep.nodesBelow}, {"angles_added", angles}},
                            *rjson, t0);
    }});
}

}  // namespace

void addLinear(CLI::App& app, std::vector<Command>& cmds) {
    addModuli(app, cmds);
    addHessian(app, cmds);
    addNetwork(app, cmds);
}

}  // namespace marginal::cli
