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
#include <vector>

#include "arrays.hpp"
#include "dubtour/parallel.hpp"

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

// fn(i) for i < count, split over the cores (parallel.hpp) when there is enough work (each i
// writes its own rows, so the result does not depend on the split).
template <class Fn>
void parallel(std::size_t count, std::size_t work, Fn&& fn) {
    const unsigned workers = work < 200000 ? 1u : 0u;  // 0: every core
    dubtour::parallel_for(count, workers, 1, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) fn(i);
    });
}

// The subsets S of size k without j and (t < n) with t, or (t == n, the start) all of them.
void subsets_of(const std::vector<std::size_t>& size_k, std::size_t j, std::size_t t,
                std::size_t n, std::vector<std::size_t>& out) {
    out.clear();
    for (const std::size_t S : size_k)
        if (!((S >> j) & 1) && (t == n || (S >> t) & 1)) out.push_back(S);
}

// The links from t's rows [lo, hi) into j's cells (block Lj, rows contiguous), for the
// subsets ss[p0, p1): X[S + j, b + k] = min over r of X[S, r] + Lj[r, k]. Each row of Lj is
// read once for all the subsets.
DUBTOUR_CLONES void links_forward(const double* Lj, std::size_t len, std::size_t b,
                                  std::size_t lo, std::size_t hi, double* f, std::size_t N,
                                  const std::size_t* ss, std::size_t count, std::size_t bit) {
    for (std::size_t r = lo; r < hi; ++r) {
        const double* row = Lj + r * len;
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t S = ss[i];
            const double a = f[S * N + r];
            if (!(a < kInf)) continue;  // a state not reached adds nothing
            double* out = f + (S | bit) * N + b;
            for (std::size_t k = 0; k < len; ++k) {
                const double v = a + row[k];
                out[k] = v < out[k] ? v : out[k];
            }
        }
    }
}

// The copies of visiting j from S: a state (S, r) whose cell r lies in disk j keeps r at no
// cost, so to[r] = min(to[r], from[r]) over S's nodes r with copy[r, j] (forward: from F[S],
// to F[S + j]; backward: from G[S + j], to G[S]).
void copy_states(const Layout& net, const bool* cp, const double* from, double* to,
                 std::size_t S, std::size_t j) {
    const std::size_t n = net.targets;
    const Runs rs = runs(net, S);
    for (std::size_t q = 0; q < rs.count; ++q)
        for (std::size_t r = rs.lo[q]; r < rs.hi[q]; ++r)
            if (cp[r * n + j] && from[r] < to[r]) to[r] = from[r];
}

// F[S, c]: the least cost from the start to (S, c), inf where c is not a node of S's.
void forward(const Matrix& L, const CIndex& off, const CopyFlags& copy, OutMatrix& F) {
    const Layout net = checked_net(L, off, copy, F, "F");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    const double* l = L.data();
    const bool* cp = copy.data();
    double* f = F.data();
    nb::gil_scoped_release release;
    // L's columns of each target as one block, its rows contiguous
    std::vector<double> blocks(N * N);
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t b = net.begin(j), len = net.end(j) - b;
        for (std::size_t r = 0; r < N; ++r)
            for (std::size_t k = 0; k < len; ++k) blocks[N * b + r * len + k] = l[r * N + b + k];
    }
    for (std::size_t i = 0; i < subsets * N; ++i) f[i] = kInf;
    f[0] = 0.0;
    const auto sizes = by_size(n);
    std::vector<std::size_t> ss;
    for (std::size_t k = 0; k < n; ++k)  // the subsets of size k are final before any is used
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t b = net.begin(j), len = net.end(j) - b, bit = std::size_t{1} << j;
            for (std::size_t t = 0; t <= n; ++t) {  // t == n: the start
                if (t == j) continue;
                const std::size_t lo = t == n ? 0 : net.begin(t), hi = t == n ? 1 : net.end(t);
                subsets_of(sizes[k], j, t, n, ss);
                if (ss.empty() || lo == hi) continue;
                const std::size_t parts = std::min<std::size_t>(ss.size(), 8);
                parallel(parts, ss.size() * (hi - lo) * len, [&](std::size_t p) {
                    const std::size_t p0 = p * ss.size() / parts, p1 = (p + 1) * ss.size() / parts;
                    links_forward(blocks.data() + N * b, len, b, lo, hi, f, N, ss.data() + p0,
                                  p1 - p0, bit);
                });
            }
            subsets_of(sizes[k], j, n, n, ss);
            for (const std::size_t S : ss)
                copy_states(net, cp, f + S * N, f + (S | std::size_t{1} << j) * N, S, j);
        }
}

// The links from t's rows [lo, hi) into j's cells, backwards, for the subsets ss: G[S, r]
// = min over j's cells c of LT[c, r] + G[S + j, c] (LT: L transposed).
DUBTOUR_CLONES void links_backward(const double* lt, std::size_t b, std::size_t e,
                                   std::size_t lo, std::size_t hi, double* g, std::size_t N,
                                   const std::size_t* ss, std::size_t count, std::size_t bit) {
    for (std::size_t c = b; c < e; ++c) {
        const double* row = lt + c * N + lo;
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t S = ss[i];
            const double a = g[(S | bit) * N + c];
            if (!(a < kInf)) continue;
            double* out = g + S * N + lo;
            for (std::size_t k = 0; k < hi - lo; ++k) {
                const double v = a + row[k];
                out[k] = v < out[k] ? v : out[k];
            }
        }
    }
}

// G[S, c]: the least cost from (S, c) to the goal (inf where c is not a node of S's).
// LT is L transposed (contiguous), so a cell of j's row of links in is a contiguous run.
void backward(const Matrix& LT, const CIndex& off, const CopyFlags& copy, OutMatrix& G) {
    const Layout net = checked_net(LT, off, copy, G, "G");
    const std::size_t N = net.nodes, n = net.targets, subsets = std::size_t{1} << n;
    const double* lt = LT.data();
    const bool* cp = copy.data();
    double* g = G.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < (subsets - 1) * N; ++i) g[i] = kInf;
    double* all = g + (subsets - 1) * N;
    for (std::size_t c = 0; c < N; ++c) all[c] = lt[(N - 1) * N + c];  // L[c, goal]
    const auto sizes = by_size(n);
    std::vector<std::size_t> ss;
    for (std::size_t k = n; k-- > 0;)  // the supersets of size k + 1 are final before use
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t b = net.begin(j), e = net.end(j), bit = std::size_t{1} << j;
            for (std::size_t t = 0; t <= n; ++t) {  // t == n: the start
                if (t == j) continue;
                const std::size_t lo = t == n ? 0 : net.begin(t), hi = t == n ? 1 : net.end(t);
                subsets_of(sizes[k], j, t, n, ss);
                if (ss.empty() || lo == hi || b == e) continue;
                const std::size_t parts = std::min<std::size_t>(ss.size(), 8);
                parallel(parts, ss.size() * (hi - lo) * (e - b), [&](std::size_t p) {
                    const std::size_t p0 = p * ss.size() / parts, p1 = (p + 1) * ss.size() / parts;
                    links_backward(lt, b, e, lo, hi, g, N, ss.data() + p0, p1 - p0, bit);
                });
            }
            subsets_of(sizes[k], j, n, n, ss);
            for (const std::size_t S : ss)
                copy_states(net, cp, g + (S | std::size_t{1} << j) * N, g + S * N, S, j);
        }
}

// The rows rows[lo, hi) of one block of links from t (or the start) into j: out[r, b + k] =
// min over the subsets S (ss) of F[S, r] + G[S + j, b + k].
DUBTOUR_CLONES void through_rows(const double* f, const double* g, std::size_t N,
                                 const std::vector<std::size_t>& ss, std::size_t j,
                                 std::size_t b, std::size_t len,
                                 const std::vector<std::size_t>& rows, std::size_t lo,
                                 std::size_t hi, double* o) {
    for (const std::size_t S : ss) {
        const double* gs = g + (S | std::size_t{1} << j) * N + b;
        for (std::size_t i = lo; i < hi; ++i) {
            const std::size_t r = rows[i];
            const double a = f[S * N + r];
            if (!(a < kInf)) continue;
            double* out = o + r * N + b;
            for (std::size_t k = 0; k < len; ++k) {
                const double v = a + gs[k];
                out[k] = v < out[k] ? v : out[k];
            }
        }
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
    std::vector<std::size_t> rows, ss;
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
            ss.clear();
            for (std::size_t S = 0; S < subsets; ++S)
                if (!((S >> j) & 1) && (t == n || (S >> t) & 1)) ss.push_back(S);
            // each part of the rows writes its own rows of out
            const std::size_t parts = std::min<std::size_t>(rows.size(), 8);
            parallel(parts, ss.size() * rows.size() * len, [&](std::size_t p) {
                through_rows(f, g, N, ss, j, b, len, rows, p * rows.size() / parts,
                             (p + 1) * rows.size() / parts, o);
            });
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
