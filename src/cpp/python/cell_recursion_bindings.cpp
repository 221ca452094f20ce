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

// The nodes of the states of S: the start, then each target of S's cells, as ranges.
template <class Visit>
void for_ranges(const Layout& net, std::size_t S, Visit&& visit) {
    visit(std::size_t{0}, std::size_t{1});
    for (std::size_t t = 0; t < net.targets; ++t)
        if ((S >> t) & 1) visit(net.begin(t), net.end(t));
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
    for (std::size_t i = 0; i < subsets * N; ++i) f[i] = kInf;
    f[0] = 0.0;
    for (std::size_t S = 0; S < subsets; ++S) {  // every subset of S comes before it
        const double* from = f + S * N;
        for (std::size_t j = 0; j < n; ++j) {
            if ((S >> j) & 1) continue;
            double* to = f + (S | std::size_t{1} << j) * N;
            const std::size_t b = net.begin(j), len = net.end(j) - b;
            for_ranges(net, S, [&](std::size_t lo, std::size_t hi) {
                for (std::size_t r = lo; r < hi; ++r) {
                    const double a = from[r];
                    if (!(a < kInf)) continue;  // a state not reached adds nothing
                    relax(to + b, l + r * N + b, a, len);
                    if (cp[r * n + j] && a < to[r]) to[r] = a;  // c lies in disk j
                }
            });
        }
    }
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
    for (std::size_t S = subsets - 1; S-- > 0;) {  // every superset of S comes before it
        double* to = g + S * N;
        for (std::size_t j = 0; j < n; ++j) {
            if ((S >> j) & 1) continue;
            const double* from = g + (S | std::size_t{1} << j) * N;
            for (std::size_t c = net.begin(j); c < net.end(j); ++c) {
                const double a = from[c];
                if (!(a < kInf)) continue;
                for_ranges(net, S, [&](std::size_t lo, std::size_t hi) {
                    relax(to + lo, lt + c * N + lo, a, hi - lo);
                });
            }
            for_ranges(net, S, [&](std::size_t lo, std::size_t hi) {
                for (std::size_t r = lo; r < hi; ++r)
                    if (cp[r * n + j] && from[r] < to[r]) to[r] = from[r];
            });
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
