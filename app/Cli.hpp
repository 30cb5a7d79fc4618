// Shared pieces of the `marginal` command line: exit codes, reading/writing systems,
// reports (human summary or --json), progress on stderr. No physics lives here.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "marginal/io/SystemFile.hpp"
#include "marginal/minimize/Fire.hpp"
#include "marginal/systems/Summary.hpp"

namespace marginal::cli {

/// Exit statuses (documented in docs/cli.md).
enum Exit : int {
    kOk = 0,
    kError = 1,        ///< bad input, impossible parameter, I/O failure
    kUsage = 2,        ///< unknown option / malformed command line
    kNotConverged = 3, ///< a minimization or solver did not converge
    kFloppy = 4,       ///< the system is not rigid (linear response undefined)
};

/// A registered verb: adds itself to the app and sets the function to run.
using Runner = std::function<int()>;
struct Command {
    CLI::App* app = nullptr;
    Runner run;
};

/// Seconds since an arbitrary epoch (steady clock).
inline double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Progress reporter for long loops: prints to stderr only when it is a terminal.
FireProgress fireProgress(const std::string& label);
bool stderrIsTerminal();

/// The standard system report as JSON (keys: n, n_rattlers, phi, pressure, stress, z,
/// n_contacts, energy, max_force, volume, cell, kind).
nlohmann::json summaryJson(const io::SystemFile& f);
nlohmann::json summaryJson(const SystemSummary& s, const io::System& system);
SystemSummary summarize(const io::SystemFile& f);

/// Print either the JSON object (one line) or the human summary.
void emit(const nlohmann::json& report, bool json, const std::string& human);
/// Human summary of the standard keys.
std::string humanSummary(const nlohmann::json& r);

nlohmann::json toJson(const Mat<2>& m);
nlohmann::json toJson(const MatX& m);
nlohmann::json toJson(const VecX& v);

// Registration of every verb (one file each under app/).
void addPack(CLI::App& app, std::vector<Command>& cmds);
void addRelax(CLI::App& app, std::vector<Command>& cmds);
void addInfo(CLI::App& app, std::vector<Command>& cmds);
void addExport(CLI::App& app, std::vector<Command>& cmds);
void addLinear(CLI::App& app, std::vector<Command>& cmds);     // moduli, hessian, network (cmd_linear.cpp)
void addModes(CLI::App& app, std::vector<Command>& cmds);      // modes (cmd_modes.cpp)
void addRheology(CLI::App& app, std::vector<Command>& cmds);   // rheology, damping (cmd_rheology.cpp)

}  // namespace marginal::cli
