// Spring networks made from packings and lattices (SPEC 2.2; thesis ch. 2.1, 4, 5).
//
//  - PD (packing-derived): one node per non-rattler, one bond per contact between
//    non-rattlers, rest length = current contact length and stiffness = contact stiffness,
//    so the network starts unstressed and its linear response is that of the packing
//    "without pre-stress". Bonds carry explicit periodic image offsets (FORMATS.md), so
//    the network is valid whatever the cell shape.
//  - RC (randomly cut, biased): starting from a network (typically the PD network of a
//    strongly compressed packing, z ~ 6), remove one bond at a time, always one with the
//    largest z_i + z_j (z_i = bonds of node i); ties are broken uniformly at random with
//    Rng(seed, kCutStream). Bonds whose removal would leave a node with fewer than D + 1
//    bonds are never cut (unless allowLow), so the result has no rattlers. Stops at the
//    first bond count with z = 2 N_bonds / N_nodes <= target.
//  - Lattices: triangular and square lattices of unit springs at rest (tests, examples).
//  - Bond bending (SPEC 2.2, ch. 4.3): at every node, one angle spring between each pair
//    of bonds adjacent in angular order, at rest (theta0 = current angle).
#pragma once

#include <cstdint>
#include <vector>

#include "marginal/systems/Network.hpp"
#include "marginal/systems/Packing.hpp"

namespace marginal {

/// Rng stream of the tie breaking in network cutting (stream 1: initial positions).
inline constexpr std::uint64_t kCutStream = 2;

/// The PD network of a packing. `particleOfNode` (if given) receives, for every node,
/// the index of the particle it came from.
template <int D>
Network<D> pdNetwork(const Packing<D>& packing, double stiffness = 1.0,
                     std::vector<Index>* particleOfNode = nullptr);

struct CutOptions {
    double targetZ = 4.5;     ///< stop at z = 2 N_bonds / N_nodes <= targetZ
    std::uint64_t seed = 1;   ///< tie breaking
    bool allowLow = false;    ///< allow nodes with fewer than D + 1 bonds
};

struct CutReport {
    Index removed = 0;
    double zInitial = 0.0, zFinal = 0.0;
    Index nodesBelow = 0;     ///< nodes left with fewer than D + 1 bonds (allowLow only)
    std::vector<Index> removedBonds;  ///< indices (in the input bond list) in cutting order
};

/// Biased random cutting (RC) in place. Throws marginal::Error when the target cannot
/// be reached without nodes below D + 1 bonds (and allowLow is false).
template <int D>
CutReport cutNetwork(Network<D>& net, const CutOptions& opt);

/// Bond counts z_i [N] of every node.
template <int D>
std::vector<Index> bondCounts(const Network<D>& net);

/// Triangular lattice of nx x ny nodes (ny even), lattice constant a, springs k at rest.
Network<2> triangularLattice(Index nx, Index ny, double a = 1.0, double k = 1.0);
/// Square lattice (no diagonals) of nx x ny nodes, lattice constant a, springs k at rest.
Network<2> squareLattice(Index nx, Index ny, double a = 1.0, double k = 1.0);

/// Add an angle spring of stiffness kappa, at rest, between every two bonds adjacent in
/// angular order at each node (a node with two bonds gets one angle). Returns the number
/// of angles added.
Index addBendingAngles(Network<2>& net, double kappa);

}  // namespace marginal
