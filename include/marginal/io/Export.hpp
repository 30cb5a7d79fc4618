// Export of packings and networks to other programs' formats.
//  - LAMMPS data file (2D, atom_style sphere, two atom types: small = 1, large = 2), so
//    `read_data` in LAMMPS gives the same system (the cell must be upper triangular, as
//    LAMMPS's triclinic boxes are; a tilt |xy| > Lx/2 is reduced by an equivalent choice
//    of lattice vectors, which LAMMPS requires).
//  - Extended XYZ for OVITO / ASE (Lattice, Properties=species:S:1:pos:R:3:radius:R:1).
#pragma once

#include <string>

#include "marginal/io/SystemFile.hpp"

namespace marginal::io {

std::string formatLammps(const Packing<2>& p);
std::string formatXyz(const System& s);

}  // namespace marginal::io
