// FORMATS.md text format for packings and networks. Errors name the file, the line
// and what was expected.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "marginal/io/SystemFile.hpp"

namespace marginal::io {

namespace {

// Tokenized input with line numbers; '#' comments and blank lines skipped.
class Lines {
public:
    Lines(const std::string& text, std::string name) : m_name(std::move(name)) {
        std::istringstream in(text);
        std::string line;
        int no = 0;
        while (std::getline(in, line)) {
            ++no;
            const auto hash = line.find('#');
            if (hash != std::string::npos) line.erase(hash);
            std::istringstream ls(line);
            std::vector<std::string> toks;
            std::string t;
            while (ls >> t) toks.push_back(t);
            if (!toks.empty()) m_lines.push_back({no, std::move(toks)});
        }
    }
    bool done() const { return m_pos >= m_lines.size(); }
    /// Number of (non-comment, non-blank) lines not read yet.
    std::size_t remaining() const { return m_lines.size() - m_pos; }
    /// First token of the next line, without consuming it ("" at the end).
    std::string peekWord() const { return done() ? std::string() : m_lines[m_pos].toks[0]; }
    [[noreturn]] void fail(const std::string& what, int line = -1) const {
        if (line < 0) line = done() ? (m_lines.empty() ? 1 : m_lines.back().no) : m_lines[m_pos].no;
        throw Error(fmt::format("{}:{}: {}", m_name, line, what));
    }
    const std::vector<std::string>& next(const std::string& expected) {
        if (done()) fail(fmt::format("unexpected end of file, expected {}", expected));
        m_last = m_lines[m_pos].no;
        return m_lines[m_pos++].toks;
    }
    int lastLine() const { return m_last; }
    double number(const std::string& tok, const std::string& what) const {
        // NOTE: no errno test: strtod sets ERANGE also for subnormal results, which are
        // valid (and must round-trip); overflow gives +-inf, rejected by isfinite.
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0' || !std::isfinite(v))
            fail(fmt::format("expected a number for {}, got '{}'", what, tok), m_last);
        return v;
    }
    long integer(const std::string& tok, const std::string& what) const {
        errno = 0;
        char* end = nullptr;
        const long v = std::strtol(tok.c_str(), &end, 10);
        if (end == tok.c_str() || *end != '\0' || errno == ERANGE)
            fail(fmt::format("expected an integer for {}, got '{}'", what, tok), m_last);
        return v;
    }
    /// A "keyword value..." line with exactly `count` values.
    const std::vector<std::string>& keyword(const std::string& key, std::size_t count) {
        const auto& t = next(fmt::format("'{}'", key));
        if (t[0] != key) fail(fmt::format("expected '{}', got '{}'", key, t[0]), m_last);
        if (t.size() != count + 1)
            fail(fmt::format("'{}' takes {} value(s), got {}", key, count, t.size() - 1), m_last);
        return t;
    }
    std::string m_name;

private:
    struct Line {
        int no;
        std::vector<std::string> toks;
    };
    std::vector<Line> m_lines;
    std::size_t m_pos = 0;
    int m_last = 0;
};

Cell<2> readCell(Lines& in) {
    const auto& t = in.keyword("cell", 4);
    // parse first: a number that throws inside Eigen's comma initializer would leave it
    // unfinished (an assertion in debug builds)
    const double h11 = in.number(t[1], "h11"), h12 = in.number(t[2], "h12");
    const double h21 = in.number(t[3], "h21"), h22 = in.number(t[4], "h22");
    Mat<2> h;
    h << h11, h12, h21, h22;
    if (!(h.determinant() > 0.0))
        in.fail(fmt::format("cell matrix must have a positive determinant (got {})", h.determinant()),
                in.lastLine());
    return Cell<2>(h);
}

void readHeader(Lines& in, const std::string& magic) {
    const auto& t = in.next("'" + magic + " 1'");
    if (t[0] != magic || t.size() != 2 || t[1] != "1")
        in.fail(fmt::format("expected '{} 1' as the first line", magic), in.lastLine());
    const auto& d = in.keyword("dimension", 1);
    const long dim = in.integer(d[1], "dimension");
    if (dim != 2) in.fail(fmt::format("dimension {} is not supported yet (only 2)", dim), in.lastLine());
}

// "key count" line; the count must not exceed the lines left in the file, so a truncated
// file or a wrong count is reported at the count line before anything is allocated.
Index readCount(Lines& in, const std::string& key, bool allowZero) {
    const auto& t = in.keyword(key, 1);
    const long n = in.integer(t[1], key + " count");
    if (n < (allowZero ? 0 : 1)) in.fail(fmt::format("'{}' count must be {} (got {})", key, allowZero ? ">= 0" : ">= 1", n), in.lastLine());
    if (static_cast<std::size_t>(n) > in.remaining())
        in.fail(fmt::format("'{} {}' but only {} line(s) follow (truncated file or wrong count?)", key, n,
                            in.remaining()),
                in.lastLine());
    return n;
}

Packing<2> parsePacking(Lines& in) {
    Packing<2> p;
    readHeader(in, "marginal-packing");
    p.cell = readCell(in);
    const Index n = readCount(in, "particles", false);
    p.positions.resize(2, n);
    p.radii.resize(n);
    for (Index i = 0; i < n; ++i) {
        const auto& t = in.next(fmt::format("particle {} of {} (x y radius)", i, n));
        if (t.size() != 3) in.fail(fmt::format("particle line needs 'x y radius', got {} value(s)", t.size()), in.lastLine());
        p.positions(0, i) = in.number(t[0], "x");
        p.positions(1, i) = in.number(t[1], "y");
        p.radii[i] = in.number(t[2], "radius");
        if (!(p.radii[i] > 0.0)) in.fail(fmt::format("radius must be positive (got {})", p.radii[i]), in.lastLine());
    }
    if (!in.done()) in.fail(fmt::format("unexpected content after the {} particle(s) (wrong count?)", n));
    return p;
}

Network<2> parseNetwork(Lines& in) {
    Network<2> net;
    readHeader(in, "marginal-network");
    net.cell = readCell(in);
    const Index n = readCount(in, "nodes", false);
    net.positions.resize(2, n);
    for (Index i = 0; i < n; ++i) {
        const auto& t = in.next(fmt::format("node {} of {} (x y)", i, n));
        if (t.size() != 2) in.fail(fmt::format("node line needs 'x y', got {} value(s)", t.size()), in.lastLine());
        net.positions(0, i) = in.number(t[0], "x");
        net.positions(1, i) = in.number(t[1], "y");
    }
    const Index nb = readCount(in, "bonds", true);
    for (Index b = 0; b < nb; ++b) {
        const auto& t = in.next(fmt::format("bond {} of {} (i j rest_length stiffness [nx ny])", b, nb));
        if (t.size() != 4 && t.size() != 6)
            in.fail(fmt::format("bond line needs 'i j rest_length stiffness [nx ny]', got {} value(s)", t.size()), in.lastLine());
        Bond<2> bond;
        bond.i = in.integer(t[0], "i");
        bond.j = in.integer(t[1], "j");
        if (bond.i < 0 || bond.i >= n || bond.j < 0 || bond.j >= n)
            in.fail(fmt::format("bond joins nodes ({}, {}), expected indices in 0..{}", bond.i, bond.j, n - 1),
                    in.lastLine());
        const bool zeroImage = t.size() == 4 || (in.integer(t[4], "nx") == 0 && in.integer(t[5], "ny") == 0);
        if (bond.i == bond.j && zeroImage) in.fail("bond joins a node to itself (same periodic image)", in.lastLine());
        bond.restLength = in.number(t[2], "rest_length");
        bond.stiffness = in.number(t[3], "stiffness");
        if (bond.restLength < 0.0) in.fail("rest_length must be >= 0", in.lastLine());
        if (bond.stiffness < 0.0) in.fail("stiffness must be >= 0", in.lastLine());
        if (t.size() == 6) {
            bond.image[0] = static_cast<int>(in.integer(t[4], "nx"));
            bond.image[1] = static_cast<int>(in.integer(t[5], "ny"));
            bond.explicitImage = true;
        }
        net.bonds.push_back(bond);
    }
    if (!in.done() && in.peekWord() != "angles")
        in.fail(fmt::format("unexpected content after the {} bond(s): expected 'angles' or the end of the file", nb));
    if (!in.done()) {
        const Index na = readCount(in, "angles", true);
        for (Index a = 0; a < na; ++a) {
            const auto& t = in.next(fmt::format("angle {} of {} (i j k kappa theta0)", a, na));
            if (t.size() != 5) in.fail(fmt::format("angle line needs 'i j k kappa theta0', got {} value(s)", t.size()), in.lastLine());
            Angle an;
            an.i = in.integer(t[0], "i");
            an.j = in.integer(t[1], "j");
            an.k = in.integer(t[2], "k");
            for (Index v : {an.i, an.j, an.k})
                if (v < 0 || v >= n)
                    in.fail(fmt::format("angle node index {} out of range, expected 0..{}", v, n - 1), in.lastLine());
            if (an.i == an.j || an.k == an.j) in.fail("angle vertex j must differ from i and k", in.lastLine());
            an.kappa = in.number(t[3], "kappa");
            an.theta0 = in.number(t[4], "theta0");
            if (an.kappa < 0.0) in.fail("kappa must be >= 0", in.lastLine());
            net.angles.push_back(an);
        }
    }
    if (!in.done()) in.fail("unexpected content after the last section");
    net.resolveImages();
    return net;
}

std::string num(double v) { return fmt::format("{:.17g}", v); }

}  // namespace

SystemFile parseText(const std::string& text, const std::string& name) {
    Lines in(text, name);
    if (in.done()) in.fail("empty file: expected 'marginal-packing 1' or 'marginal-network 1'", 1);
    SystemFile f;
    // peek at the magic word
    Lines peek = in;
    const auto& first = peek.next("header");
    if (first[0] == "marginal-packing") f.system = parsePacking(in);
    else if (first[0] == "marginal-network") f.system = parseNetwork(in);
    else in.fail(fmt::format("expected 'marginal-packing 1' or 'marginal-network 1', got '{}'", first[0]));
    return f;
}

SystemFile readText(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    MARGINAL_CHECK(in.good(), "{}: cannot open file for reading", path.string());
    std::stringstream ss;
    ss << in.rdbuf();
    return parseText(ss.str(), path.string());
}

std::string formatText(const System& system) {
    std::string out;
    auto cellLine = [](const Cell<2>& c) {
        const auto& h = c.matrix();
        return fmt::format("cell {} {} {} {}\n", num(h(0, 0)), num(h(0, 1)), num(h(1, 0)), num(h(1, 1)));
    };
    if (const auto* p = std::get_if<Packing<2>>(&system)) {
        out += "marginal-packing 1\ndimension 2\n" + cellLine(p->cell);
        out += fmt::format("particles {}\n", p->size());
        for (Index i = 0; i < p->size(); ++i)
            out += fmt::format("{} {} {}\n", num(p->positions(0, i)), num(p->positions(1, i)), num(p->radii[i]));
    } else {
        const auto& n = std::get<Network<2>>(system);
        out += "marginal-network 1\ndimension 2\n" + cellLine(n.cell);
        out += fmt::format("nodes {}\n", n.size());
        for (Index i = 0; i < n.size(); ++i)
            out += fmt::format("{} {}\n", num(n.positions(0, i)), num(n.positions(1, i)));
        out += fmt::format("bonds {}\n", n.bonds.size());
        for (const auto& b : n.bonds)
            out += fmt::format("{} {} {} {} {} {}\n", b.i, b.j, num(b.restLength), num(b.stiffness), b.image[0], b.image[1]);
        if (!n.angles.empty()) {
            out += fmt::format("angles {}\n", n.angles.size());
            for (const auto& a : n.angles)
                out += fmt::format("{} {} {} {} {}\n", a.i, a.j, a.k, num(a.kappa), num(a.theta0));
        }
    }
    return out;
}

}  // namespace marginal::io
