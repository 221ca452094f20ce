// The Held-Karp recursion over first-touch cells of dubtour.bound_cells_hk, one compiled
// call per pass over the subsets: the forward costs F[S, c], the backward costs G[S, c] and
// each link's least cost over the subsets (for choosing the links to price), the GIL
// released.
//
// The net's nodes are laid out as in dubtour.bound_cells_hk._net: node 0 the start, then
// target t's cells at [off[t], off[t + 1]), the goal last (off[n]). A state (S, c) has c the
// start or a cell of a target of S. Visiting j from (S, c) pays L[c, c'] into a cell c' of j,
// or keeps c at no cost where copy[c, j]. The passes skip the states no tour below the
// target can pass (their rule: forward, backward), so they do work only for the few live
// states. Every value is a minimum of the same sums as the NumPy passes with the same rule
// (a minimum does not depend on the order it is taken in), so the two are equal to the bit.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "arrays.hpp"

namespace nb = nanobind;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

using CopyFlags = CFlags2;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The net's shape: N nodes, n targets, target t's cells [off[t], off[t + 1]).
struct Layout {
    std::size_t nodes = 0;
    std::size_t targets = 0;
    std::vector<std::size_t> off;

    std::size_t begin(std::size_t t) const { return off[t]; }
    std::size_t end(std::size_t t) const { return off[t + 1]; }
};

Layout layout(const CIndex& off, std::size_t nodes) {
    Layout out;
    need(off.shape(0) >= 2, "off: expected at least 2 values (one target)");
    out.nodes = nodes;
    out.targets = off.shape(0) - 1;
    need(out.targets <= 20, "off: at most 20 targets (2^n subsets)");
    const std::int64_t* p = off.data();
    need(p[0] == 1, "off: the first target's cells start at node 1 (node 0: the start)");
    need(p[out.targets] == static_cast<std::int64_t>(nodes) - 1,
         "off: the last target's cells end at the goal's node (N - 1)");
    for (std::size_t t = 0; t <= out.targets; ++t) {
        need(t == 0 || p[t] >= p[t - 1], "off: expected non-decreasing values");
        out.off.push_back(static_cast<std::size_t>(p[t]));
    }
    return out;
}

void need_square(const Matrix& L, const Layout& net) {
    need(L.shape(0) == net.nodes && L.shape(1) == net.nodes, "L: expected (N, N)");
}

void need_states(const OutMatrix& X, const Layout& net, const char* name) {
    need(X.shape(0) == (std::size_t{1} << net.targets) && X.shape(1) == net.nodes,
         std::string(name) + ": expected (2^n, N)");
}

void need_copy(const CopyFlags& copy, const Layout& net) {
    need(copy.shape(0) == net.nodes && copy.shape(1) == net.targets, "copy: expected (N, n)");
}

// The net of a pass's inputs, checked: L (or its transpose) (N, N), copy (N, n) and the
// states X (2^n, N) it writes.
Layout checked_net(const Matrix& L, const CIndex& off, const CopyFlags& copy,
                   const OutMatrix& X, const char* name) {
    const Layout net = layout(off, L.shape(0));
    need_square(L, net);
    need_copy(copy, net);
    need_states(X, net, name);
    return net;
}

// The vector width the kernels are compiled for, chosen at load time (the module's baseline
// is generic x86-64; these loops gain from AVX2 where the CPU has it).
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define DUBTOUR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DUBTOUR_CLONES
#endif

// The nodes of the states of S, as runs: the start, then each target of S's cells.
struct Runs {
    std::size_t lo[33], hi[33];
    std::size_t count = 0;
};

Runs runs(const Layout& net, std::size_t S) {
    Runs out;
    out.lo[0] = 0;
    out.hi[0] = 1;
    out.count = 1;
    for (std::size_t t = 0; t < net.targets; ++t)
        if ((S >> t) & 1 && net.end(t) > net.begin(t)) {
            out.lo[out.count] = net.begin(t);
            out.hi[out.count++] = net.end(t);
        }
    return out;
}

// The subsets of each size.
std::vector<std::vector<std::size_t>> by_size(std::size_t n) {
    std::vector<std::vector<std::size_t>> out(n + 1);
    for (std::size_t S = 0; S < (std::size_t{1} << n); ++S)
        out[static_cast<std::size_t>(__builtin_popcountll(S))].push_back(S);
    return out;
}

// The links of the states (S, r) into j's cells [b, e): out[c] = min(out[c], a + lr[c]), a
// = F[S, r] and lr the row of L from r (forward), or best = min over c of lr[c] + g[c],
// g = G[S + j] (backward). The sums are the same either way (a + b = b + a exactly).
DUBTOUR_CLONES void push_links(const double* lr, double a, std::size_t b, std::size_t e,
                               double* out) {
    for (std::size_t c = b; c < e; ++c) {
        const double v = a + lr[c];
        out[c] = v < out[c] ? v : out[c];
    }
}

DUBTOUR_CLONES double pull_links(const double* lr, const double* g, std::size_t b,
                                 std::size_t e, double best) {
    // four lanes, so the loop vectorises (a minimum does not depend on the order)
    double lane[4] = {best, best, best, best};
    std::size_t c = b;
    for (; c + 4 <= e; c += 4)
        for (std::size_t k = 0; k < 4; ++k) {
            const double v = lr[c + k] + g[c + k];
            lane[k] = v < lane[k] ? v : lane[k];
        }
    for (; c < e; ++c) {
        const double v = lr[c] + g[c];
        lane[0] = v < lane[0] ? v : lane[0];
    }
    const double lo = lane[0] < lane[1] ? lane[0] : lane[1];
    const double hi = lane[2] < lane[3] ? lane[2] : lane[3];
    return lo < hi ? lo : hi;
}

// The states (S, r) of one subset that the pass may use, after the pruning rule: F[S, r]
// finite and (forward) F + H < target, or (backward) G[S, r] with F[S, r] finite and F + G
// < target. The others are set to inf (in x: F forward, G backward).
void prune(const Layout& net, std::size_t S, const double* fs, const double* hs,
           double target, double* x, bool backward) {
    if (backward && S + 1 == std::size_t{1} << net.targets) {  // G[all] is set everywhere
        for (std::size_t c = 0; c < net.nodes; ++c)
            if (!(fs[c] < kInf && fs[c] + x[c] < target)) x[c] = kInf;
        return;
    }
    // elsewhere only S's nodes are ever written
    const Runs rs = runs(net, S);
    for (std::size_t q = 0; q < rs.count; ++q)
        for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r)
            if (backward ? !(fs[r] < kInf && fs[r] + x[r] < target) : !(x[r] + hs[r] < target))
                x[r] = kInf;
}

// S's nodes r where fs[r] is finite (the forward pass's states of S that it keeps).
void live_nodes(const Layout& net, std::size_t S, const double* fs,
                std::vector<std::size_t>& out) {
    out.clear();
    const Runs rs = runs(net, S);
    for (std::size_t q = 0; q < rs.count; ++q)
        for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r)
            if (fs[r] < kInf) out.push_back(r);
}

// The copies of visiting j from S at the nodes `live` (to[r] = min(to[r], from[r]) where
// copy[r, j]); at S's other nodes, forward, from[r] is inf, and backward, G is pruned.
void copy_live(const Layout& net, const bool* cp, const double* from, double* to,
               const std::vector<std::size_t>& live, std::size_t j) {
    for (const std::size_t r : live)
        if (cp[r * net.targets + j] && from[r] < to[r]) to[r] = from[r];
}

// F[S, c]: the least cost from the start to (S, c), inf where c is not a node of S's, over
// the states that are not pruned: before a subset of 1 to n - 1 targets is used, its states
// with F + H >= target are set to inf (H at or below every tour's rest from there: the last
// round's G at the node's cell or its parent). Each live state pushes its row of L into the
// cells of every target not in S, then its copies.
void forward(const Matrix& L, const CIndex& off, const CopyFlags& copy, const Matrix& H,
             double target, OutMatrix& F) {
    const Layout net = checked_net(L, off, copy, F, "F");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    need(H.shape(0) == subsets && H.shape(1) == N, "H: expected (2^n, N)");
    const double* l = L.data();
    const double* h = H.data();
    const bool* cp = copy.data();
    double* f = F.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < subsets * N; ++i) f[i] = kInf;
    f[0] = 0.0;
    const auto sizes = by_size(n);
    std::vector<std::size_t> live;
    for (std::size_t k = 0; k < n; ++k)  // the subsets of size k are final before any is used
        for (const std::size_t S : sizes[k]) {
            double* fs = f + S * N;
            if (k > 0) prune(net, S, nullptr, h + S * N, target, fs, false);
            live_nodes(net, S, fs, live);  // a state not reached adds nothing
            for (std::size_t j = 0; j < n; ++j) {
                if ((S >> j) & 1) continue;
                double* to = f + (S | std::size_t{1} << j) * N;
                for (const std::size_t r : live)
                    push_links(l + r * N, fs[r], net.begin(j), net.end(j), to);
                copy_live(net, cp, fs, to, live, j);
            }
        }
}

// G[S, c]: the least cost from (S, c) to the goal, over the states the forward pass left
// (F finite): before a subset of 1 to n targets is used, its states with F inf or F + G >=
// target are set to inf, so G is inf there when the pass ends (and where c is not a node of
// S's). Each state (S, r) with F finite pulls the least over the targets j not in S of
// L[r, c] + G[S + j, c] over j's cells c, then its copies.
void backward(const Matrix& L, const CIndex& off, const CopyFlags& copy, const Matrix& F,
              double target, OutMatrix& G) {
    const Layout net = checked_net(L, off, copy, G, "G");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    need(F.shape(0) == subsets && F.shape(1) == N, "F: expected (2^n, N)");
    const double* l = L.data();
    const double* f = F.data();
    const bool* cp = copy.data();
    double* g = G.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < (subsets - 1) * N; ++i) g[i] = kInf;
    double* all = g + (subsets - 1) * N;
    for (std::size_t c = 0; c < N; ++c) all[c] = l[c * N + N - 1];  // L[c, goal]
    const auto sizes = by_size(n);
    std::vector<std::size_t> live;
    for (std::size_t k = n; k-- > 0;) {  // the supersets of size k + 1 are final before use
        for (const std::size_t S : sizes[k + 1])
            prune(net, S, f + S * N, nullptr, target, g + S * N, true);
        for (const std::size_t S : sizes[k]) {
            double* gs = g + S * N;
            live_nodes(net, S, f + S * N, live);
            for (const std::size_t r : live) {
                double best = gs[r];
                for (std::size_t j = 0; j < n; ++j)
                    if (!((S >> j) & 1))
                        best = pull_links(l + r * N, g + (S | std::size_t{1} << j) * N,
                                          net.begin(j), net.end(j), best);
                gs[r] = best;
            }
            for (std::size_t j = 0; j < n; ++j)
                if (!((S >> j) & 1))
                    copy_live(net, cp, g + (S | std::size_t{1} << j) * N, gs, live, j);
        }
    }
}

// For each node a, the subsets S (not all targets) where F[S, a] is finite: at[start[a]]
// to at[start[a + 1]].
struct LiveSubsets {
    std::vector<std::size_t> start, at;
};

LiveSubsets live_subsets(const double* f, std::size_t N, std::size_t subsets) {
    LiveSubsets out;
    out.start.assign(N + 1, 0);
    for (std::size_t S = 0; S + 1 < subsets; ++S)
        for (std::size_t a = 0; a < N; ++a)
            if (f[S * N + a] < kInf) ++out.start[a + 1];
    for (std::size_t a = 0; a < N; ++a) out.start[a + 1] += out.start[a];
    out.at.resize(out.start[N]);
    std::vector<std::size_t> fill(out.start.begin(), out.start.end() - 1);
    for (std::size_t S = 0; S + 1 < subsets; ++S)
        for (std::size_t a = 0; a < N; ++a)
            if (f[S * N + a] < kInf) out.at[fill[a]++] = S;
    return out;
}

// Links as two index lists, in row order.
struct Pairs {
    std::vector<std::int64_t> a, b;
    void add(std::size_t i, std::size_t j) {
        a.push_back(static_cast<std::int64_t>(i));
        b.push_back(static_cast<std::int64_t>(j));
    }
};

Pairs needed_pairs(const Layout& net, const double* f, const double* g, const double* l,
                   const bool* ex, double level) {
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    const LiveSubsets live = live_subsets(f, N, subsets);
    const double* last = f + (subsets - 1) * N;
    std::vector<double> row(N);
    Pairs out;
    for (std::size_t a = 0; a < N; ++a) {
        if (live.start[a] < live.start[a + 1]) {
            for (std::size_t b = 0; b < N; ++b) row[b] = kInf;
            for (std::size_t i = live.start[a]; i < live.start[a + 1]; ++i) {
                const std::size_t S = live.at[i];
                for (std::size_t j = 0; j < n; ++j)
                    if (!((S >> j) & 1))
                        push_links(g + (S | std::size_t{1} << j) * N, f[S * N + a],
                                   net.begin(j), net.end(j), row.data());
            }
            // a link is at least 0, so a sum at or above the level stays there
            for (std::size_t b = 1; b + 1 < N; ++b)
                if (row[b] < level && !ex[a * N + b] && row[b] + l[a * N + b] < level)
                    out.add(a, b);
        }
        if (!ex[a * N + N - 1] && last[a] + l[a * N + N - 1] < level) out.add(a, N - 1);
    }
    return out;
}

// The links to price, (a, b) in row order: not GDIP-priced (exact) and their least tour,
// min over the subsets S without b's target j (a a node of S's) of F[S, a] + G[S + j, b],
// plus L[a, b], below level; into the goal, F[all, a] + L[a, goal] below it. Node by node:
// the subsets where F[S, a] is finite push G[S + j] over the cells of each target j not in
// S into one row of sums.
nb::tuple needed(const Matrix& F, const Matrix& G, const CIndex& off, const Matrix& L,
                 const CopyFlags& exact, double level) {
    const Layout net = layout(off, F.shape(1));
    const std::size_t N = net.nodes, subsets = std::size_t{1} << net.targets;
    need(F.shape(0) == subsets && G.shape(0) == subsets && G.shape(1) == N,
         "F, G: expected (2^n, N)");
    need(L.shape(0) == N && L.shape(1) == N, "L: expected (N, N)");
    need(exact.shape(0) == N && exact.shape(1) == N, "exact: expected (N, N)");
    Pairs pairs;
    {
        nb::gil_scoped_release release;
        pairs = needed_pairs(net, F.data(), G.data(), L.data(), exact.data(), level);
    }
    return nb::make_tuple(index_array(std::move(pairs.a)), index_array(std::move(pairs.b)));
}

// The links of a net whose nodes are the last net's or their children: L[a, b] =
// L_prev[src[a], src[b]], exact likewise but false where a or b is fresh (a child's links
// start at its parent's and are not its GDIP).
void inherit(const Matrix& Lp, const CopyFlags& exact_p, const CIndex& src,
             const CFlags1& fresh, OutMatrix& L, Flags2& exact) {
    const std::size_t M = Lp.shape(0), N = src.shape(0);
    need(Lp.shape(1) == M && exact_p.shape(0) == M && exact_p.shape(1) == M,
         "L_prev, exact_prev: expected (M, M)");
    need(fresh.shape(0) == N, "fresh: expected N values");
    need(L.shape(0) == N && L.shape(1) == N && exact.shape(0) == N && exact.shape(1) == N,
         "L, exact: expected (N, N)");
    const std::int64_t* at = src.data();
    for (std::size_t i = 0; i < N; ++i)
        need(at[i] >= 0 && static_cast<std::size_t>(at[i]) < M, "src: expected 0 <= src < M");
    const double* lp = Lp.data();
    const bool* ep = exact_p.data();
    const bool* fr = fresh.data();
    double* l = L.data();
    bool* e = exact.data();
    nb::gil_scoped_release release;
    for (std::size_t a = 0; a < N; ++a) {
        const double* row = lp + static_cast<std::size_t>(at[a]) * M;
        const bool* erow = ep + static_cast<std::size_t>(at[a]) * M;
        double* la = l + a * N;
        bool* ea = e + a * N;
        for (std::size_t b = 0; b < N; ++b) {
            const std::size_t k = static_cast<std::size_t>(at[b]);
            la[b] = row[k];
            ea[b] = erow[k] && !fr[a] && !fr[b];
        }
    }
}

// least[c] = min over the subsets S of F[S, c] + G[S, c]: each node's least tour.
void least(const Matrix& F, const Matrix& G, Array& out) {
    const std::size_t rows = F.shape(0), N = F.shape(1);
    need(G.shape(0) == rows && G.shape(1) == N, "G: expected the shape of F");
    need(out.ndim() == 1 && out.shape(0) == N, "least: expected N values");
    const double* f = F.data();
    const double* g = G.data();
    double* o = out.data();
    nb::gil_scoped_release release;
    for (std::size_t c = 0; c < N; ++c) o[c] = kInf;
    for (std::size_t S = 0; S < rows; ++S) {
        const double* fs = f + S * N;
        const double* gs = g + S * N;
        for (std::size_t c = 0; c < N; ++c) {
            const double v = fs[c] + gs[c];
            o[c] = v < o[c] ? v : o[c];
        }
    }
}

}  // namespace

void bind_cell_recursion(nb::module_& m) {
    m.def("hk_cells_forward", &forward, "L"_a, "off"_a, "copy"_a, "H"_a, "target"_a,
          "F"_a.noconvert(),
          "F[S, c] (2^n, N): the least cost from the start to the state (S, c) of the "
          "Held-Karp recursion over cells (node 0 the start, target t's cells "
          "[off[t], off[t+1]), the goal last; L (N, N) the links, copy (N, n)), the "
          "states of 1 to n - 1 targets with F + H >= target pruned (inf) before use.");
    m.def("hk_cells_backward", &backward, "L"_a, "off"_a, "copy"_a, "F"_a, "target"_a,
          "G"_a.noconvert(),
          "G[S, c] (2^n, N): the least cost from the state (S, c) to the goal, over the "
          "states with F finite; the states of 1 to n targets with F inf or F + G >= "
          "target pruned (inf) before use.");
    m.def("hk_cells_inherit", &inherit, "L_prev"_a, "exact_prev"_a, "src"_a, "fresh"_a,
          "L"_a.noconvert(), "exact"_a.noconvert(),
          "L[a, b] = L_prev[src[a], src[b]] (N, N), exact likewise but false where a or b "
          "is fresh (a child's links start at its parent's).");
    m.def("hk_cells_least", &least, "F"_a, "G"_a, "least"_a.noconvert(),
          "least[c] (N): min over the subsets S of F[S, c] + G[S, c].");
    m.def("hk_cells_needed", &needed, "F"_a, "G"_a, "off"_a, "L"_a, "exact"_a, "level"_a,
          "(a, b), row by row: the links not exact whose least tour, min over the subsets S "
          "without b's target j (a a node of S's) of F[S, a] + G[S + j, b], plus L[a, b], "
          "is below level (into the goal: F[all, a] + L[a, goal]).");
}
