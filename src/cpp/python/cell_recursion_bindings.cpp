// The Held-Karp recursion over first-touch cells of dubtour.bound_cells_hk, one compiled
// call per pass over the subsets: the forward costs F[S, c], the backward costs G[S, c] and
// each link's least cost over the subsets (for choosing the links to price), the GIL
// released.
//
// The net's nodes are laid out as in dubtour.bound_cells_hk._net: node 0 the start, then
// target t's cells at [off[t], off[t + 1]), the goal last (off[n]). A state (S, c) has c the
// start or a cell of a target of S. Visiting j from (S, c) pays L[c, c'] into a cell c' of j,
// or keeps c at no cost where copy[c, j]. Every value is a minimum of the same sums as the
// NumPy passes (a minimum does not depend on the order it is taken in), so the two are
// equal to the bit.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "arrays.hpp"

namespace nb = nanobind;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using OutMatrix = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CopyFlags = nb::ndarray<const bool, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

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

// out[k] = min(out[k], a + row[k]) over k < len.
inline void relax(double* out, const double* row, double a, std::size_t len) {
    for (std::size_t k = 0; k < len; ++k) {
        const double v = a + row[k];
        out[k] = v < out[k] ? v : out[k];
    }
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

// fn(i) for i < count, split over the cores when there is enough work (each i writes its own
// rows, so the result does not depend on the split).
template <class Fn>
void parallel(std::size_t count, std::size_t work, Fn&& fn) {
    const std::size_t cores = std::min<std::size_t>(std::thread::hardware_concurrency(), 4);
    if (cores < 2 || count < 2 || work < 200000) {
        for (std::size_t i = 0; i < count; ++i) fn(i);
        return;
    }
    const std::size_t parts = std::min(cores, count);
    std::vector<std::thread> pool;
    for (std::size_t p = 1; p < parts; ++p)
        pool.emplace_back([&, p] {
            for (std::size_t i = p * count / parts; i < (p + 1) * count / parts; ++i) fn(i);
        });
    for (std::size_t i = 0; i < count / parts; ++i) fn(i);
    for (auto& th : pool) th.join();
}

// Visiting j from S: F[S + j] from F[S] (links into j's cells from the block Lj of L's
// columns of j, its rows contiguous; and the copies).
DUBTOUR_CLONES void forward_step(const Layout& net, const double* Lj, const bool* cp,
                                 double* f, std::size_t S, std::size_t j) {
    const std::size_t N = net.nodes, n = net.targets;
    const double* from = f + S * N;
    double* to = f + (S | std::size_t{1} << j) * N;
    const std::size_t b = net.begin(j), len = net.end(j) - b;
    const Runs rs = runs(net, S);
    for (std::size_t q = 0; q < rs.count; ++q)
        for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r) {
            const double a = from[r];
            if (!(a < kInf)) continue;  // a state not reached adds nothing
            const double* row = Lj + r * len;
            double* out = to + b;
            for (std::size_t k = 0; k < len; ++k) {
                const double v = a + row[k];
                out[k] = v < out[k] ? v : out[k];
            }
            if (cp[r * n + j] && a < to[r]) to[r] = a;  // r lies in disk j
        }
}

// F[S, c]: the least cost from the start to (S, c), inf where c is not a node of S's.
void forward(const Matrix& L, const CIndex& off, const CopyFlags& copy, OutMatrix& F) {
    const Layout net = layout(off, L.shape(0));
    need_square(L, net);
    need_copy(copy, net);
    need_states(F, net, "F");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    const double* l = L.data();
    const bool* cp = copy.data();
    double* f = F.data();
    nb::gil_scoped_release release;
    // L's columns of each target as one block, its rows contiguous: the block of j is read
    // for every subset j is visited from
    std::vector<double> blocks(N * N);
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t b = net.begin(j), len = net.end(j) - b;
        for (std::size_t r = 0; r < N; ++r)
            for (std::size_t k = 0; k < len; ++k) blocks[N * b + r * len + k] = l[r * N + b + k];
    }
    for (std::size_t i = 0; i < subsets * N; ++i) f[i] = kInf;
    f[0] = 0.0;
    const auto sizes = by_size(n);
    std::vector<std::size_t> from;
    for (std::size_t k = 0; k < n; ++k)  // the subsets of size k are final before any is used
        for (std::size_t j = 0; j < n; ++j) {
            from.clear();
            for (const std::size_t S : sizes[k])
                if (!((S >> j) & 1)) from.push_back(S);
            const std::size_t len = net.end(j) - net.begin(j);
            parallel(from.size(), from.size() * N * len / 2, [&](std::size_t i) {
                forward_step(net, blocks.data() + N * net.begin(j), cp, f, from[i], j);
            });
        }
}

// Visiting j from S, backwards: G[S] from G[S + j] (LT's rows of j's cells; the copies).
DUBTOUR_CLONES void backward_step(const Layout& net, const double* lt, const bool* cp,
                                  double* g, std::size_t S, std::size_t j) {
    const std::size_t N = net.nodes, n = net.targets;
    double* to = g + S * N;
    const double* from = g + (S | std::size_t{1} << j) * N;
    const Runs rs = runs(net, S);
    for (std::size_t c = net.begin(j); c < net.end(j); ++c) {
        const double a = from[c];
        if (!(a < kInf)) continue;
        const double* row = lt + c * N;
        for (std::size_t q = 0; q < rs.count; ++q)
            for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r) {
                const double v = a + row[r];
                to[r] = v < to[r] ? v : to[r];
            }
    }
    for (std::size_t q = 0; q < rs.count; ++q)
        for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r)
            if (cp[r * n + j] && from[r] < to[r]) to[r] = from[r];
}

// G[S, c]: the least cost from (S, c) to the goal (inf where c is not a node of S's).
// LT is L transposed (contiguous), so a cell of j's row of links in is a contiguous run.
void backward(const Matrix& LT, const CIndex& off, const CopyFlags& copy, OutMatrix& G) {
    const Layout net = layout(off, LT.shape(0));
    need_square(LT, net);
    need_copy(copy, net);
    need_states(G, net, "G");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    const double* lt = LT.data();
    const bool* cp = copy.data();
    double* g = G.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < (subsets - 1) * N; ++i) g[i] = kInf;
    double* all = g + (subsets - 1) * N;
    for (std::size_t c = 0; c < N; ++c) all[c] = lt[(N - 1) * N + c];  // L[c, goal]
    const auto sizes = by_size(n);
    std::vector<std::size_t> to;
    for (std::size_t k = n; k-- > 0;)  // the supersets of size k + 1 are final before use
        for (std::size_t j = 0; j < n; ++j) {
            to.clear();
            for (const std::size_t S : sizes[k])
                if (!((S >> j) & 1)) to.push_back(S);
            const std::size_t len = net.end(j) - net.begin(j);
            parallel(to.size(), to.size() * N * len / 2, [&](std::size_t i) {
                backward_step(net, lt, cp, g, to[i], j);
            });
        }
}

// through[a, b] = min over the subsets S without b's target j, with a a node of S's, of
// F[S, a] + G[S + j, b]: for each block of links from a target t (or the start) into j, on
// the rows with a candidate (maybe[a, b] for some b of j), every b of j; inf elsewhere.
void through(const Matrix& F, const Matrix& G, const CIndex& off, const CopyFlags& maybe,
             OutMatrix& out) {
    const Layout net = layout(off, F.shape(1));
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    need(F.shape(0) == subsets && G.shape(0) == subsets && G.shape(1) == N,
         "F, G: expected (2^n, N)");
    need(maybe.shape(0) == N && maybe.shape(1) == N, "maybe: expected (N, N)");
    need(out.shape(0) == N && out.shape(1) == N, "out: expected (N, N)");
    const double* f = F.data();
    const double* g = G.data();
    const bool* mb = maybe.data();
    double* o = out.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < N * N; ++i) o[i] = kInf;
    std::vector<std::size_t> rows;
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t b = net.begin(j), len = net.end(j) - b;
        for (std::size_t t = 0; t <= n; ++t) {  // t == n: the start
            if (t == j) continue;
            const std::size_t lo = t == n ? 0 : net.begin(t), hi = t == n ? 1 : net.end(t);
            rows.clear();
            for (std::size_t r = lo; r < hi; ++r)
                for (std::size_t k = 0; k < len; ++k)
                    if (mb[r * N + b + k]) {
                        rows.push_back(r);
                        break;
                    }
            if (rows.empty()) continue;
            for (std::size_t S = 0; S < subsets; ++S) {
                if ((S >> j) & 1 || (t < n && !((S >> t) & 1))) continue;
                const double* gs = g + (S | std::size_t{1} << j) * N + b;
                for (const std::size_t r : rows) {
                    const double a = f[S * N + r];
                    if (a < kInf) relax(o + r * N + b, gs, a, len);
                }
            }
        }
    }
}

}  // namespace

void bind_cell_recursion(nb::module_& m) {
    m.def("hk_cells_forward", &forward, "L"_a, "off"_a, "copy"_a, "F"_a.noconvert(),
          "F[S, c] (2^n, N): the least cost from the start to the state (S, c) of the "
          "Held-Karp recursion over cells (node 0 the start, target t's cells "
          "[off[t], off[t+1]), the goal last; L (N, N) the links, copy (N, n)).");
    m.def("hk_cells_backward", &backward, "LT"_a, "off"_a, "copy"_a, "G"_a.noconvert(),
          "G[S, c] (2^n, N): the least cost from the state (S, c) to the goal (LT: the "
          "links transposed, contiguous).");
    m.def("hk_cells_through", &through, "F"_a, "G"_a, "off"_a, "maybe"_a, "out"_a.noconvert(),
          "out[a, b] (N, N): min over the subsets S without b's target j, a a node of S's, "
          "of F[S, a] + G[S + j, b], on the rows of each block with a candidate (maybe).");
}
