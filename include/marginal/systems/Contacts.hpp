// Contact networks: the list of interacting pairs of a configuration, coordination and
// iterative rattler removal (SPEC 1).
#pragma once

#include <vector>

#include "marginal/core/Types.hpp"

namespace marginal {

/// One interacting pair, i < j for contacts found by search; r = r_j - r_i.
template <int D>
struct PairContact {
    Index i = 0, j = 0;
    Vec<D> r = Vec<D>::Zero();
    double restLength = 0.0;  ///< R_i + R_j (contact) or l0 (spring)
    double stiffness = 1.0;
};

/// Iterative rattler removal: repeatedly mark particles with fewer than `minContacts`
/// (D + 1) contacts among the unmarked ones, until none is left.
/// Returns the mask (true = rattler).
template <int D>
std::vector<bool> findRattlers(Index n, const std::vector<PairContact<D>>& contacts,
                               int minContacts = D + 1) {
    std::vector<int> z(n, 0);
    for (const auto& c : contacts) { ++z[c.i]; ++z[c.j]; }
    std::vector<bool> rattler(n, false);
    std::vector<Index> stack;
    for (Index i = 0; i < n; ++i)
        if (z[i] < minContacts) { rattler[i] = true; stack.push_back(i); }
    // adjacency for propagation
    std::vector<Index> start(n + 1, 0), adj(2 * contacts.size());
    for (const auto& c : contacts) { ++start[c.i + 1]; ++start[c.j + 1]; }
    for (Index i = 0; i < n; ++i) start[i + 1] += start[i];
    {
        std::vector<Index> fill(start.begin(), start.end() - 1);
        for (const auto& c : contacts) { adj[fill[c.i]++] = c.j; adj[fill[c.j]++] = c.i; }
    }
    while (!stack.empty()) {
        const Index r = stack.back();
        stack.pop_back();
        for (Index q = start[r]; q < start[r + 1]; ++q) {
            const Index j = adj[q];
            if (rattler[j]) continue;
            if (--z[j] < minContacts) { rattler[j] = true; stack.push_back(j); }
        }
    }
    return rattler;
}

/// Contacts between non-rattlers only.
template <int D>
std::vector<PairContact<D>> withoutRattlers(const std::vector<PairContact<D>>& contacts,
                                            const std::vector<bool>& rattler) {
    std::vector<PairContact<D>> out;
    out.reserve(contacts.size());
    for (const auto& c : contacts)
        if (!rattler[c.i] && !rattler[c.j]) out.push_back(c);
    return out;
}

}  // namespace marginal
