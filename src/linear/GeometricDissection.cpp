// Geometric nested dissection: see include/marginal/linear/GeometricDissection.hpp.
#include "marginal/linear/GeometricDissection.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <cstdio>
#include <cstdlib>

#include "marginal/core/Check.hpp"

namespace marginal {

namespace {

class Dissection {
public:
    Dissection(const std::vector<int>& adjStart, const std::vector<int>& adj, const MatX& s, const VecX& widths,
               int leafSize)
        : m_start(adjStart), m_adj(adj), m_s(s), m_w(widths), m_leaf(std::max(1, leafSize)),
          m_set(static_cast<std::size_t>(s.cols()), -1), m_tag(static_cast<std::size_t>(s.cols()), kFree),
          m_local(static_cast<std::size_t>(s.cols()), -1) {}

    std::vector<int> run() {
        const int n = static_cast<int>(m_s.cols());
        const int D = static_cast<int>(m_s.rows());
        // 1. open the torus, one direction after the other: the edges across the boundary
        //    in direction a join the upper side (s_a >= 1/2) to the lower; a minimum vertex
        //    cover of them is removed
        std::vector<int> root;
        for (int a = 0; a < D; ++a) {
            std::vector<std::pair<int, int>> cut;
            for (int u = 0; u < n; ++u) {
                if (m_tag[u] == kRemoved || m_s(a, u) < 0.5) continue;
                for (int q = m_start[u]; q < m_start[u + 1]; ++q) {
                    const int v = m_adj[q];
                    if (m_tag[v] != kRemoved && std::abs(m_s(a, u) - m_s(a, v)) > 0.5) cut.emplace_back(u, v);
                }
            }
            for (int u : minimumCover(cut)) {
                m_tag[u] = kRemoved;
                root.push_back(u);
            }
        }
        std::vector<int> rest;
        for (int u = 0; u < n; ++u)
            if (m_tag[u] != kRemoved) rest.push_back(u);
        // 2. the rest, recursively; the root separator last
        dissect(rest);
        const int last = m_next++;
        for (int u : root) m_set[u] = last;
        return m_set;
    }

private:
    static constexpr int kFree = -1, kRemoved = -2;
    static constexpr int kCandidates = 5;     // cut positions tried per level
    static constexpr double kSpread = 0.08;  // around the median: quantiles 0.5 +- kSpread

    void dissect(std::vector<int>& nodes) {
        if (static_cast<int>(nodes.size()) <= m_leaf) {
            const int set = m_next++;
            for (int u : nodes) m_set[u] = set;
            return;
        }
        const int D = static_cast<int>(m_s.rows());
        // the cut: across the longest extent (in length units: s_a times the cell width), a
        // few positions around the median (quantiles 0.5 +- kSpread); the one with the
        // smallest separator is kept: a minimum vertex cover of the edges between the two
        // sides (the factorization's cost grows with the cube of the separators; a modest
        // imbalance costs little). Trying the other axes too gained < 1 % in flops at
        // N = 65536 for 50 % more time. Ties broken by node index: deterministic.
        std::vector<double> extent(D);
        double longest = 0.0;
        for (int a = 0; a < D; ++a) {
            double lo = 1.0, hi = 0.0;
            for (int u : nodes) {
                lo = std::min(lo, m_s(a, u));
                hi = std::max(hi, m_s(a, u));
            }
            extent[a] = (hi - lo) * m_w[a];
            longest = std::max(longest, extent[a]);
        }
        const std::size_t n = nodes.size();
        const std::size_t k0 = static_cast<std::size_t>(static_cast<double>(n) * (0.5 - kSpread)), k1 = n - k0;
        std::size_t half = n / 2;
        std::vector<int> sep, bestOrder;
        bool have = false;
        for (int axis = 0; axis < D; ++axis) {
            if (extent[axis] < longest || have) continue;
            auto before = [&](int u, int v) {
                return m_s(axis, u) != m_s(axis, v) ? m_s(axis, u) < m_s(axis, v) : u < v;
            };
            std::nth_element(nodes.begin(), nodes.begin() + static_cast<std::ptrdiff_t>(k0), nodes.end(), before);
            std::nth_element(nodes.begin() + static_cast<std::ptrdiff_t>(k0),
                             nodes.begin() + static_cast<std::ptrdiff_t>(k1), nodes.end(), before);
            std::sort(nodes.begin() + static_cast<std::ptrdiff_t>(k0), nodes.begin() + static_cast<std::ptrdiff_t>(k1),
                      before);
            for (int c = 0; c < kCandidates; ++c) {
                const std::size_t k = k0 + (k1 - k0) * static_cast<std::size_t>(c) / (kCandidates - 1);
                const int tLo = m_nextTag++, tHi = m_nextTag++;
                for (std::size_t t = 0; t < n; ++t) m_tag[nodes[t]] = t < k ? tLo : tHi;
                std::vector<std::pair<int, int>> cut;
                for (std::size_t t = 0; t < k; ++t) {
                    const int u = nodes[t];
                    for (int q = m_start[u]; q < m_start[u + 1]; ++q)
                        if (m_tag[m_adj[q]] == tHi) cut.emplace_back(u, m_adj[q]);
                }
                std::vector<int> cover = minimumCover(cut);
                if (!have || cover.size() < sep.size()) {
                    sep = std::move(cover);
                    half = k;
                    bestOrder = nodes;
                    have = true;
                }
            }
        }
        nodes = std::move(bestOrder);
        for (int u : sep) m_tag[u] = kRemoved;
        std::vector<int> lo, hi;
        lo.reserve(half);
        hi.reserve(nodes.size() - half);
        for (std::size_t k = 0; k < nodes.size(); ++k)
            if (m_tag[nodes[k]] != kRemoved) (k < half ? lo : hi).push_back(nodes[k]);
        nodes.clear();
        nodes.shrink_to_fit();
        dissect(lo);
        dissect(hi);
        const int set = m_next++;
        for (int u : sep) m_set[u] = set;
    }

    std::vector<int> minimumCover(const std::vector<std::pair<int, int>>& edges) {
        return minimumVertexCover(edges, m_local);
    }

    const std::vector<int>& m_start;
    const std::vector<int>& m_adj;
    const MatX& m_s;
    const VecX& m_w;
    int m_leaf;
    std::vector<int> m_set, m_tag, m_local;
    int m_next = 0, m_nextTag = 0;
};

}  // namespace

std::vector<int> minimumVertexCover(const std::vector<std::pair<int, int>>& edges, std::vector<int>& local) {
    std::vector<int> left, right;
    for (const auto& [u, v] : edges) {
        if (local[u] < 0) {
            local[u] = static_cast<int>(left.size());
            left.push_back(u);
        }
        if (local[v] < 0) {
            local[v] = static_cast<int>(right.size());
            right.push_back(v);
        }
    }
    const int nl = static_cast<int>(left.size()), nr = static_cast<int>(right.size());
    std::vector<int> start(nl + 1, 0), to(edges.size());
    for (const auto& e : edges) ++start[local[e.first] + 1];
    for (int k = 0; k < nl; ++k) start[k + 1] += start[k];
    {
        std::vector<int> fill(start.begin(), start.end() - 1);
        for (const auto& [u, v] : edges) to[fill[local[u]]++] = local[v];
    }
    for (int u : left) local[u] = -1;
    for (int v : right) local[v] = -1;
    std::vector<int> matchL(nl, -1), matchR(nr, -1), seen(nr, -1);
    // augmenting path from left vertex l (iterative depth-first search)
    std::vector<std::pair<int, int>> stack;  // (left vertex, next edge)
    for (int l0 = 0; l0 < nl; ++l0) {
        stack.assign(1, {l0, start[l0]});
        bool found = false;
        while (!stack.empty() && !found) {
            auto& [l, q] = stack.back();
            if (q == start[l + 1]) {
                stack.pop_back();
                continue;
            }
            const int r = to[q++];
            if (seen[r] == l0) continue;
            seen[r] = l0;
            if (matchR[r] < 0) {
                // flip the path: every left vertex on the stack takes the right vertex
                // it went to (the one before its next edge)
                int rr = r;
                for (auto it = stack.rbegin(); it != stack.rend(); ++it) {
                    const int lv = it->first;
                    const int prev = matchL[lv];
                    matchL[lv] = rr;
                    matchR[rr] = lv;
                    rr = prev;
                }
                found = true;
            } else {
                stack.push_back({matchR[r], start[matchR[r]]});
            }
        }
    }
    std::vector<char> zl(nl, 0), zr(nr, 0);
    std::vector<int> queue;
    for (int l = 0; l < nl; ++l)
        if (matchL[l] < 0) {
            zl[l] = 1;
            queue.push_back(l);
        }
    for (std::size_t h = 0; h < queue.size(); ++h) {
        const int l = queue[h];
        for (int q = start[l]; q < start[l + 1]; ++q) {
            const int r = to[q];
            if (zr[r] || matchL[l] == r) continue;
            zr[r] = 1;
            const int l2 = matchR[r];
            if (l2 >= 0 && !zl[l2]) {
                zl[l2] = 1;
                queue.push_back(l2);
            }
        }
    }
    std::vector<int> cover;
    for (int l = 0; l < nl; ++l)
        if (!zl[l]) cover.push_back(left[l]);
    for (int r = 0; r < nr; ++r)
        if (zr[r]) cover.push_back(right[r]);
    // every edge touched: its left end outside Z, or its right end in Z (König)
    for (const auto& [u, v] : edges) local[u] = local[v] = 0;
    for (int u : cover) local[u] = 1;
    bool covered = true;
    for (const auto& [u, v] : edges) covered = covered && (local[u] == 1 || local[v] == 1);
    for (const auto& [u, v] : edges) local[u] = local[v] = -1;
    MARGINAL_CHECK(covered, "minimum vertex cover: an edge is not covered (a node both a left and a right end?)");
    return cover;
}

void patternAdjacency(const std::vector<int>& start, const std::vector<int>& index, const std::vector<int>& keep,
                      std::vector<int>& adjStart, std::vector<int>& adj) {
    const int nn = static_cast<int>(start.size()) - 1;
    MARGINAL_CHECK(keep.empty() || static_cast<int>(keep.size()) == nn, "pattern adjacency: {} entries of keep for {} nodes",
                   keep.size(), nn);
    auto id = [&](int u) { return keep.empty() ? u : keep[u]; };
    int nk = 0;
    for (int u = 0; u < nn; ++u) nk = std::max(nk, id(u) + 1);
    adjStart.assign(nk + 1, 0);
    auto edges = [&](auto&& visit) {
        for (int c = 0; c < nn; ++c)
            for (int q = start[c]; q < start[c + 1]; ++q) {
                const int u = id(c), v = id(index[q]);
                if (u >= 0 && v >= 0 && u != v) visit(u, v);
            }
    };
    edges([&](int u, int v) {
        ++adjStart[u + 1];
        ++adjStart[v + 1];
    });
    for (int k = 0; k < nk; ++k) adjStart[k + 1] += adjStart[k];
    adj.resize(adjStart[nk]);
    std::vector<int> fill(adjStart.begin(), adjStart.end() - 1);
    edges([&](int u, int v) {
        adj[fill[u]++] = v;
        adj[fill[v]++] = u;
    });
}

std::vector<int> geometricDissection(const std::vector<int>& adjStart, const std::vector<int>& adj, const MatX& s,
                                     const VecX& widths, int leafSize) {
    const Index n = s.cols();
    MARGINAL_CHECK(static_cast<Index>(adjStart.size()) == n + 1, "geometric dissection: {} adjacency starts for {} nodes",
                   adjStart.size(), n);
    MARGINAL_CHECK(widths.size() == s.rows(), "geometric dissection: {} widths for dimension {}", widths.size(),
                   s.rows());
    if (n == 0) return {};
    return Dissection(adjStart, adj, s, widths, leafSize).run();
}

}  // namespace marginal
