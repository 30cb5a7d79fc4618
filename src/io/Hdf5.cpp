// HDF5 files (schema: docs/hdf5-schema.md). Plain datasets and attributes only, so that
// h5py reads everything without our code:
//   /            attrs: format = "marginal", format_version = 1, kind = packing|network,
//                       dimension = 2, code_version
//   /cell        [D, D] cell matrix h (columns = lattice vectors)
//   /positions   [N, D]
//   /radii       [N]                     (packings)
//   /bonds/{i,j,rest_length,stiffness}   [Nb], /bonds/image [Nb, D]   (networks)
//   /angles/{i,j,k,kappa,theta0}         [Na]                          (networks)
//   /parameters, /results  groups: one dataset per numeric (or numeric-array) key, one
//                       string attribute per string key, and attr "json" holding the whole
//                       object (lossless).
// Files are written without object timestamps, so identical inputs give identical bytes.
#include <hdf5.h>

#include <vector>

#include "marginal/io/SystemFile.hpp"

namespace marginal::io {

namespace {

struct H {  // RAII for an hid_t
    hid_t id;
    herr_t (*close)(hid_t);
    H(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
    ~H() { if (id >= 0) close(id); }
    operator hid_t() const { return id; }
    H(const H&) = delete;
};

void check(herr_t s, const std::string& what) { MARGINAL_CHECK(s >= 0, "HDF5: failed to {}", what); }

hid_t groupCreatePlist() {
    hid_t p = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(p, 0);
    return p;
}

void writeDoubles(hid_t loc, const std::string& name, const double* data, std::vector<hsize_t> dims) {
    H space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
    H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl, 0);
    H ds(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    check(ds.id, "create dataset " + name);
    check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

void writeInts(hid_t loc, const std::string& name, const std::vector<long long>& data, std::vector<hsize_t> dims) {
    H space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
    H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl, 0);
    H ds(H5Dcreate2(loc, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    check(ds.id, "create dataset " + name);
    check(H5Dwrite(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
}

void writeStringAttr(hid_t loc, const std::string& name, const std::string& value) {
    H type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type, value.size() + 1);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    H5Tset_cset(type, H5T_CSET_UTF8);
    H space(H5Screate(H5S_SCALAR), H5Sclose);
    H attr(H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(attr.id, "create attribute " + name);
    check(H5Awrite(attr, type, value.c_str()), "write attribute " + name);
}

void writeLongAttr(hid_t loc, const std::string& name, long long v) {
    H space(H5Screate(H5S_SCALAR), H5Sclose);
    H attr(H5Acreate2(loc, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(attr, H5T_NATIVE_LLONG, &v), "write attribute " + name);
}

std::string readStringAttr(hid_t loc, const std::string& name, const std::string& file) {
    MARGINAL_CHECK(H5Aexists(loc, name.c_str()) > 0, "{}: missing HDF5 attribute '{}'", file, name);
    H attr(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose);
    H type(H5Aget_type(attr), H5Tclose);
    MARGINAL_CHECK(H5Tget_class(type) == H5T_STRING, "{}: attribute '{}' is not a string", file, name);
    if (H5Tis_variable_str(type) > 0) {
        char* s = nullptr;
        H mem(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(mem, H5T_VARIABLE);
        check(H5Aread(attr, mem, &s), "read attribute " + name);
        std::string out = s ? s : "";
        H5free_memory(s);
        return out;
    }
    const size_t n = H5Tget_size(type);
    std::string buf(n, '\0');
    check(H5Aread(attr, type, buf.data()), "read attribute " + name);
    return std::string(buf.c_str());
}

// JSON object -> group: numbers and numeric arrays as datasets, strings as attributes.
void writeJsonGroup(hid_t file, const std::string& name, const nlohmann::json& obj) {
    H gcpl(groupCreatePlist(), H5Pclose);
    H g(H5Gcreate2(file, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose);
    check(g.id, "create group " + name);
    writeStringAttr(g, "json", obj.dump());
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        const auto& v = it.value();
        if (v.is_number()) {
            const double d = v.get<double>();
            writeDoubles(g, it.key(), &d, {});
        } else if (v.is_string()) {
            writeStringAttr(g, it.key(), v.get<std::string>());
        } else if (v.is_boolean()) {
            writeLongAttr(g, it.key(), v.get<bool>() ? 1 : 0);
        } else if (v.is_array() && !v.empty()) {
            // 1D or 2D numeric arrays
            std::vector<double> flat;
            std::vector<hsize_t> dims;
            bool ok = true;
            if (v[0].is_array()) {
                const size_t cols = v[0].size();
                dims = {v.size(), cols};
                for (const auto& row : v) {
                    if (!row.is_array() || row.size() != cols) { ok = false; break; }
                    for (const auto& x : row) {
                        if (!x.is_number()) { ok = false; break; }
                        flat.push_back(x.get<double>());
                    }
                }
            } else {
                dims = {v.size()};
                for (const auto& x : v) {
                    if (!x.is_number()) { ok = false; break; }
                    flat.push_back(x.get<double>());
                }
            }
            if (ok) writeDoubles(g, it.key(), flat.data(), dims);
        }
    }
}

nlohmann::json readJsonGroup(hid_t file, const std::string& name, const std::string& path) {
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return nlohmann::json::object();
    H g(H5Gopen2(file, name.c_str(), H5P_DEFAULT), H5Gclose);
    try {
        return nlohmann::json::parse(readStringAttr(g, "json", path));
    } catch (const nlohmann::json::exception&) {
        throw Error(fmt::format("{}: /{} attribute 'json' is not valid JSON", path, name));
    }
}

std::vector<hsize_t> dimsOf(hid_t ds) {
    H space(H5Dget_space(ds), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> d(rank > 0 ? rank : 0);
    if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
    return d;
}

std::vector<double> readDoubles(hid_t loc, const std::string& name, std::vector<hsize_t> expect,
                                const std::string& path) {
    MARGINAL_CHECK(H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0, "{}: missing HDF5 dataset '{}'", path, name);
    H ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
    const auto d = dimsOf(ds);
    MARGINAL_CHECK(d.size() == expect.size(), "{}: dataset '{}' has rank {}, expected {}", path, name, d.size(), expect.size());
    size_t total = 1;
    for (size_t k = 0; k < d.size(); ++k) {
        MARGINAL_CHECK(expect[k] == 0 || d[k] == expect[k], "{}: dataset '{}' dimension {} is {}, expected {}", path,
                       name, k, d[k], expect[k]);
        total *= d[k];
    }
    std::vector<double> out(total);
    if (total) check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + name);
    return out;
}

std::vector<long long> readInts(hid_t loc, const std::string& name, std::vector<hsize_t> expect, const std::string& path) {
    MARGINAL_CHECK(H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0, "{}: missing HDF5 dataset '{}'", path, name);
    H ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
    const auto d = dimsOf(ds);
    MARGINAL_CHECK(d.size() == expect.size(), "{}: dataset '{}' has rank {}, expected {}", path, name, d.size(), expect.size());
    size_t total = 1;
    for (size_t k = 0; k < d.size(); ++k) {
        MARGINAL_CHECK(expect[k] == 0 || d[k] == expect[k], "{}: dataset '{}' dimension {} is {}, expected {}", path,
                       name, k, d[k], expect[k]);
        total *= d[k];
    }
    std::vector<long long> out(total);
    if (total) check(H5Dread(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + name);
    return out;
}

// Silence HDF5's own error stack printing; we report our own one-line errors.
struct QuietHdf5 {
    QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};

}  // namespace

void writeHdf5(const std::filesystem::path& path, const SystemFile& f) {
    static QuietHdf5 quiet;
    writeAtomic(path, [&](const std::filesystem::path& tmp) {
        H fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
        H5Pset_obj_track_times(fcpl, 0);
        H file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), H5Fclose);
        MARGINAL_CHECK(file.id >= 0, "cannot create HDF5 file {}", path.string());
        writeStringAttr(file, "format", "marginal");
        writeLongAttr(file, "format_version", 1);
        writeLongAttr(file, "dimension", 2);
        writeStringAttr(file, "kind", f.isPacking() ? "packing" : "network");
        writeStringAttr(file, "code_version", f.parameters.value("code_version", std::string("")));
        const Cell<2>& cell = f.isPacking() ? f.packing().cell : f.network().cell;
        const Points<2>& x = f.isPacking() ? f.packing().positions : f.network().positions;
        // row-major [D, D] with entry (a, b) = h_ab
        Eigen::Matrix<double, 2, 2, Eigen::RowMajor> h = cell.matrix();
        writeDoubles(file, "cell", h.data(), {2, 2});
        // positions [N, D] row-major == our column-major [D, N]
        writeDoubles(file, "positions", x.data(), {static_cast<hsize_t>(x.cols()), 2});
        if (f.isPacking()) {
            writeDoubles(file, "radii", f.packing().radii.data(), {static_cast<hsize_t>(f.packing().size())});
        } else {
            const auto& n = f.network();
            H gcpl(groupCreatePlist(), H5Pclose);
            {
                H g(H5Gcreate2(file, "bonds", H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose);
                const hsize_t nb = n.bonds.size();
                std::vector<long long> bi, bj, img;
                std::vector<double> l0, k;
                for (const auto& b : n.bonds) {
                    bi.push_back(b.i); bj.push_back(b.j);
                    l0.push_back(b.restLength); k.push_back(b.stiffness);
                    img.push_back(b.image[0]); img.push_back(b.image[1]);
                }
                writeInts(g, "i", bi, {nb});
                writeInts(g, "j", bj, {nb});
                writeDoubles(g, "rest_length", l0.data(), {nb});
                writeDoubles(g, "stiffness", k.data(), {nb});
                writeInts(g, "image", img, {nb, 2});
            }
            {
                H g(H5Gcreate2(file, "angles", H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose);
                const hsize_t na = n.angles.size();
                std::vector<long long> ai, aj, ak;
                std::vector<double> kap, th;
                for (const auto& a : n.angles) {
                    ai.push_back(a.i); aj.push_back(a.j); ak.push_back(a.k);
                    kap.push_back(a.kappa); th.push_back(a.theta0);
                }
                writeInts(g, "i", ai, {na});
                writeInts(g, "j", aj, {na});
                writeInts(g, "k", ak, {na});
                writeDoubles(g, "kappa", kap.data(), {na});
                writeDoubles(g, "theta0", th.data(), {na});
            }
        }
        writeJsonGroup(file, "parameters", f.parameters);
        writeJsonGroup(file, "results", f.results);
    });
}

SystemFile readHdf5(const std::filesystem::path& path) {
    static QuietHdf5 quiet;
    const std::string ps = path.string();
    MARGINAL_CHECK(H5Fis_hdf5(path.c_str()) > 0, "{}: not an HDF5 file", ps);
    H file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    MARGINAL_CHECK(file.id >= 0, "{}: cannot open HDF5 file", ps);
    MARGINAL_CHECK(readStringAttr(file, "format", ps) == "marginal", "{}: not a marginal HDF5 file (attribute format)", ps);
    const std::string kind = readStringAttr(file, "kind", ps);
    MARGINAL_CHECK(kind == "packing" || kind == "network", "{}: unknown kind '{}' (expected packing or network)", ps, kind);
    SystemFile f;
    const auto hc = readDoubles(file, "cell", {2, 2}, ps);
    Mat<2> h;
    h << hc[0], hc[1], hc[2], hc[3];
    MARGINAL_CHECK(h.determinant() > 0.0, "{}: /cell must have a positive determinant", ps);
    const auto pos = readDoubles(file, "positions", {0, 2}, ps);
    const Index n = static_cast<Index>(pos.size() / 2);
    Points<2> x = Eigen::Map<const Points<2>>(pos.data(), 2, n);
    for (double v : pos) MARGINAL_CHECK(std::isfinite(v), "{}: /positions has non-finite entries", ps);
    if (kind == "packing") {
        Packing<2> p;
        p.cell = Cell<2>(h);
        p.positions = x;
        const auto r = readDoubles(file, "radii", {static_cast<hsize_t>(n)}, ps);
        p.radii = Eigen::Map<const VecX>(r.data(), n);
        for (double v : r) MARGINAL_CHECK(v > 0.0 && std::isfinite(v), "{}: /radii must be positive", ps);
        f.system = std::move(p);
    } else {
        Network<2> net;
        net.cell = Cell<2>(h);
        net.positions = x;
        H g(H5Gopen2(file, "bonds", H5P_DEFAULT), H5Gclose);
        MARGINAL_CHECK(g.id >= 0, "{}: missing group /bonds", ps);
        const auto bi = readInts(g, "i", {0}, ps);
        const hsize_t nb = bi.size();
        const auto bj = readInts(g, "j", {nb}, ps);
        const auto l0 = readDoubles(g, "rest_length", {nb}, ps);
        const auto k = readDoubles(g, "stiffness", {nb}, ps);
        const auto img = readInts(g, "image", {nb, 2}, ps);
        for (hsize_t b = 0; b < nb; ++b) {
            Bond<2> bond;
            bond.i = bi[b]; bond.j = bj[b];
            MARGINAL_CHECK(bond.i >= 0 && bond.i < n && bond.j >= 0 && bond.j < n, "{}: bond {} has a node index out of range", ps, b);
            bond.restLength = l0[b]; bond.stiffness = k[b];
            bond.image << static_cast<int>(img[2 * b]), static_cast<int>(img[2 * b + 1]);
            bond.explicitImage = true;
            net.bonds.push_back(bond);
        }
        if (H5Lexists(file, "angles", H5P_DEFAULT) > 0) {
            H ga(H5Gopen2(file, "angles", H5P_DEFAULT), H5Gclose);
            const auto ai = readInts(ga, "i", {0}, ps);
            const hsize_t na = ai.size();
            const auto aj = readInts(ga, "j", {na}, ps);
            const auto ak = readInts(ga, "k", {na}, ps);
            const auto kap = readDoubles(ga, "kappa", {na}, ps);
            const auto th = readDoubles(ga, "theta0", {na}, ps);
            for (hsize_t a = 0; a < na; ++a) {
                Angle an{ai[a], aj[a], ak[a], kap[a], th[a]};
                for (Index v : {an.i, an.j, an.k})
                    MARGINAL_CHECK(v >= 0 && v < n, "{}: angle {} has a node index out of range", ps, a);
                net.angles.push_back(an);
            }
        }
        f.system = std::move(net);
    }
    f.parameters = readJsonGroup(file, "parameters", ps);
    f.results = readJsonGroup(file, "results", ps);
    return f;
}

}  // namespace marginal::io
