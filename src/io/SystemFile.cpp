// Dispatch by extension and atomic writes: see io/SystemFile.hpp.
#include "marginal/io/SystemFile.hpp"

#include <algorithm>
#include <fstream>

namespace marginal::io {

bool isHdf5Path(const std::filesystem::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    return ext == ".h5" || ext == ".hdf5";
}

SystemFile read(const std::filesystem::path& path) {
    MARGINAL_CHECK(std::filesystem::exists(path), "{}: no such file", path.string());
    return isHdf5Path(path) ? readHdf5(path) : readText(path);
}

void write(const std::filesystem::path& path, const SystemFile& file) {
    if (isHdf5Path(path)) writeHdf5(path, file);
    else writeFileAtomic(path, formatText(file.system));
}

void writeFileAtomic(const std::filesystem::path& path, const std::string& contents) {
    writeAtomic(path, [&](const std::filesystem::path& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        MARGINAL_CHECK(out.good(), "cannot write {}", tmp.string());
        out << contents;
        out.close();
        MARGINAL_CHECK(out.good(), "error while writing {}", tmp.string());
    });
}

}  // namespace marginal::io
