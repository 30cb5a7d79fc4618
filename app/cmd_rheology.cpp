// Verbs of the rheology area (registered from main.cpp): `rheology` (G*(omega)),
// `damping` (export K, B for others to check), `relaxation` (spectrum and creep) and
// `correlation` (spatial structure of the motion). Parsing and printing only; the
// physics is in include/marginal/rheology/.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "Cli.hpp"
#include "marginal/Version.hpp"
#include "marginal/linear/InteractionTerms.hpp"
#include "marginal/rheology/Rheology.hpp"

namespace marginal::cli {

namespace {

struct DampingArgs {
    std::string input;
    std::string law = "contact";
    double beta = 1.0;
    double etaF = 1.0;
    double tau1 = 1.0;
    bool noPrestress = false;
    bool noRotations = false;
    bool json = false;
};

void addDampingOptions(CLI::App* sub, DampingArgs& a) {
    sub->add_option("input", a.input, "input packing or network (.h5 or text)")->required();
    sub->add_option("--damping", a.law,
                    "damping law: 'contact' = linear contact damping on the relative velocity at each contact "
                    "(thesis 6.5), 'stokes' = drag on each particle's velocity relative to the affine flow plus "
                    "the fluid term (6.7, 6.8)")
        ->required()
        ->check(CLI::IsMember({"contact", "stokes"}));
    sub->add_option("--beta", a.beta,
                    "contact damping: sliding / normal damping ratio beta >= 0 (1 = balanced, 0 = normal only)")
        ->capture_default_str();
    sub->add_option("--eta-f", a.etaF, "Stokes drag: fluid viscosity eta_F >= 0 [k tau1 / d^2]")->capture_default_str();
    sub->add_option("--tau1", a.tau1, "microscopic time tau1 > 0: damping coefficient k tau1 [tau1 units]")
        ->capture_default_str();
    sub->add_flag("--no-prestress", a.noPrestress,
                  "replace each contact by a spring at its current length (only the k n n^T term of K)");
    sub->add_flag("--no-rotations", a.noRotations,
                  "contact damping: damp the relative velocity of the centres (no particle rotations)");
    sub->add_flag("--json", a.json, "print the report as one JSON object instead of the summary");
}

struct Loaded {
    io::SystemFile file;
    DampedSystem<2> system;
};

Loaded load(const DampingArgs& a) {
    Loaded l;
    l.file = io::read(a.input);
    DampingOptions o;
    o.law = a.law == "stokes" ? DampingLawKind::Stokes : DampingLawKind::Contact;
    o.beta = a.beta;
    o.etaF = a.etaF;
    o.tau1 = a.tau1;
    o.prestress = !a.noPrestress;
    o.rotations = !a.noRotations;
    if (l.file.isPacking()) {
        const auto terms = termsOf(l.file.packing());
        l.system = buildDampedSystem<2>(terms, l.file.packing().positions, o);
    } else {
        const auto terms = termsOf(l.file.network());
        l.system = buildDampedSystem<2>(terms, l.file.network().positions, o);
    }
    MARGINAL_CHECK(l.system.nU > 0, "{}: no particles left after removing rattlers (not jammed)", a.input);
    return l;
}

// The limits, or exit status 4 with one line when K restricted to the translations is
// singular or indefinite: a floppy or unstable system has no linear viscoelastic response.
struct Rigidity {
    ModulusLimits limits;
    bool rigid = true;
};

Rigidity rigidity(const std::string& verb, const Loaded& l, const DampingArgs& a) {
    Rigidity r{modulusLimits(l.system), true};
    if (!r.limits.rigid) {
        r.rigid = false;
        std::cerr << fmt::format("marginal {}: error: {}: the stiffness matrix on the {} translational degrees of "
                                 "freedom (rattlers removed, uniform translations fixed) is singular or indefinite: the "
                                 "system is floppy or unstable and G*(omega) is undefined (see `marginal moduli {}`)\n",
                                 verb, a.input, l.system.nU, a.input);
    }
    return r;
}

nlohmann::json systemJson(const Loaded& l, const DampingArgs& a) {
    const auto& s = l.system;
    nlohmann::json j;
    j["input"] = a.input;
    j["kind"] = l.file.isPacking() ? "packing" : "network";
    j["n"] = s.nNodes;
    j["n_rattlers"] = s.nRattlers;
    j["n_contacts"] = s.nContacts;
    j["n_dofs"] = s.nDofs;
    j["volume"] = s.volume;
    j["law"] = s.lawName();
    j["beta"] = s.options.law == DampingLawKind::Contact ? a.beta : 0.0;
    j["eta_f"] = s.options.law == DampingLawKind::Stokes ? a.etaF : 0.0;
    j["tau1"] = a.tau1;
    j["prestress"] = !a.noPrestress;
    j["rotations"] = s.nTheta > 0;
    j["code_version"] = kVersion;
    return j;
}

// "MIN:MAX:COUNT" -> log-spaced frequencies
VecX parseSweep(const std::string& spec, const std::string& option) {
    std::vector<std::string> parts;
    std::stringstream ss(spec);
    std::string item;
    while (std::getline(ss, item, ':')) parts.push_back(item);
    MARGINAL_CHECK(parts.size() == 3, "{} {}: expected MIN:MAX:COUNT, e.g. 1e-8:1e2:100", option, spec);
    double lo = 0.0, hi = 0.0;
    long count = 0;
    try {
        size_t p0 = 0, p1 = 0, p2 = 0;
        lo = std::stod(parts[0], &p0);
        hi = std::stod(parts[1], &p1);
        count = std::stol(parts[2], &p2);
        MARGINAL_CHECK(p0 == parts[0].size() && p1 == parts[1].size() && p2 == parts[2].size(), "trailing text");
    } catch (const std::exception&) {
        throw Error(fmt::format("{} {}: expected numbers MIN:MAX:COUNT, e.g. 1e-8:1e2:100", option, spec));
    }
    MARGINAL_CHECK(lo > 0.0 && hi >= lo, "{} {}: need 0 < MIN <= MAX", option, spec);
    MARGINAL_CHECK(count >= 1 && count <= 1000000, "{} {}: COUNT must be in 1..1000000", option, spec);
    MARGINAL_CHECK(count == 1 || hi > lo, "{} {}: COUNT > 1 needs MAX > MIN", option, spec);
    return logSpaced(lo, hi, count);
}

std::vector<double> toVector(const VecX& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::string fmtRow(double a, double b, double c, double d) {
    return fmt::format("  {:>12.4e} {:>14.6e} {:>14.6e} {:>10.4e}\n", a, b, c, d);
}

void writeReport(const std::string& path, const nlohmann::json& report) {
    if (path.empty()) return;
    io::writeFileAtomic(path, report.dump(1) + "\n");
}

void addRheologyVerb(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "rheology",
        "Complex shear modulus G*(omega) = G' + i G'' of a damped packing or network (thesis 2.6, ch. 6):\n"
        "(K + i omega B) Q* = V dsigma e_gamma, G* = dsigma / gamma*. Also the static modulus, the dynamic\n"
        "viscosity eta0 = lim G''/omega and the high-frequency limits. Units: k = d = tau1 = 1 (G in k, omega\n"
        "in 1/tau1, eta in k tau1). Exit status 3 if the fast method or the equivalent damping does not\n"
        "converge, 4 if the system is floppy or unstable (K on the translations not positive definite).\n"
        "Example: marginal rheology packing.h5 --damping contact --beta 1 --json");
    auto a = std::make_shared<DampingArgs>();
    addDampingOptions(sub, *a);
    auto sweep = std::make_shared<std::string>("1e-8:1e2:100");
    auto method = std::make_shared<std::string>("fast");
    auto alpha = std::make_shared<double>(1.0);
    auto amplitude = std::make_shared<double>(1e-6);
    auto tol = std::make_shared<double>(1e-8);
    auto moments = std::make_shared<int>(2);
    auto controls = std::make_shared<int>(3);
    auto splitRatio = std::make_shared<double>(10.0);
    auto out = std::make_shared<std::string>();
    sub->add_option("--omega", *sweep,
                    "frequencies MIN:MAX:COUNT, log-spaced angular frequencies [1/tau1]")->capture_default_str();
    sub->add_option("--method", *method,
                    "'fast' = rational Krylov reduction with real shifts and an error bound; 'direct' = one "
                    "complex sparse LU (UMFPACK) per frequency")
        ->capture_default_str()
        ->check(CLI::IsMember({"fast", "direct"}));
    sub->add_option("--alpha", *alpha,
                    "drag exponent alpha in (0, 2] of the nonlinear law (6.9), by the method of equivalent "
                    "damping (direct solves); 1 = linear")
        ->capture_default_str();
    sub->add_option("--stress-amplitude", *amplitude,
                    "stress amplitude dsigma for --alpha != 1 [k/d]")->capture_default_str();
    sub->add_option("--tol", *tol, "fast method: requested relative accuracy of G* at every frequency")
        ->capture_default_str();
    sub->add_option("--moments", *moments, "fast method: Krylov vectors per new real shift")->capture_default_str();
    sub->add_option("--split-ratio", *splitRatio,
                    "fast method: a gap between shifts wider than this ratio gets a new shift, a narrower one "
                    "longer Krylov chains")
        ->capture_default_str();
    sub->add_option("--controls", *controls,
                    "fast method: direct complex solves that check the result (0 = none)")->capture_default_str();
    sub->add_option("-o,--output", *out, "also write the JSON report to this file");
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const VecX omega = parseSweep(*sweep, "--omega");
        MARGINAL_CHECK(*tol > 0.0 && *tol < 1.0, "--tol must be in (0, 1) (got {})", *tol);
        MARGINAL_CHECK(*moments >= 1 && *moments <= 50, "--moments must be in 1..50 (got {})", *moments);
        MARGINAL_CHECK(*controls >= 0, "--controls must be >= 0 (got {})", *controls);
        const Loaded l = load(*a);
        ModulusOptions mo;
        mo.method = *method == "direct" ? ModulusOptions::Method::Direct : ModulusOptions::Method::Fast;
        mo.fast.tol = *tol;
        mo.fast.moments = *moments;
        mo.fast.controls = *controls;
        MARGINAL_CHECK(*splitRatio > 1.0, "--split-ratio must be > 1 (got {})", *splitRatio);
        mo.fast.splitRatio = *splitRatio;
        mo.alpha = *alpha;
        mo.stressAmplitude = *amplitude;
        const Rigidity rg = rigidity("rheology", l, *a);
        if (!rg.rigid) return kFloppy;
        const ModulusLimits& lim = rg.limits;
        if (!lim.stable)
            std::cerr << fmt::format("marginal rheology: warning: G_static = {:.6e} <= 0: the system is unstable "
                                     "under simple shear stress\n",
                                     lim.G_static);
        const ComplexModulusResult r = complexModulus(l.system, omega, mo);
        auto j = systemJson(l, *a);
        j["alpha"] = *alpha;
        if (*alpha != 1.0) j["stress_amplitude"] = *amplitude;
        j["omega"] = toVector(r.omega);
        j["G_storage"] = toVector(r.Gp);
        j["G_loss"] = toVector(r.Gpp);
        j["phase"] = toVector(r.phase);
        j["G_static"] = lim.G_static;
        j["eta0"] = *alpha == 1.0 ? nlohmann::json(lim.eta0) : nlohmann::json(nullptr);
        j["G_inf"] = lim.G_inf;
        j["eta_inf"] = *alpha == 1.0 ? nlohmann::json(lim.eta_inf) : nlohmann::json(nullptr);
        j["eta_affine"] = lim.eta_affine;
        j["stable"] = lim.stable;
        j["method"] = r.method;
        j["error_estimate"] = r.estimate.size() ? r.estimate.maxCoeff() : 0.0;
        j["error_estimates"] = toVector(r.estimate);
        const auto& s = r.sweep;
        j["tol"] = *tol;
        j["shifts"] = s.shifts;
        j["basis"] = s.basis;
        j["factorizations"] = s.factorizations;
        j["control"] = {{"omega", s.controlOmega}, {"relative_difference", s.controlError},
                        {"max", s.controlOmega.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.maxControlError)}};
        if (!r.iterations.empty()) j["iterations"] = r.iterations;
        j["warning"] = r.warning;
        j["factor_seconds"] = s.factorSeconds;
        j["solve_seconds"] = s.solveSeconds;
        j["seconds"] = now() - t0;
        writeReport(*out, j);
        std::string human = fmt::format("  {:<14} {} ({} dofs, {} rattlers excluded)\n", "system", a->input,
                                        l.system.nDofs, l.system.nRattlers);
        human += fmt::format("  {:<14} {}{}\n", "damping", j["law"].get<std::string>(),
                             l.system.nTheta > 0 ? " with rotations" : "");
        human += fmt::format("  {:<14} {:.10e}\n  {:<14} {:.10e}\n", "G_static", lim.G_static, "eta0", lim.eta0);
        human += fmt::format("  {:<14} {} ({} shifts, basis {}), error estimate {:.2e}", "method", r.method,
                             s.shifts.size(), s.basis, j["error_estimate"].get<double>());
        if (!s.controlOmega.empty()) human += fmt::format(", direct check {:.2e}", s.maxControlError);
        human += "\n";
        if (!r.warning.empty()) human += fmt::format("  {:<14} {}\n", "warning", r.warning);
        human += fmt::format("  {:>12} {:>14} {:>14} {:>10}\n", "omega", "G'", "G''", "phase");
        for (Index w = 0; w < r.omega.size(); ++w) human += fmtRow(r.omega[w], r.Gp[w], r.Gpp[w], r.phase[w]);
        if (!out->empty()) human += fmt::format("  {:<14} {}\n", "written", *out);
        human += fmt::format("  {:<14} {:.3f}\n", "seconds", j["seconds"].get<double>());
        emit(j, a->json, human);
        return kOk;
    }});
}

std::string matrixMarket(const SparseMat& upper, const std::string& what) {
    // symmetric coordinate format stores the lower triangle: entry (col, row) of upper
    std::string body;
    Index nnz = 0;
    for (int c = 0; c < upper.outerSize(); ++c)
        for (SparseMat::InnerIterator it(upper, c); it; ++it) {
            if (it.value() == 0.0 && it.row() != it.col()) continue;
            body += fmt::format("{} {} {:.17g}\n", it.col() + 1, it.row() + 1, it.value());
            ++nnz;
        }
    return fmt::format("%%MatrixMarket matrix coordinate real symmetric\n% {}\n{} {} {}\n", what, upper.rows(),
                       upper.cols(), nnz) +
           body;
}

void addDampingVerb(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "damping",
        "Write the viscoelastic problem exactly as `marginal rheology` solves it (strain coordinate last,\n"
        "rattlers and the pinned node removed): DIR/K.mtx, DIR/B.mtx (MatrixMarket, symmetric), DIR/b.txt (unit\n"
        "vector on gamma, one number per line) and DIR/volume.txt, such that\n"
        "G*(omega) = 1 / (V b^T (K + i omega B)^-1 b).\n"
        "Example: marginal damping packing.h5 --damping contact -o problem/");
    auto a = std::make_shared<DampingArgs>();
    addDampingOptions(sub, *a);
    auto dir = std::make_shared<std::string>();
    sub->add_option("-o,--output", *dir, "output directory (created if missing)")->required();
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const Loaded l = load(*a);
        const auto& s = l.system;
        // everything is formatted before anything is written
        const std::string desc = fmt::format("marginal damping {}: law {}, prestress {}, rotations {}, dofs "
                                             "(u [2 per node], theta [1 per node], gamma last)",
                                             a->input, s.lawName(), !a->noPrestress, s.nTheta > 0);
        const std::string K = matrixMarket(s.K, "stiffness K of " + desc);
        const std::string B = matrixMarket(s.B, "damping B of " + desc);
        std::string b;
        for (Index d = 0; d < s.nDofs; ++d) b += d == s.gammaDof ? "1\n" : "0\n";
        const std::string V = fmt::format("{:.17g}\n", s.volume);
        namespace fs = std::filesystem;
        std::error_code ec;
        fs::create_directories(*dir, ec);
        MARGINAL_CHECK(fs::is_directory(*dir), "-o {}: cannot create the directory ({})", *dir, ec.message());
        const fs::path d(*dir);
        io::writeFileAtomic(d / "K.mtx", K);
        io::writeFileAtomic(d / "B.mtx", B);
        io::writeFileAtomic(d / "b.txt", b);
        io::writeFileAtomic(d / "volume.txt", V);
        auto j = systemJson(l, *a);
        j["output"] = *dir;
        j["files"] = {"K.mtx", "B.mtx", "b.txt", "volume.txt"};
        j["gamma_index"] = s.gammaDof;
        j["nnz_upper"] = s.K.nonZeros();
        j["seconds"] = now() - t0;
        emit(j, a->json,
             fmt::format("  {:<14} {} dofs (gamma last, index {}), {} stored entries per matrix\n  {:<14} "
                         "{}/{{K.mtx, B.mtx, b.txt, volume.txt}}\n",
                         "problem", s.nDofs, s.gammaDof, s.K.nonZeros(), "written", *dir));
        return kOk;
    }});
}

void addRelaxationVerb(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "relaxation",
        "Relaxation spectrum of a small damped system, K s = s B s (thesis 2.38; dense LAPACK), and the\n"
        "step-stress creep compliance J(t) = gamma(t) / dsigma (2.39).\n"
        "Example: marginal relaxation packing.txt --damping contact --json");
    auto a = std::make_shared<DampingArgs>();
    addDampingOptions(sub, *a);
    auto times = std::make_shared<std::string>("1e-4:1e8:61");
    auto maxDofs = std::make_shared<long>(6000);
    sub->add_option("--times", *times, "creep times MIN:MAX:COUNT, log-spaced [tau1]")->capture_default_str();
    sub->add_option("--max-dofs", *maxDofs, "refuse systems with more generalized coordinates (dense O(n^3))")
        ->capture_default_str();
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const VecX t = parseSweep(*times, "--times");
        const Loaded l = load(*a);
        const Rigidity rg = rigidity("relaxation", l, *a);
        if (!rg.rigid) return kFloppy;
        const ModulusLimits& lim = rg.limits;
        const RelaxationSpectrum sp = relaxationSpectrum(l.system, *maxDofs);
        const VecX J = sp.creep(t);
        auto j = systemJson(l, *a);
        j["rates"] = toVector(sp.rates);
        j["weights"] = toVector(sp.weights);
        j["instantaneous_compliance"] = sp.instantaneous;
        j["static_compliance"] = sp.staticCompliance();
        j["G_static"] = lim.G_static;
        j["null_modes"] = sp.nullModes;
        j["infinite_rates"] = sp.nInfinite;
        j["times"] = toVector(t);
        j["creep_compliance"] = toVector(J);
        j["seconds"] = now() - t0;
        std::string human = fmt::format("  {:<14} {} rates from {:.4e} to {:.4e} [1/tau1] ({} null modes dropped)\n",
                                        "spectrum", sp.rates.size(), sp.rates.size() ? sp.rates.minCoeff() : 0.0,
                                        sp.rates.size() ? sp.rates.maxCoeff() : 0.0, sp.nullModes);
        human += fmt::format("  {:<14} J(inf) = {:.10e}, 1/G_static = {:.10e}\n", "creep", sp.staticCompliance(),
                             1.0 / lim.G_static);
        human += fmt::format("  {:>12} {:>16}\n", "t", "J(t)");
        for (Index k = 0; k < t.size(); ++k) human += fmt::format("  {:>12.4e} {:>16.8e}\n", t[k], J[k]);
        emit(j, a->json, human);
        return kOk;
    }});
}

nlohmann::json correlationJson(const LaneCorrelation& c) {
    return {{"delta", toVector(c.delta)}, {"C", toVector(c.C)}, {"pairs", toVector(c.pairs)},
            {"zero_crossing", c.zeroCrossing < 0 ? nlohmann::json(nullptr) : nlohmann::json(c.zeroCrossing)}};
}

void addCorrelationVerb(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "correlation",
        "Spatial structure of the oscillatory motion per unit strain (thesis 6.3.3, 6.4.1): two-point\n"
        "correlation C(delta) of the non-affine y-displacements along horizontal lanes and its zero\n"
        "crossing; medians of |du_par|, |du_perp| (and the sliding at the contact point) and |u_na|.\n"
        "Example: marginal correlation packing.h5 --damping stokes --omega 0 1e-6 1e-2 --json");
    auto a = std::make_shared<DampingArgs>();
    addDampingOptions(sub, *a);
    auto omegas = std::make_shared<std::vector<double>>(std::vector<double>{0.0});
    auto lane = std::make_shared<double>(1.0);
    auto bin = std::make_shared<double>(0.5);
    sub->add_option("--omega", *omegas, "angular frequencies [1/tau1]; 0 = quasistatic limit omega -> 0")
        ->capture_default_str();
    sub->add_option("--lane-width", *lane, "lane width [d]")->capture_default_str();
    sub->add_option("--bin-width", *bin, "distance bin width [d]")->capture_default_str();
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        for (double w : *omegas) MARGINAL_CHECK(w >= 0.0, "--omega must be >= 0 (got {})", w);
        const Loaded l = load(*a);
        const Rigidity rg = rigidity("correlation", l, *a);
        if (!rg.rigid) return kFloppy;
        const ModulusLimits& lim = rg.limits;
        NonAffineOptions no;
        no.laneWidth = *lane;
        no.binWidth = *bin;
        std::vector<double> dynamic;
        for (double w : *omegas)
            if (w > 0.0) dynamic.push_back(w);
        const MatXcd fields = dynamic.empty() ? MatXcd()
                                              : responseFields(l.system, Eigen::Map<const VecX>(
                                                                             dynamic.data(),
                                                                             static_cast<Index>(dynamic.size())));
        auto j = systemJson(l, *a);
        j["lane_width"] = *lane;
        j["bin_width"] = *bin;
        auto list = nlohmann::json::array();
        std::string human;
        Index next = 0;
        for (double w : *omegas) {
            const VecXcd Q = w == 0.0 ? VecXcd(lim.Q0.cast<std::complex<double>>()) : VecXcd(fields.col(next++));
            const NonAffineAnalysis an = nonAffineAnalysis(l.system, Q, no);
            list.push_back({{"omega", w},
                            {"real", correlationJson(an.real)},
                            {"imag", correlationJson(an.imag)},
                            {"median_du_parallel", an.stats.medianParallel},
                            {"median_du_perpendicular", an.stats.medianPerpendicular},
                            {"median_sliding", an.stats.medianSliding},
                            {"median_u_nonaffine", an.stats.medianNonAffine}});
            human += fmt::format("  omega {:.3e}: zero crossing {}, median |du_par| {:.4e}, |du_perp| {:.4e}, "
                                 "|u_na| {:.4e}\n",
                                 w, an.real.zeroCrossing < 0 ? std::string("none") : fmt::format("{:.3f}", an.real.zeroCrossing),
                                 an.stats.medianParallel, an.stats.medianPerpendicular, an.stats.medianNonAffine);
        }
        j["results"] = list;
        j["seconds"] = now() - t0;
        emit(j, a->json, human);
        return kOk;
    }});
}

}  // namespace

void addRheology(CLI::App& app, std::vector<Command>& cmds) {
    addRheologyVerb(app, cmds);
    addDampingVerb(app, cmds);
    addRelaxationVerb(app, cmds);
    addCorrelationVerb(app, cmds);
}

}  // namespace marginal::cli
