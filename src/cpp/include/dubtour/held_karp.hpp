// Held–Karp over orders: the optimal tour of a generalised TSP (one node per target) on a
// sampled graph, for a handful of targets.
//
// The nodes are numbered target by target (target i's at [offsets[i], offsets[i + 1])), and
// link[u * N + v] is the leg from node u's exit to node v's entry. Open tour (a depot): the
// tour is depot -> one node of every target -> goal, priced by first[v] and last[u]; one
// source. Closed tour: target 0 is fixed as the first (a cycle has no start), every one of its
// nodes is a source s and the tour closes back to s. The programme is over (subset of the free
// targets, source, last node):
//
//   cost(M, s, v) = min over u of nodes of M \ {t(v)}: cost(M \ {t(v)}, s, u) + link[u][v],
//
// one subset layer (by size) after the other; the masks of a layer read only the layer below,
// so they are split between threads. The min-plus step runs over the nodes of targets in the
// smaller subset (u) and of the target added (v) only, v innermost and contiguous. The order
// is recovered by recomputation: the same sums in the same arithmetic, so the predecessor is
// the first u whose sum equals the stored cost exactly. Memory: 2^m x S x (free nodes)
// doubles (m free targets: n open, n - 1 closed), no parent array.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "dubtour/parallel.hpp"

namespace dubtour {

// The callers' limits (dubtour.order.EXACT_OPEN_TARGETS, EXACT_TARGETS).
constexpr std::size_t kHeldKarpOpenTargets = 10;
constexpr std::size_t kHeldKarpClosedTargets = 8;

// The sampled graph as the programme reads it (views, not owned).
struct HeldKarpGraph {
    std::vector<std::size_t> offsets;  // n + 1: target i's nodes at [offsets[i], offsets[i+1])
    const double* link = nullptr;      // N x N, row-major
    const double* first = nullptr;     // N, depot -> v (null: a closed tour)
    const double* last = nullptr;      // N, u -> goal (null: a closed tour)

    std::size_t targets() const { return offsets.size() - 1; }
    std::size_t nodes() const { return offsets.back(); }
    bool closed() const { return first == nullptr; }
};

struct HeldKarpResult {
    double length = std::numeric_limits<double>::infinity();  // legs only; inf: no tour
    std::vector<std::int64_t> order;  // targets in flight order (closed: from target 0)
    std::vector<std::int64_t> nodes;  // the node flown at each of them
};

namespace held_karp_detail {

constexpr double kNoTour = std::numeric_limits<double>::infinity();

// The programme's shape: free targets (all when open, 1.. when closed), their nodes at
// [base, N), sources; init[s * N + v] the first leg to v, close[s * N + u] the last from u.
struct Layout {
    std::size_t free = 0, base = 0, width = 0, sources = 0, N = 0;
    std::vector<std::size_t> lo, hi;  // per free target: its node range
    std::vector<double> init, close;
};

inline Layout layout_of(const HeldKarpGraph& g) {
    Layout L;
    const std::size_t skip = g.closed() ? 1 : 0;
    L.N = g.nodes();
    L.free = g.targets() - skip;
    L.base = g.offsets[skip];
    L.width = L.N - L.base;
    L.sources = g.closed() ? g.offsets[1] : 1;
    for (std::size_t j = skip; j < g.targets(); ++j) {
        L.lo.push_back(g.offsets[j]);
        L.hi.push_back(g.offsets[j + 1]);
    }
    L.init.assign(L.sources * L.N, kNoTour);
    L.close.assign(L.sources * L.N, kNoTour);
    for (std::size_t s = 0; s < L.sources; ++s)
        for (std::size_t v = L.base; v < L.N; ++v) {
            L.init[s * L.N + v] = g.closed() ? g.link[s * L.N + v] : g.first[v];
            L.close[s * L.N + v] = g.closed() ? g.link[v * L.N + s] : g.last[v];
        }
    return L;
}

inline void check_size(const HeldKarpGraph& g) {
    if (g.offsets.size() < 2) throw std::invalid_argument("held_karp: no targets");
    if ((g.first == nullptr) != (g.last == nullptr))
        throw std::invalid_argument("held_karp: first and last legs: both or neither");
    const std::size_t n = g.targets();
    const std::size_t cap = g.closed() ? kHeldKarpClosedTargets : kHeldKarpOpenTargets;
    if (n < (g.closed() ? 2u : 1u) || n > cap)
        throw std::invalid_argument(
            "held_karp: " + std::to_string(n) + " targets in a " +
            (g.closed() ? "closed tour" : "tour with a depot") + "; expected " +
            (g.closed() ? "2" : "1") + " to " + std::to_string(cap));
    for (std::size_t i = 0; i < n; ++i)
        if (g.offsets[i + 1] <= g.offsets[i])
            throw std::invalid_argument("held_karp: target " + std::to_string(i) +
                                        " has no nodes");
}

// Row (mask, s) of the table: cost of every free node as the last one.
struct Table {
    const Layout& L;
    std::vector<double> cost;
    explicit Table(const Layout& l)
        : L(l), cost((std::size_t{1} << l.free) * l.sources * l.width, kNoTour) {}
    double* row(std::size_t mask, std::size_t s) {
        return cost.data() + (mask * L.sources + s) * L.width - L.base;
    }
};

// The min-plus step into row (mask, s) at the nodes of free target t, from mask \ {t}.
inline void step(Table& T, const double* link, std::size_t mask, std::size_t s, std::size_t t) {
    const Layout& L = T.L;
    const std::size_t prev = mask ^ (std::size_t{1} << t), lo = L.lo[t], k = L.hi[t] - lo;
    double* __restrict acc = T.row(mask, s) + lo;
    const double* from = T.row(prev, s);
    for (std::size_t j = 0; j < L.free; ++j) {
        if (!((prev >> j) & 1)) continue;
        for (std::size_t u = L.lo[j]; u < L.hi[j]; ++u) {
            const double ru = from[u];
            if (!(ru < kNoTour)) continue;
            const double* __restrict row = link + u * L.N + lo;
            for (std::size_t v = 0; v < k; ++v) {
                const double x = ru + row[v];
                acc[v] = x < acc[v] ? x : acc[v];
            }
        }
    }
}

// Every layer of subsets from the single targets up.
inline void fill(Table& T, const double* link, unsigned workers) {
    const Layout& L = T.L;
    std::vector<std::vector<std::size_t>> layers(L.free + 1);
    for (std::size_t mask = 1; mask < (std::size_t{1} << L.free); ++mask)
        layers[__builtin_popcountll(mask)].push_back(mask);
    for (std::size_t t = 0; t < L.free; ++t)
        for (std::size_t s = 0; s < L.sources; ++s)
            for (std::size_t v = L.lo[t]; v < L.hi[t]; ++v)
                T.row(std::size_t{1} << t, s)[v] = L.init[s * L.N + v];
    for (std::size_t size = 2; size <= L.free; ++size) {
        const auto& masks = layers[size];
        parallel_for(masks.size() * L.sources, workers, 4, [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) {
                const std::size_t mask = masks[i / L.sources], s = i % L.sources;
                for (std::size_t t = 0; t < L.free; ++t)
                    if ((mask >> t) & 1) step(T, link, mask, s, t);
            }
        });
    }
}

// The free target of node v.
inline std::size_t target_of(const Layout& L, std::size_t v) {
    std::size_t t = 0;
    while (v >= L.hi[t]) ++t;
    return t;
}

// Walks back from (full, s, v): the predecessor of each node is the first u whose sum
// reproduces the stored cost.
inline std::vector<std::size_t> walk_back(Table& T, const double* link, std::size_t s,
                                          std::size_t v) {
    const Layout& L = T.L;
    std::vector<std::size_t> seq{v};
    std::size_t mask = (std::size_t{1} << L.free) - 1;
    while (true) {
        const double c = T.row(mask, s)[v];
        mask ^= std::size_t{1} << target_of(L, v);
        if (mask == 0) break;
        const double* from = T.row(mask, s);
        std::size_t found = L.N;
        for (std::size_t u = L.base; u < L.N && found == L.N; ++u)
            if (((mask >> target_of(L, u)) & 1) && from[u] + link[u * L.N + v] == c) found = u;
        if (found == L.N) throw std::logic_error("held_karp: no predecessor reproduces a cost");
        seq.push_back(v = found);
    }
    return {seq.rbegin(), seq.rend()};
}

}  // namespace held_karp_detail

// The optimal tour over the graph's nodes (ties: the lowest source, then the lowest last node;
// inside, the lowest predecessor). workers: threads (0: every core).
inline HeldKarpResult held_karp(const HeldKarpGraph& g, unsigned workers = 1) {
    using namespace held_karp_detail;
    check_size(g);
    const Layout L = layout_of(g);
    Table T(L);
    fill(T, g.link, workers);
    const std::size_t full = (std::size_t{1} << L.free) - 1;
    HeldKarpResult res;
    std::size_t bs = 0, bv = 0;
    for (std::size_t s = 0; s < L.sources; ++s)
        for (std::size_t v = L.base; v < L.N; ++v) {
            const double c = T.row(full, s)[v] + L.close[s * L.N + v];
            if (c < res.length) res.length = c, bs = s, bv = v;
        }
    if (!(res.length < kNoTour)) return res;
    if (g.closed()) res.order.push_back(0), res.nodes.push_back(static_cast<std::int64_t>(bs));
    const std::size_t skip = g.closed() ? 1 : 0;
    for (std::size_t v : walk_back(T, g.link, bs, bv)) {
        res.order.push_back(static_cast<std::int64_t>(target_of(L, v) + skip));
        res.nodes.push_back(static_cast<std::int64_t>(v));
    }
    return res;
}

}  // namespace dubtour
