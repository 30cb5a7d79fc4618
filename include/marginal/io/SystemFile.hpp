// Reading and writing systems (packings and networks), by file extension:
//   .h5 / .hdf5  -> HDF5 (docs/hdf5-schema.md), everything else -> FORMATS.md text.
// Writes go to a temporary file in the same directory that is renamed into place, so a
// failed command never leaves a partial output file.
#pragma once

#include <filesystem>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "marginal/systems/Network.hpp"
#include "marginal/systems/Packing.hpp"

namespace marginal::io {

using System = std::variant<Packing<2>, Network<2>>;

/// A system with its provenance: parameters that made it (seed, protocol, tolerances)
/// and the results computed for it (the report). HDF5 stores both; text stores the system.
struct SystemFile {
    System system;
    nlohmann::json parameters = nlohmann::json::object();
    nlohmann::json results = nlohmann::json::object();

    bool isPacking() const { return std::holds_alternative<Packing<2>>(system); }
    bool isNetwork() const { return std::holds_alternative<Network<2>>(system); }
    Packing<2>& packing() { return std::get<Packing<2>>(system); }
    Network<2>& network() { return std::get<Network<2>>(system); }
    const Packing<2>& packing() const { return std::get<Packing<2>>(system); }
    const Network<2>& network() const { return std::get<Network<2>>(system); }
};

bool isHdf5Path(const std::filesystem::path& p);

SystemFile read(const std::filesystem::path& path);
void write(const std::filesystem::path& path, const SystemFile& file);

// Text format (FORMATS.md).
SystemFile readText(const std::filesystem::path& path);
SystemFile parseText(const std::string& text, const std::string& name);
std::string formatText(const System& system);

// HDF5 (docs/hdf5-schema.md).
SystemFile readHdf5(const std::filesystem::path& path);
void writeHdf5(const std::filesystem::path& path, const SystemFile& file);

/// Write `contents` atomically: temporary file in the same directory, then rename.
void writeFileAtomic(const std::filesystem::path& path, const std::string& contents);

/// Run `writer(tmp)` on a temporary path next to `path`, then rename it into place;
/// the temporary is removed if the writer throws.
template <class F>
void writeAtomic(const std::filesystem::path& path, F&& writer);

}  // namespace marginal::io

#include <cstdio>
#include <unistd.h>
template <class F>
void marginal::io::writeAtomic(const std::filesystem::path& path, F&& writer) {
    namespace fs = std::filesystem;
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    MARGINAL_CHECK(fs::is_directory(dir), "cannot write {}: directory {} does not exist", path.string(),
                   dir.string());
    MARGINAL_CHECK(!fs::is_directory(path), "cannot write {}: it is a directory", path.string());
    const fs::path tmp = dir / fmt::format(".{}.tmp{}", path.filename().string(), ::getpid());
    try {
        writer(tmp);
        std::error_code ec;
        fs::rename(tmp, path, ec);
        MARGINAL_CHECK(!ec, "cannot write {}: {}", path.string(), ec.message());
    } catch (...) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
}
