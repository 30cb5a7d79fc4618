// HDF5 files (schema: docs/hdf5-schema.md). Plain datasets and attributes only, so that
// h5py reads everything without our code:
//   /            attrs: format = "marginal", format_version = 1, kind = packing|network,
//                       dimension = 2, code_version
//   /cell        [D, D] cell matrix h (columns = lattice vectors)
//   /positions   [N, D]
//   /radii       [N]                     (packings)
//   /bonds/{i,j,rest_length,stiffness}   [Nb], /bonds/image [Nb, D]   (networks; image
//                       optional on reading: minimum image, as in the text format)
//   /angles/{i,j,k,kappa,theta0}         [Na]                          (networks)
//   /parameters, /results  groups: one dataset per numeric (or numeric-array) key, one
//                       string attribute per string key, and attr "json" holding the whole
//                       object (lossless).
// Files are written without object timestamps and without wall-clock timings ("seconds"),
// so identical inputs give identical bytes.
#include <hdf5.h>

#include <cmath>
#include <type_traits>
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
    H space(H5Aget_space(attr), H5Sclose);
    MARGINAL_CHECK(H5Sget_simple_extent_npoints(space) == 1, "{}: attribute '{}' must be a single string", file, name);
    if (H5Tis_variable_str(type) > 0) {
        // Variable-length strings (what h5py writes for a Python str). The memory type
        // must carry the file's character set (h5py: UTF-8), or HDF5 refuses to convert.
        char* s = nullptr;
        H mem(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(mem, H5T_VARIABLE);
        H5Tset_cset(mem, H5Tget_cset(type));
        MARGINAL_CHECK(H5Aread(attr, mem, &s) >= 0, "{}: cannot read string attribute '{}'", file, name);
        std::string out = s ? s : "";
        H5free_memory(s);
        return out;
    }
    const size_t n = H5Tget_size(type);
    std::string buf(n, '\0');
    MARGINAL_CHECK(H5Aread(attr, type, buf.data()) >= 0, "{}: cannot read string attribute '{}'", file, name);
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

std::vector<hsize_t> dimsOf(hid_t ds) {
    H space(H5Dget_space(ds), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> d(rank > 0 ? rank : 0);
    if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
    return d;
}

// What the existing link `name` points to (H5I_DATASET, H5I_GROUP, ...; H5I_BADID if
// it cannot be opened, e.g. a dangling soft link).
H5I_type_t objectType(hid_t loc, const std::string& name) {
    const hid_t o = H5Oopen(loc, name.c_str(), H5P_DEFAULT);
    if (o < 0) return H5I_BADID;
    const H5I_type_t t = H5Iget_type(o);
    H5Oclose(o);
    return t;
}

template <class T> hid_t nativeType();
template <> hid_t nativeType<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t nativeType<long long>() { return H5T_NATIVE_LLONG; }

// A numeric dataset `name` under `loc` with the expected shape (0 = any extent), read and
// converted to T by HDF5. Every failure names the file, the dataset and what was expected.
template <class T>
std::vector<T> readArray(hid_t loc, const std::string& name, const std::vector<hsize_t>& expect,
                         const std::string& path) {
    MARGINAL_CHECK(H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0, "{}: missing HDF5 dataset '{}'", path, name);
    MARGINAL_CHECK(objectType(loc, name) == H5I_DATASET, "{}: '{}' is not an HDF5 dataset", path, name);
    H ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
    MARGINAL_CHECK(ds.id >= 0, "{}: cannot open HDF5 dataset '{}'", path, name);
    {
        H type(H5Dget_type(ds), H5Tclose);
        const H5T_class_t cls = H5Tget_class(type);
        MARGINAL_CHECK(cls == H5T_FLOAT || cls == H5T_INTEGER, "{}: dataset '{}' is not numeric", path, name);
        if constexpr (std::is_integral_v<T>)
            MARGINAL_CHECK(cls == H5T_INTEGER, "{}: dataset '{}' must hold integers (node indices)", path, name);
    }
    const auto d = dimsOf(ds);
    MARGINAL_CHECK(d.size() == expect.size(), "{}: dataset '{}' has rank {}, expected {}", path, name, d.size(),
                   expect.size());
    size_t total = 1;
    for (size_t k = 0; k < d.size(); ++k) {
        MARGINAL_CHECK(expect[k] == 0 || d[k] == expect[k], "{}: dataset '{}' dimension {} is {}, expected {}", path,
                       name, k, d[k], expect[k]);
        total *= d[k];
    }
    std::vector<T> out(total);
    if (total)
        MARGINAL_CHECK(H5Dread(ds, nativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) >= 0,
                       "{}: cannot read HDF5 dataset '{}'", path, name);
    return out;
}

std::vector<double> readDoubles(hid_t loc, const std::string& name, std::vector<hsize_t> expect,
                                const std::string& path) {
    auto v = readArray<double>(loc, name, expect, path);
    for (double x : v) MARGINAL_CHECK(std::isfinite(x), "{}: dataset '{}' has non-finite entries", path, name);
    return v;
}

std::vector<long long> readInts(hid_t loc, const std::string& name, std::vector<hsize_t> expect, const std::string& path) {
    return readArray<long long>(loc, name, expect, path);
}

// An existing group (not a dataset) `name` under `loc`.
hid_t openGroup(hid_t loc, const std::string& name, const std::string& path) {
    MARGINAL_CHECK(H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0, "{}: missing HDF5 group '/{}'", path, name);
    MARGINAL_CHECK(objectType(loc, name) == H5I_GROUP, "{}: '/{}' is not an HDF5 group", path, name);
    const hid_t g = H5Gopen2(loc, name.c_str(), H5P_DEFAULT);
    MARGINAL_CHECK(g >= 0, "{}: cannot open HDF5 group '/{}'", path, name);
    return g;
}

// /parameters or /results: the lossless 'json' attribute written by us. A group without
// it (a file written by other tools) reads as an empty object; a group that is not one,
// or JSON that does not parse, is an error.
nlohmann::json readJsonGroup(hid_t file, const std::string& name, const std::string& path) {
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return nlohmann::json::object();
    H g(openGroup(file, name, path), H5Gclose);
    if (H5Aexists(g, "json") <= 0) return nlohmann::json::object();
    try {
        auto j = nlohmann::json::parse(readStringAttr(g, "json", path));
        MARGINAL_CHECK(j.is_object(), "{}: /{} attribute 'json' must hold a JSON object", path, name);
        return j;
    } catch (const nlohmann::json::exception&) {
        throw Error(fmt::format("{}: /{} attribute 'json' is not valid JSON", path, name));
    }
}

// Wall-clock measurements ("seconds") are left out of files: a file then depends only on
// its inputs, and the same command with the same seed writes the same bytes. The printed
// report (--json) still has them.
nlohmann::json withoutTimings(nlohmann::json obj) {
    if (obj.is_object()) obj.erase("seconds");
    return obj;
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
                check(g.id, "create group bonds");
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
                check(g.id, "create group angles");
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
        writeJsonGroup(file, "parameters", withoutTimings(f.parameters));
        writeJsonGroup(file, "results", withoutTimings(f.results));
        // Close (and so flush) before the rename: a failure here must not leave a file.
        const hid_t id = file.id;
        file.id = -1;
        check(H5Fclose(id), "write " + path.string());
    });
}

SystemFile readHdf5(const std::filesystem::path& path) {
    static QuietHdf5 quiet;
    const std::string ps = path.string();
    MARGINAL_CHECK(H5Fis_hdf5(path.c_str()) > 0, "{}: not an HDF5 file", ps);
    H file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    MARGINAL_CHECK(file.id >= 0, "{}: cannot open HDF5 file (truncated or damaged?)", ps);
    MARGINAL_CHECK(readStringAttr(file, "format", ps) == "marginal",
                   "{}: not a marginal HDF5 file (root attribute format must be 'marginal')", ps);
    const std::string kind = readStringAttr(file, "kind", ps);
    MARGINAL_CHECK(kind == "packing" || kind == "network", "{}: unknown kind '{}' (expected packing or network)", ps, kind);
    if (H5Aexists(file, "dimension") > 0) {
        H attr(H5Aopen(file, "dimension", H5P_DEFAULT), H5Aclose);
        long long dim = 0;
        MARGINAL_CHECK(H5Aread(attr, H5T_NATIVE_LLONG, &dim) >= 0, "{}: root attribute 'dimension' must be an integer",
                       ps);
        MARGINAL_CHECK(dim == 2, "{}: dimension {} is not supported yet (only 2)", ps, dim);
    }
    SystemFile f;
    const auto hc = readDoubles(file, "/cell", {2, 2}, ps);
    Mat<2> h;
    h << hc[0], hc[1], hc[2], hc[3];
    MARGINAL_CHECK(h.determinant() > 0.0, "{}: /cell must have a positive determinant (got {})", ps, h.determinant());
    const auto pos = readDoubles(file, "/positions", {0, 2}, ps);
    const Index n = static_cast<Index>(pos.size() / 2);
    MARGINAL_CHECK(n >= 1, "{}: /positions is empty (expected [N, 2] with N >= 1)", ps);
    Points<2> x = Eigen::Map<const Points<2>>(pos.data(), 2, n);
    if (kind == "packing") {
        Packing<2> p;
        p.cell = Cell<2>(h);
        p.positions = x;
        const auto r = readDoubles(file, "/radii", {static_cast<hsize_t>(n)}, ps);
        p.radii = Eigen::Map<const VecX>(r.data(), n);
        for (std::size_t i = 0; i < r.size(); ++i)
            MARGINAL_CHECK(r[i] > 0.0, "{}: /radii[{}] must be positive (got {})", ps, i, r[i]);
        f.system = std::move(p);
    } else {
        Network<2> net;
        net.cell = Cell<2>(h);
        net.positions = x;
        H g(openGroup(file, "bonds", ps), H5Gclose);
        const auto bi = readInts(file, "/bonds/i", {0}, ps);
        const hsize_t nb = bi.size();
        const auto bj = readInts(file, "/bonds/j", {nb}, ps);
        const auto l0 = readDoubles(file, "/bonds/rest_length", {nb}, ps);
        const auto k = readDoubles(file, "/bonds/stiffness", {nb}, ps);
        // image offsets are optional, as in the text format: without them, minimum image
        const bool images = H5Lexists(file, "/bonds/image", H5P_DEFAULT) > 0;
        const auto img = images ? readInts(file, "/bonds/image", {nb, 2}, ps) : std::vector<long long>();
        for (hsize_t b = 0; b < nb; ++b) {
            Bond<2> bond;
            bond.i = bi[b]; bond.j = bj[b];
            MARGINAL_CHECK(bond.i >= 0 && bond.i < n && bond.j >= 0 && bond.j < n,
                           "{}: bond {} joins nodes ({}, {}), expected indices in 0..{}", ps, b, bond.i, bond.j, n - 1);
            bond.restLength = l0[b]; bond.stiffness = k[b];
            MARGINAL_CHECK(bond.restLength >= 0.0, "{}: bond {} rest_length must be >= 0", ps, b);
            MARGINAL_CHECK(bond.stiffness >= 0.0, "{}: bond {} stiffness must be >= 0", ps, b);
            if (images) {
                bond.image << static_cast<int>(img[2 * b]), static_cast<int>(img[2 * b + 1]);
                bond.explicitImage = true;
            }
            MARGINAL_CHECK(bond.i != bond.j || !bond.image.isZero(),
                           "{}: bond {} joins node {} to itself (same periodic image)", ps, b, bond.i);
            net.bonds.push_back(bond);
        }
        if (H5Lexists(file, "angles", H5P_DEFAULT) > 0) {
            H ga(openGroup(file, "angles", ps), H5Gclose);
            const auto ai = readInts(file, "/angles/i", {0}, ps);
            const hsize_t na = ai.size();
            const auto aj = readInts(file, "/angles/j", {na}, ps);
            const auto ak = readInts(file, "/angles/k", {na}, ps);
            const auto kap = readDoubles(file, "/angles/kappa", {na}, ps);
            const auto th = readDoubles(file, "/angles/theta0", {na}, ps);
            for (hsize_t a = 0; a < na; ++a) {
                Angle an{ai[a], aj[a], ak[a], kap[a], th[a]};
                for (Index v : {an.i, an.j, an.k})
                    MARGINAL_CHECK(v >= 0 && v < n, "{}: angle {} has node index {}, expected 0..{}", ps, a, v, n - 1);
                MARGINAL_CHECK(an.i != an.j && an.k != an.j, "{}: angle {} vertex j must differ from i and k", ps, a);
                MARGINAL_CHECK(an.kappa >= 0.0, "{}: angle {} kappa must be >= 0", ps, a);
                net.angles.push_back(an);
            }
        }
        net.resolveImages();
        f.system = std::move(net);
    }
    f.parameters = readJsonGroup(file, "parameters", ps);
    f.results = readJsonGroup(file, "results", ps);
    return f;
}

}  // namespace marginal::io
