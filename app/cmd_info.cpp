// `marginal info` and `marginal export`.
#include <algorithm>
#include <filesystem>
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

namespace {
// The output format implied by a file name: .h5/.hdf5 HDF5, .data/.lmp LAMMPS, .xyz/.extxyz
// extended XYZ, anything else the text format.
std::string formatFromExtension(const std::string& out) {
    if (io::isHdf5Path(out)) return "hdf5";
    std::string ext = std::filesystem::path(out).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".data" || ext == ".lmp") return "lammps";
    if (ext == ".xyz" || ext == ".extxyz") return "xyz";
    return "text";
}
}  // namespace

void addExport(CLI::App& app, std::vector<Command>& cmds) {
    auto* sub = app.add_subcommand(
        "export",
        "Convert a system to another format: text (docs/formats.md), hdf5 (docs/hdf5-schema.md; keeps the\n"
        "input's parameters and results), lammps (LAMMPS data file, 2D, atom_style sphere, two atom types)\n"
        "or xyz (extended XYZ for OVITO). Without --format the extension of -o decides.\n"
        "Example: marginal export packing.h5 --format lammps -o packing.data");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("auto");
    auto json = std::make_shared<bool>(false);
    sub->add_option("input", *in, "packing or network (.h5 or text)")->required();
    sub->add_option("--format", *format,
                    "auto | text | hdf5 | lammps | xyz; auto: by the extension of -o (.h5/.hdf5 hdf5, "
                    ".data/.lmp lammps, .xyz/.extxyz xyz, else text)")
        ->capture_default_str()->check(CLI::IsMember({"auto", "text", "hdf5", "lammps", "xyz"}));
    sub->add_option("-o,--output", *out, "output file")->required();
    sub->add_flag("--json", *json, "print one JSON object instead of the summary");
    cmds.push_back({sub, [=]() {
        const double t0 = now();
        const auto f = io::read(*in);
        const std::string kind = *format == "auto" ? formatFromExtension(*out) : *format;
        if (kind == "hdf5") {
            io::writeHdf5(*out, f);
        } else {
            std::string text;
            if (kind == "text") text = io::formatText(f.system);
            else if (kind == "xyz") text = io::formatXyz(f.system);
            else {
                MARGINAL_CHECK(f.isPacking(), "{}: LAMMPS export is for packings (this file holds a network)", *in);
                text = io::formatLammps(f.packing());
            }
            io::writeFileAtomic(*out, text);
        }
        auto report = summaryJson(f);
        report["format"] = kind;
        report["output"] = *out;
        report["seconds"] = now() - t0;
        emit(report, *json, humanSummary(report) + fmt::format("  {:<14} {} ({})\n", "written", *out, kind));
        return kOk;
    }});
}

}  // namespace marginal::cli
