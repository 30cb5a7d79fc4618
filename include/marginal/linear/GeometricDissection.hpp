// Geometric nested dissection of a graph embedded in a periodic cell: the fill-reducing
// ordering for Hessians of packings and networks, whose nodes have positions and whose
// couplings are short (contacts, bonds), computed from the positions instead of by graph
// partitioning (METIS).
//
// The nodes carry fractional coordinates s in [0, 1)^D of the cell. An edge whose
// endpoints differ by more than 1/2 in some s_a crosses the periodic boundary in direction
// a. Dissection:
//  1. the torus is opened: for each direction a, a minimum vertex cover of the edges
//     across the boundary in a forms (together) the root separator, eliminated last;
//     what remains has no edge across any boundary, and its coordinates are continuous;
//  2. recursively, a node set is cut across the longest extent of its bounding box (in
//     length units: s_a times the cell width w_a), at a few positions around the median;
//     the separator is a minimum vertex cover of the edges between the two sides, the
//     smallest of the candidates kept, and eliminated after both halves; sets of at most
//     leafSize nodes are leaves.
// The result is a constraint set per node (children before parents, leaves first), for
// a constrained minimum-degree ordering (CAMD) that orders the nodes within each set: the
// scheme of CHOLMOD's NESDIS, with the partitioning done by coordinates.
//
// Cost O(N log N) (one selection and one scan of the edges per level): at N = 65536
// about a tenth of METIS's time on the same graph. Quality: the separators of a
// coordinate cut through a contact network are one layer of particles, like METIS's.
// Any node set and any edges give a valid ordering; long edges (or nodes far from their
// neighbours) only make the separators larger, never the factorization wrong.
#pragma once

#include <utility>
#include <vector>

#include "marginal/core/Types.hpp"

namespace marginal {

/// Constraint sets (0, 1, ...: the order of elimination) of a geometric nested
/// dissection. adjStart / adj: symmetric adjacency without self loops (node u's
/// neighbours adj[adjStart[u] .. adjStart[u + 1])); s: fractional coordinates [D, n] in
/// [0, 1); widths: the cell's widths along its lattice directions [D].
/// The symmetric adjacency without self loops (geometricDissection's input) of an
/// upper-triangle pattern (start, index: blockPattern in SparseCholesky.hpp), restricted to
/// the pattern nodes u with keep[u] >= 0 and renumbered to keep[u]; an empty keep keeps
/// every node as it is.
void patternAdjacency(const std::vector<int>& start, const std::vector<int>& index, const std::vector<int>& keep,
                      std::vector<int>& adjStart, std::vector<int>& adj);

/// A minimum vertex cover of a bipartite graph given by its edges (left u, right v; no
/// node both a left and a right end): the fewest nodes that touch every edge, by König's
/// theorem (a maximum matching by augmenting paths, then Z = the nodes reachable from the
/// unmatched left nodes by alternating paths; the cover is (left \ Z) + (right n Z)).
/// Returned as its left nodes, then its right nodes, each in the order they first appear
/// in the edge list (deterministic); checked to touch every edge. `local` is scratch
/// indexed by node (larger than every node id): every entry -1 on entry, and so again on
/// return.
std::vector<int> minimumVertexCover(const std::vector<std::pair<int, int>>& edges, std::vector<int>& local);

std::vector<int> geometricDissection(const std::vector<int>& adjStart, const std::vector<int>& adj, const MatX& s,
                                     const VecX& widths, int leafSize = 64);

}  // namespace marginal
