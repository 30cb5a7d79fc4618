// LAMMPS data and extended XYZ writers: see io/Export.hpp.
#include "marginal/io/Export.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace marginal::io {

namespace {
std::string num(double v) { return fmt::format("{:.17g}", v); }
}  // namespace

std::string formatLammps(const Packing<2>& p) {
    const auto& h0 = p.cell.matrix();
    MARGINAL_CHECK(h0(1, 0) == 0.0,
                   "LAMMPS export needs an upper-triangular cell (h21 = 0); this cell has h21 = {}", h0(1, 0));
    // LAMMPS wants the tilt xy in [-Lx/2, Lx/2]. Adding a multiple of the first lattice
    // vector to the second describes the same periodic lattice, so reduce the tilt that way.
    Mat<2> h = h0;
    h(0, 1) -= std::nearbyint(h(0, 1) / h(0, 0)) * h(0, 0);
    const Cell<2> cell(h);
    // atom types by radius, ascending (small = 1)
    std::map<double, int> types;
    for (Index i = 0; i < p.size(); ++i) types.emplace(p.radii[i], 0);
    int t = 0;
    for (auto& [r, id] : types) id = ++t;
    std::string out = "LAMMPS data file written by marginal (2D soft disks, atom_style sphere)\n\n";
    out += fmt::format("{} atoms\n{} atom types\n\n", p.size(), types.size());
    out += fmt::format("0 {} xlo xhi\n0 {} ylo yhi\n-0.5 0.5 zlo zhi\n", num(h(0, 0)), num(h(1, 1)));
    if (h(0, 1) != 0.0) out += fmt::format("{} 0 0 xy xz yz\n", num(h(0, 1)));
    out += "\nAtoms # sphere\n\n";
    for (Index i = 0; i < p.size(); ++i) {
        const Vec<2> x = cell.wrap(p.positions.col(i));
        // id type diameter density x y z  (density 1: masses do not matter for minimization)
        out += fmt::format("{} {} {} 1 {} {} 0\n", i + 1, types[p.radii[i]], num(2.0 * p.radii[i]), num(x[0]), num(x[1]));
    }
    return out;
}

std::string formatXyz(const System& s) {
    const bool packing = std::holds_alternative<Packing<2>>(s);
    const Cell<2>& cell = packing ? std::get<Packing<2>>(s).cell : std::get<Network<2>>(s).cell;
    const Points<2>& x = packing ? std::get<Packing<2>>(s).positions : std::get<Network<2>>(s).positions;
    const auto& h = cell.matrix();
    std::string out = fmt::format("{}\n", x.cols());
    out += fmt::format(
        "Lattice=\"{} {} 0 {} {} 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1 pbc=\"T T F\"\n",
        num(h(0, 0)), num(h(1, 0)), num(h(0, 1)), num(h(1, 1)));
    for (Index i = 0; i < x.cols(); ++i) {
        const Vec<2> w = cell.wrap(x.col(i));
        double r = 0.1;
        std::string sp = "N";
        if (packing) {
            r = std::get<Packing<2>>(s).radii[i];
            sp = r < 0.6 ? "S" : "L";
        }
        out += fmt::format("{} {} {} 0 {}\n", sp, num(w[0]), num(w[1]), num(r));
    }
    return out;
}

}  // namespace marginal::io
