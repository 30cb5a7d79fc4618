// Shared command-line helpers: see Cli.hpp.
#include "Cli.hpp"

#include <cmath>
#include <iostream>
#include <unistd.h>

#include <fmt/format.h>

namespace marginal::cli {

bool stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

FireProgress fireProgress(const std::string& label) {
    if (!stderrIsTerminal()) return {};
    return [label](long it, double value, double fmax) {
        std::cerr << fmt::format("\r{}: iteration {:>9}  energy {:.10e}  max |force| {:.3e}   ", label, it, value, fmax)
                  << std::flush;
    };
}

nlohmann::json toJson(const Mat<2>& m) {
    return nlohmann::json::array({{m(0, 0), m(0, 1)}, {m(1, 0), m(1, 1)}});
}
nlohmann::json toJson(const MatX& m) {
    auto a = nlohmann::json::array();
    for (Index i = 0; i < m.rows(); ++i) {
        auto row = nlohmann::json::array();
        for (Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
        a.push_back(row);
    }
    return a;
}
nlohmann::json toJson(const VecX& v) {
    auto a = nlohmann::json::array();
    for (Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
    return a;
}

SystemSummary summarize(const io::SystemFile& f) {
    return f.isPacking() ? marginal::summarize(f.packing()) : marginal::summarize(f.network());
}

nlohmann::json summaryJson(const SystemSummary& s, const io::System& system) {
    const bool packing = std::holds_alternative<Packing<2>>(system);
    const Cell<2>& cell = packing ? std::get<Packing<2>>(system).cell : std::get<Network<2>>(system).cell;
    nlohmann::json j;
    j["kind"] = packing ? "packing" : "network";
    j["n"] = s.n;
    j["n_rattlers"] = s.nRattlers;
    j["phi"] = packing ? nlohmann::json(s.phi) : nlohmann::json(nullptr);
    j["pressure"] = s.pressure;
    j["stress"] = toJson(s.stress);
    j["z"] = s.z;
    j["n_contacts"] = s.nContacts;
    j["energy"] = s.energy;
    j["max_force"] = s.maxForce;
    j["volume"] = s.volume;
    j["cell"] = toJson(cell.matrix());
    if (!packing) {
        const auto& n = std::get<Network<2>>(system);
        j["n_bonds"] = n.bonds.size();
        j["n_angles"] = n.angles.size();
    }
    return j;
}

nlohmann::json summaryJson(const io::SystemFile& f) { return summaryJson(summarize(f), f.system); }

std::string humanSummary(const nlohmann::json& r) {
    std::string s;
    auto line = [&](const std::string& k, const std::string& v) { s += fmt::format("  {:<14} {}\n", k, v); };
    line("system", fmt::format("{} of {} {}", r.value("kind", "packing"), r["n"].get<long>(),
                               r.value("kind", "packing") == "packing" ? "particles" : "nodes"));
    if (!r["phi"].is_null()) line("phi", fmt::format("{:.8f}", r["phi"].get<double>()));
    line("pressure", fmt::format("{:.8e}", r["pressure"].get<double>()));
    const auto& st = r["stress"];
    line("stress", fmt::format("[[{:.6e}, {:.6e}], [{:.6e}, {:.6e}]]", st[0][0].get<double>(), st[0][1].get<double>(),
                               st[1][0].get<double>(), st[1][1].get<double>()));
    line("z", fmt::format("{:.6f}  ({} contacts, {} rattlers excluded)", r["z"].get<double>(),
                          r["n_contacts"].get<long>(), r["n_rattlers"].get<long>()));
    line("energy", fmt::format("{:.10e}", r["energy"].get<double>()));
    line("max |force|", fmt::format("{:.3e}", r["max_force"].get<double>()));
    if (r.contains("iterations")) line("iterations", fmt::format("{}", r["iterations"].get<long>()));
    if (r.contains("seconds")) line("seconds", fmt::format("{:.3f}", r["seconds"].get<double>()));
    return s;
}

void emit(const nlohmann::json& report, bool json, const std::string& human) {
    if (json) std::cout << report.dump() << std::endl;
    else std::cout << human << std::flush;
}

}  // namespace marginal::cli
