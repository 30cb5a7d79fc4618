// Unit tests of the readers and writers (io/): exact round trips text <-> HDF5 for packings
// and networks (positions, radii, cell, bonds, angles bitwise), byte-identical HDF5 output
// for identical input, atomic writes, export formats, and the corpus of broken inputs in
// tests/corpus (each must fail with a marginal::Error naming the file, the line for text
// files, and what was expected).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include <gtest/gtest.h>

#include "marginal/core/Rng.hpp"
#include "marginal/io/Export.hpp"
#include "marginal/io/SystemFile.hpp"

using namespace marginal;
namespace fs = std::filesystem;

namespace {

const fs::path kCorpus = fs::path(MARGINAL_SOURCE_DIR) / "tests" / "corpus";
const fs::path kReference = fs::path(MARGINAL_REFERENCE_DIR);

// A fresh, empty scratch directory per test.
fs::path scratch(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("marginal-test-io-" + std::to_string(::getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Positions with full 53-bit mantissas, some outside the primary cell, in a tilted cell.
Packing<2> awkwardPacking() {
    Packing<2> p;
    Mat<2> h;
    h << 10.123456789012345, 3.3333333333333335, 0.0, 9.87654321098765;
    p.cell = Cell<2>(h);
    const Index n = 37;
    p.positions.resize(2, n);
    p.radii.resize(n);
    Rng rng(99);
    for (Index i = 0; i < n; ++i) {
        p.positions(0, i) = rng.uniform(-20.0, 20.0);
        p.positions(1, i) = rng.uniform(-1e-300, 1e-300) + rng.uniform(-5.0, 15.0);
        p.radii[i] = (i % 2 ? 0.7 : 0.5) * (1.0 + 1e-3 * rng.uniform());
    }
    p.positions(0, 0) = 5e-324;  // denormal: must survive too
    return p;
}

void expectSamePacking(const Packing<2>& a, const Packing<2>& b) {
    EXPECT_TRUE(a.cell.matrix() == b.cell.matrix());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a.positions == b.positions);
    EXPECT_TRUE(a.radii == b.radii);
}

void expectSameNetwork(const Network<2>& a, const Network<2>& b) {
    EXPECT_TRUE(a.cell.matrix() == b.cell.matrix());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a.positions == b.positions);
    ASSERT_EQ(a.bonds.size(), b.bonds.size());
    for (std::size_t k = 0; k < a.bonds.size(); ++k) {
        EXPECT_EQ(a.bonds[k].i, b.bonds[k].i);
        EXPECT_EQ(a.bonds[k].j, b.bonds[k].j);
        EXPECT_EQ(a.bonds[k].restLength, b.bonds[k].restLength);
        EXPECT_EQ(a.bonds[k].stiffness, b.bonds[k].stiffness);
        EXPECT_TRUE(a.bonds[k].image == b.bonds[k].image) << "bond " << k;
    }
    ASSERT_EQ(a.angles.size(), b.angles.size());
    for (std::size_t k = 0; k < a.angles.size(); ++k) {
        EXPECT_EQ(a.angles[k].i, b.angles[k].i);
        EXPECT_EQ(a.angles[k].j, b.angles[k].j);
        EXPECT_EQ(a.angles[k].k, b.angles[k].k);
        EXPECT_EQ(a.angles[k].kappa, b.angles[k].kappa);
        EXPECT_EQ(a.angles[k].theta0, b.angles[k].theta0);
    }
}

// text -> HDF5 -> text -> HDF5: every stage reproduces the system exactly, and the two
// HDF5 files of the same system are byte-identical.
void roundTrip(const io::SystemFile& start, const fs::path& dir) {
    io::write(dir / "a.h5", start);
    const auto h1 = io::read(dir / "a.h5");
    io::write(dir / "b.txt", h1);
    const auto t1 = io::read(dir / "b.txt");
    io::write(dir / "c.h5", t1);
    const auto h2 = io::read(dir / "c.h5");
    for (const auto* f : {&h1, &t1, &h2}) {
        ASSERT_EQ(f->isPacking(), start.isPacking());
        if (start.isPacking()) expectSamePacking(f->packing(), start.packing());
        else expectSameNetwork(f->network(), start.network());
    }
    EXPECT_EQ(io::formatText(h2.system), slurp(dir / "b.txt"));
    io::SystemFile bare = start;
    bare.parameters = bare.results = nlohmann::json::object();
    io::write(dir / "d.h5", bare);
    EXPECT_EQ(slurp(dir / "c.h5"), slurp(dir / "d.h5"));
}

}  // namespace

TEST(Io, TextRoundTripIsExact) {
    io::SystemFile f;
    f.system = awkwardPacking();
    const std::string text = io::formatText(f.system);
    const auto back = io::parseText(text, "memory");
    expectSamePacking(back.packing(), f.packing());
    EXPECT_EQ(io::formatText(back.system), text);
}

TEST(Io, PackingHdf5TextHdf5RoundTripIsExact) {
    io::SystemFile f;
    f.system = awkwardPacking();
    roundTrip(f, scratch("packing"));
}

TEST(Io, ReferencePackingRoundTripIsExact) {
    roundTrip(io::read(kReference / "packing-N128-p1e-3.txt"), scratch("ref-packing"));
}

TEST(Io, NetworkRoundTripsAreExact) {
    for (const char* name : {"pd-network-N128.txt", "triangular-8x8.txt"}) {
        SCOPED_TRACE(name);
        const auto f = io::read(kReference / name);
        ASSERT_TRUE(f.isNetwork());
        EXPECT_GT(f.network().bonds.size(), 100u);
        roundTrip(f, scratch(std::string("net-") + name));
    }
}

TEST(Io, NetworkWithAnglesAndImagesRoundTripIsExact) {
    auto f = io::read(kReference / "triangular-8x8.txt");
    auto& net = f.network();
    // bending angles at every node between its first two bonds, awkward numbers
    for (Index v = 0; v < net.size(); ++v) {
        std::vector<Index> nb;
        for (const auto& b : net.bonds) {
            if (b.i == v) nb.push_back(b.j);
            if (b.j == v) nb.push_back(b.i);
        }
        ASSERT_GE(nb.size(), 2u);
        net.angles.push_back({nb[0], v, nb[1], 1e-3 / 3.0, 2.0943951023931957 + 1e-17 * v});
    }
    // a bond across the boundary to an explicit far image
    Bond<2> b;
    b.i = 0; b.j = 5; b.restLength = 0.1; b.stiffness = 2.5;
    b.image << -1, 2;
    b.explicitImage = true;
    net.bonds.push_back(b);
    roundTrip(f, scratch("angles"));
}

// Bonds written without image offsets are resolved by minimum image on reading, and
// written back with explicit offsets; the bond vectors are unchanged.
TEST(Io, TextBondsWithoutOffsetsUseMinimumImage) {
    const auto f = io::parseText(
        "marginal-network 1\ndimension 2\ncell 10 0 0 10\nnodes 2\n0.5 0.5\n9.5 0.5\nbonds 1\n0 1 1.0 1.0\n", "mem");
    const auto& net = f.network();
    ASSERT_EQ(net.bonds.size(), 1u);
    EXPECT_EQ(net.bonds[0].image[0], -1);
    EXPECT_EQ(net.bonds[0].image[1], 0);
    EXPECT_NEAR(net.bondVector(net.bonds[0])[0], -1.0, 1e-14);
    EXPECT_NE(io::formatText(f.system).find("0 1 1 1 -1 0"), std::string::npos);
}

TEST(Io, CommentsBlankLinesAndCrlfAreAccepted) {
    const auto f = io::parseText(
        "# a packing\r\nmarginal-packing 1\r\n\r\ndimension 2   # 2D\r\ncell 6 0 0 6\r\nparticles 1\r\n"
        "  1.5 2.5 0.5 # one disk\r\n",
        "mem");
    ASSERT_TRUE(f.isPacking());
    EXPECT_EQ(f.packing().positions(0, 0), 1.5);
    EXPECT_EQ(f.packing().radii[0], 0.5);
}

TEST(Io, Hdf5KeepsParametersAndResultsButNotTimings) {
    const fs::path dir = scratch("params");
    io::SystemFile f;
    f.system = awkwardPacking();
    f.parameters = {{"seed", 7}, {"protocol", "pack"}, {"fire2", true}, {"code_version", "x.y"}};
    f.results = {{"pressure", 1.2345678901234567e-3}, {"stress", {{-1.0, 0.5}, {0.5, -2.0}}},
                 {"n_contacts", 64}, {"stages", "fire+newton"}, {"seconds", 12.5}};
    io::write(dir / "x.h5", f);
    const auto g = io::read(dir / "x.h5");
    EXPECT_EQ(g.parameters, f.parameters);
    auto expected = f.results;
    expected.erase("seconds");
    EXPECT_EQ(g.results, expected);
    // identical content but a different timing -> identical bytes
    f.results["seconds"] = 99.0;
    io::write(dir / "y.h5", f);
    EXPECT_EQ(slurp(dir / "x.h5"), slurp(dir / "y.h5"));
}

TEST(Io, ExtensionDecidesTheFormat) {
    EXPECT_TRUE(io::isHdf5Path("a/b.h5"));
    EXPECT_TRUE(io::isHdf5Path("B.HDF5"));
    EXPECT_FALSE(io::isHdf5Path("b.txt"));
    EXPECT_FALSE(io::isHdf5Path("b.h5.txt"));
    const fs::path dir = scratch("ext");
    io::SystemFile f;
    f.system = awkwardPacking();
    io::write(dir / "x.HDF5", f);
    EXPECT_EQ(slurp(dir / "x.HDF5").substr(1, 3), "HDF");
    io::write(dir / "x.dat", f);
    EXPECT_EQ(slurp(dir / "x.dat").substr(0, 16), "marginal-packing");
}

TEST(Io, AtomicWriteLeavesNothingOnFailure) {
    const fs::path dir = scratch("atomic");
    EXPECT_THROW(io::writeAtomic(dir / "out.txt",
                                 [](const fs::path& tmp) {
                                     std::ofstream(tmp) << "partial";
                                     throw Error("writer failed");
                                 }),
                 Error);
    EXPECT_TRUE(fs::is_empty(dir));
    EXPECT_THROW(io::writeFileAtomic(dir / "no-such-dir" / "out.txt", "x"), Error);
    EXPECT_TRUE(fs::is_empty(dir));
    io::writeFileAtomic(dir / "out.txt", "complete\n");
    EXPECT_EQ(slurp(dir / "out.txt"), "complete\n");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(Io, ReadingMissingFileFails) {
    EXPECT_THROW(io::read("/nonexistent/dir/x.txt"), Error);
    EXPECT_THROW(io::read("/nonexistent/dir/x.h5"), Error);
}

TEST(Io, LammpsExportReducesTiltAndWrapsPositions) {
    Packing<2> p = awkwardPacking();
    for (Index i = 0; i < p.size(); ++i) p.radii[i] = i % 2 ? 0.7 : 0.5;
    Mat<2> h;
    h << 10.0, 7.5, 0.0, 9.0;  // tilt 0.75 Lx: LAMMPS needs |xy| <= Lx/2
    p.cell = Cell<2>(h);
    const std::string data = io::formatLammps(p);
    EXPECT_NE(data.find("37 atoms"), std::string::npos);
    EXPECT_NE(data.find("2 atom types"), std::string::npos);
    EXPECT_NE(data.find("0 10 xlo xhi"), std::string::npos);
    EXPECT_NE(data.find("-2.5 0 0 xy xz yz"), std::string::npos);
    std::istringstream in(data.substr(data.find("Atoms # sphere")));
    std::string line;
    std::getline(in, line);
    int atoms = 0;
    Mat<2> hr;
    hr << 10.0, -2.5, 0.0, 9.0;
    const Cell<2> reduced(hr);
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        std::istringstream ls(line);
        long id, type;
        double d, rho, x, y, z;
        ASSERT_TRUE(ls >> id >> type >> d >> rho >> x >> y >> z) << line;
        const Index i = id - 1;
        EXPECT_EQ(type, p.radii[i] < 0.6 ? 1 : 2);
        EXPECT_EQ(d, 2.0 * p.radii[i]);
        // inside the reduced box, and the same point of the periodic lattice
        const Vec<2> s = reduced.inverse() * Vec<2>(x, y);
        EXPECT_GE(s[0], 0.0);
        EXPECT_LT(s[0], 1.0);
        EXPECT_GE(s[1], 0.0);
        EXPECT_LT(s[1], 1.0);
        EXPECT_LT(p.cell.minimumImage(Vec<2>(x, y) - p.positions.col(i)).norm(), 1e-9);
        ++atoms;
    }
    EXPECT_EQ(atoms, 37);
    Mat<2> lower;
    lower << 10.0, 0.0, 1.0, 9.0;
    p.cell = Cell<2>(lower);
    EXPECT_THROW(io::formatLammps(p), Error);
}

TEST(Io, XyzExportHasLatticeAndOneLinePerParticle) {
    io::SystemFile f = io::read(kReference / "packing-N64-p1e-2.txt");
    const std::string xyz = io::formatXyz(f.system);
    std::istringstream in(xyz);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "64");
    std::getline(in, line);
    EXPECT_NE(line.find("Lattice=\""), std::string::npos);
    EXPECT_NE(line.find("Properties=species:S:1:pos:R:3:radius:R:1"), std::string::npos);
    int count = 0;
    while (std::getline(in, line)) count += !line.empty();
    EXPECT_EQ(count, 64);
}

// Every file of the corpus fails to read with one line naming the file (and the line, for
// text files) and what was expected.
TEST(Io, CorpusOfBrokenInputsIsRejectedWithClearMessages) {
    std::ifstream manifest(kCorpus / "MANIFEST");
    ASSERT_TRUE(manifest.good());
    std::string row;
    int checked = 0, textFiles = 0, hdf5Files = 0;
    while (std::getline(manifest, row)) {
        if (row.empty() || row[0] == '#') continue;
        const auto a = row.find('|'), b = row.find('|', a + 1);
        ASSERT_NE(b, std::string::npos) << row;
        const std::string file = row.substr(0, a), line = row.substr(a + 1, b - a - 1), expect = row.substr(b + 1);
        const fs::path path = kCorpus / file;
        ASSERT_TRUE(fs::exists(path)) << file;
        const std::string prefix = path.string() + (line == "-" ? ": " : ":" + line + ": ");
        try {
            io::read(path);
            ADD_FAILURE() << file << ": read without error";
        } catch (const Error& e) {
            const std::string msg = e.what();
            EXPECT_EQ(msg.rfind(prefix, 0), 0u) << file << ": message should start with '" << prefix << "': " << msg;
            EXPECT_NE(msg.find(expect), std::string::npos) << file << ": expected '" << expect << "' in: " << msg;
            EXPECT_EQ(msg.find('\n'), std::string::npos) << file << ": one line: " << msg;
        }
        ++checked;
        (line == "-" ? hdf5Files : textFiles) += 1;
    }
    EXPECT_GE(textFiles, 40);
    EXPECT_GE(hdf5Files, 20);
    // every file in the corpus is listed
    int onDisk = 0;
    for (const char* sub : {"text", "hdf5"})
        for (const auto& e : fs::directory_iterator(kCorpus / sub)) onDisk += e.is_regular_file();
    EXPECT_EQ(onDisk, checked);
}
