// `marginal info` and `marginal export`.
#include <iostream>

#include "Cli.hpp"
#include "marginal/io/Export.hpp"

namespace marginal::cli {

void addInfo(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "info",
        "Report a packing or network: N, rattlers, phi, pressure, stress, z, contacts, energy, max force,\n"
        "all recomputed from the configuration. Example: marginal info packing.h5 --json");
    auto in = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    sub->add_option("input", *in, "packing or network (.h5 or text)")->required();
    sub->add_flag("--json", *json, "print one JSON object instead of the summary");
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const auto f = io::read(*in);
        auto report = summaryJson(f);
        if (f.results.contains("iterations")) report["iterations"] = f.results["iterations"];
        report["seconds"] = now() - t0;
        report["input"] = *in;
        emit(report, *json, humanSummary(report));
        return kOk;
    }});
}

void addExport(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "export",
        "Convert a system to another format: text (docs/formats.md), lammps (LAMMPS data file, 2D,\n"
        "atom_style sphere, two atom types) or xyz (extended XYZ for OVITO).\n"
        "Example: marginal export packing.h5 --format lammps -o packing.data");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("text");
    auto json = std::make_shared<bool>(false);
    sub->add_option("input", *in, "packing or network (.h5 or text)")->required();
    sub->add_option("--format", *format, "text | lammps | xyz")
        ->capture_default_str()->check(CLI::IsMember({"text", "lammps", "xyz"}));
    sub->add_option("-o,--output", *out, "output file")->required();
    sub->add_flag("--json", *json, "print one JSON object instead of the summary");
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const auto f = io::read(*in);
        std::string text;
        if (*format == "text") text = io::formatText(f.system);
        else if (*format == "xyz") text = io::formatXyz(f.system);
        else {
            MARGINAL_CHECK(f.isPacking(), "{}: LAMMPS export is for packings (this file holds a network)", *in);
            text = io::formatLammps(f.packing());
        }
        io::writeFileAtomic(*out, text);
        auto report = summaryJson(f);
        report["format"] = *format;
        report["output"] = *out;
        report["seconds"] = now() - t0;
        emit(report, *json, humanSummary(report) + fmt::format("  {:<14} {} ({})\n", "written", *out, *format));
        return kOk;
    }});
}

}  // namespace marginal::cli
