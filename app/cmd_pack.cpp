// `marginal pack` and `marginal relax`: prepare and equilibrate packings.
#include <iostream>

#include "Cli.hpp"
#include "marginal/Version.hpp"
#include "marginal/protocols/Relax.hpp"

namespace marginal::cli {

namespace {

struct RelaxArgs {
    double tol = 1e-10;
    bool fire2 = false;
    bool noNewton = false;
    bool newton = false;
    std::string route = "steps";
    long maxIter = 5'000'000;
    double dtMax = 0.5;
    double skin = 0.3;
    double pressureTol = 1e-3;
    bool json = false;
    std::string out;
};

void addRelaxOptions(CLI::App* sub, RelaxArgs& a) {
    sub->add_option("--tol", a.tol, "force tolerance T: stop when max |force component| < T [k d]")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_flag("--fire2", a.fire2, "use the FIRE 2.0 corrections (Guenole et al. 2020) instead of FIRE");
    sub->add_flag("--newton", a.newton,
                  "finish with Newton steps (sparse Hessian + Cholesky) once FIRE is close; lands exactly on "
                  "--pressure, but is slower than FIRE alone in the measured cases");
    sub->add_flag("--no-newton", a.noNewton, "FIRE all the way (the default; kept for scripts)")
        ->excludes("--newton");
    sub->add_option("--route", a.route,
                    "how to reach --pressure: 'cell' = enthalpy minimization with cell degrees of freedom, "
                    "'steps' = fixed-cell FIRE plus affine volume steps (the thesis's route)")
        ->capture_default_str()->check(CLI::IsMember({"cell", "steps"}));
    sub->add_option("--pressure-tol", a.pressureTol, "relative tolerance on the target pressure")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--max-iter", a.maxIter, "FIRE iteration cap; reaching it is an error")
        ->capture_default_str()->check(CLI::PositiveNumber);
    sub->add_option("--dt-max", a.dtMax,
                    "FIRE's largest time step [tau = sqrt(m/k)], dt0 = 0.1; the thesis uses 1.0, which is above "
                    "the stability limit of unit-mass harmonic disks and much slower")
        ->capture_default_str()->check(CLI::Range(0.1, 10.0));
    sub->add_option("--skin", a.skin,
                    "Verlet skin of the neighbour list [d]: pairs closer than R_i + R_j + skin are listed, and the "
                    "list is rebuilt once a particle has moved skin/2; affects speed only")
        ->capture_default_str()->check(CLI::Range(0.01, 5.0));
    sub->add_flag("--json", a.json, "print the report as one JSON object instead of the summary");
    sub->add_option("-o,--output", a.out, "output file (.h5/.hdf5: HDF5 with parameters and results; else text)")
        ->required();
}

RelaxOptions relaxOptions(const RelaxArgs& a, const std::string& label) {
    RelaxOptions o;
    o.forceTol = a.tol;
    o.fire.fire2 = a.fire2;
    o.fire.maxIterations = a.maxIter;
    o.newton = a.newton;  // --newton excludes --no-newton (the default)
    o.progress = fireProgress(label);
    o.fire.dtMaxFactor = a.dtMax / o.fire.dt0;
    o.skin = a.skin;
    return o;
}

int finish(io::SystemFile& f, const RelaxReport& rep, double seconds, const RelaxArgs& a,
           nlohmann::json parameters) {
    if (stderrIsTerminal() && a.out.size()) std::cerr << "\r" << std::string(100, ' ') << "\r";
    auto report = summaryJson(f);
    report["iterations"] = rep.iterations;
    report["newton_steps"] = rep.newtonSteps;
    report["volume_steps"] = rep.volumeSteps;
    report["stages"] = rep.stages;
    report["seconds"] = seconds;
    parameters["code_version"] = kVersion;
    parameters["tol"] = a.tol;
    parameters["fire2"] = a.fire2;
    parameters["newton"] = a.newton;
    parameters["dt_max"] = a.dtMax;
    parameters["skin"] = a.skin;
    f.parameters = parameters;
    f.results = report;
    io::write(a.out, f);
    report["output"] = a.out;
    emit(report, a.json, humanSummary(report) + fmt::format("  {:<14} {}\n", "written", a.out));
    return kOk;
}

}  // namespace

void addPack(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "pack",
        "Prepare a jammed packing of N bidisperse disks (half radius 0.5, half 0.7) from uniform random\n"
        "positions in a square cell: at fixed packing fraction (--phi) or at a target pressure (--pressure).\n"
        "Example: marginal pack --n 1024 --pressure 1e-3 --seed 1 -o packing.h5");
    auto a = std::make_shared<RelaxArgs>();
    auto n = std::make_shared<long>(0);
    auto phi = std::make_shared<double>(0.0);
    auto pressure = std::make_shared<double>(0.0);
    auto seed = std::make_shared<long>(1);
    auto phi0 = std::make_shared<double>(0.0);
    sub->add_option("--n", *n, "number of particles N (>= 2)")->required();
    auto* ophi = sub->add_option("--phi", *phi, "packing fraction of the square cell (fixed-cell minimization)");
    auto* op = sub->add_option("--pressure", *pressure, "target pressure p [k/d] (e.g. 1e-6 .. 1e-1)");
    ophi->excludes(op);
    sub->add_option("--seed", *seed, "random seed of the initial positions")->capture_default_str();
    sub->add_option("--phi-start", *phi0,
                    "with --pressure: packing fraction of the random start (default 0.842 + 2.3 p, "
                    "close to the jammed state)");
    auto noMin = std::make_shared<bool>(false);
    sub->add_flag("--no-minimize", *noMin,
                  "write the random initial configuration without minimizing it (e.g. as a common start "
                  "for benchmarks against other codes)");
    addRelaxOptions(sub, *a);
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        MARGINAL_CHECK(*n >= 2, "--n must be at least 2 (got {})", *n);
        MARGINAL_CHECK(*seed >= 0, "--seed must be >= 0 (got {})", *seed);
        const bool byPressure = *pressure != 0.0 || sub->count("--pressure") > 0;
        MARGINAL_CHECK(byPressure || sub->count("--phi") > 0, "give either --phi or --pressure");
        if (byPressure) MARGINAL_CHECK(*pressure > 0.0, "--pressure must be positive (got {})", *pressure);
        else MARGINAL_CHECK(*phi > 0.0, "--phi must be positive (got {})", *phi);
        const double startPhi = byPressure ? (*phi0 > 0 ? *phi0 : 0.842 + 2.3 * *pressure) : *phi;
        MARGINAL_CHECK(startPhi > 0.0 && startPhi < 10.0, "--phi-start must be in (0, 10) (got {})", startPhi);
        io::SystemFile f;
        f.system = randomBidisperse<2>(*n, startPhi, static_cast<std::uint64_t>(*seed));
        auto& p = f.packing();
        const auto ro = relaxOptions(*a, "pack");
        RelaxReport rep;
        nlohmann::json prm = {{"protocol", "pack"}, {"n", *n}, {"seed", *seed}, {"phi_start", startPhi}};
        if (*noMin) {
            rep.stages = "none";
            prm["minimized"] = false;
        } else if (byPressure) {
            PressureOptions po;
            po.target = *pressure;
            po.relTol = a->pressureTol;
            po.route = a->route == "steps" ? PressureOptions::Route::Steps : PressureOptions::Route::Cell;
            rep = relaxToPressure(p, po, ro);
            prm["pressure"] = *pressure;
            prm["route"] = a->route;
            prm["pressure_tol"] = a->pressureTol;
        } else {
            rep = relaxFixedCell(p, ro);
            prm["phi"] = *phi;
        }
        p.wrapPositions();
        return finish(f, rep, now() - t0, *a, prm);
    }});
}

void addRelax(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "relax",
        "Minimize the energy of a given packing (ours, LAMMPS's via export, a colleague's): at fixed cell,\n"
        "or to a target pressure with --pressure.\n"
        "Example: marginal relax colleague.txt --pressure 1e-4 -o relaxed.h5");
    auto a = std::make_shared<RelaxArgs>();
    auto in = std::make_shared<std::string>();
    auto pressure = std::make_shared<double>(0.0);
    sub->add_option("input", *in, "input packing (.h5 or text)")->required();
    sub->add_option("--pressure", *pressure, "target pressure p [k/d]; without it the cell is fixed");
    addRelaxOptions(sub, *a);
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        auto f = io::read(*in);
        MARGINAL_CHECK(f.isPacking(), "{}: relax works on packings (this file holds a network)", *in);
        auto& p = f.packing();
        const auto ro = relaxOptions(*a, "relax");
        nlohmann::json prm = {{"protocol", "relax"}, {"input", *in}};
        RelaxReport rep;
        if (sub->count("--pressure")) {
            MARGINAL_CHECK(*pressure > 0.0, "--pressure must be positive (got {})", *pressure);
            PressureOptions po;
            po.target = *pressure;
            po.relTol = a->pressureTol;
            po.route = a->route == "steps" ? PressureOptions::Route::Steps : PressureOptions::Route::Cell;
            rep = relaxToPressure(p, po, ro);
            prm["pressure"] = *pressure;
            prm["route"] = a->route;
        } else {
            rep = relaxFixedCell(p, ro);
        }
        p.wrapPositions();
        return finish(f, rep, now() - t0, *a, prm);
    }});
}

}  // namespace marginal::cli
