// The Dubins interval problem for NumPy: many pairs of (point, heading interval) in one call,
// the GIL released and the pairs split between threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "dubtour/interval.hpp"
#include "dubtour/parallel.hpp"
#include "dubtour/simd/batch.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

constexpr std::size_t kMinPairsPerThread = 2048;

// Pairs [lo, hi): the corners of a block of pairs by the batch kernel in one call, then each
// pair's free candidates.
struct Block {
    static constexpr std::size_t kPairs = 256;
    std::vector<double> s0, s1, r, len;
    std::vector<int> at;
    Block() : s0(12 * kPairs), s1(12 * kPairs), r(4 * kPairs), len(4 * kPairs), at(kPairs + 1) {}
};

void solve_block(const interval::IntervalEnd* p, const interval::IntervalEnd* q,
                 const double* radius, std::size_t n, Block& b, interval::IntervalPath* out) {
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {
        b.at[i] = static_cast<int>(m);
        const interval::Corners c = interval::corners(p[i], q[i]);
        for (int k = 0; k < c.n; ++k, ++m) {
            b.s0[3 * m] = p[i].x, b.s0[3 * m + 1] = p[i].y, b.s0[3 * m + 2] = c.h0[k];
            b.s1[3 * m] = q[i].x, b.s1[3 * m + 1] = q[i].y, b.s1[3 * m + 2] = c.h1[k];
            b.r[m] = radius[i];
        }
    }
    b.at[n] = static_cast<int>(m);
    const simd::Rows rows{b.s0.data(), 3, b.s1.data(), 3, b.r.data(), 1};
    simd::shortest(rows, WordSet::all().bits, b.len.data(), 0, m, simd::active_level());
    for (std::size_t i = 0; i < n; ++i) {
        interval::IntervalPath best;
        for (int k = b.at[i]; k < b.at[i + 1]; ++k)
            interval::keep(best, b.len[k], b.s0[3 * k + 2], b.s1[3 * k + 2],
                           interval::PathFamily::corner);
        interval::free_candidates(p[i], q[i], radius[i], best);
        out[i] = best;
    }
}

// q0, q1 (n, 3): x, y, the interval's centre heading; half0, half1 (n,): half-widths in
// [0, pi]; r (n,); each of them may have one row for every pair. Writes the DIP length and
// the end headings of the path attaining it.
void interval_shortest_many(const CArray& q0, const CArray& half0, const CArray& q1,
                            const CArray& half1, const CArray& r, Array length, Array h0, Array h1,
                            unsigned workers, bool scalar) {
    const std::size_t n = length.size();
    need(h0.size() == n && h1.size() == n, "h0, h1: expected n values");
    const BroadcastRows a(q0, n, 3, "q0"), b(q1, n, 3, "q1"), wa(half0, n, 1, "half0"),
        wb(half1, n, 1, "half1"), rr(r, n, 1, "radius");
    double* out = length.data();
    double* o0 = h0.data();
    double* o1 = h1.data();
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinPairsPerThread, [&](std::size_t lo, std::size_t hi) {
        Block block;
        interval::IntervalEnd p[Block::kPairs], q[Block::kPairs];
        interval::IntervalPath best[Block::kPairs];
        double radius[Block::kPairs];
        for (std::size_t at = lo; at < hi; at += Block::kPairs) {
            const std::size_t m = std::min(Block::kPairs, hi - at);
            for (std::size_t k = 0; k < m; ++k) {
                const double* u = a[at + k];
                const double* v = b[at + k];
                p[k] = {u[0], u[1], {u[2], wa[at + k][0]}};
                q[k] = {v[0], v[1], {v[2], wb[at + k][0]}};
                radius[k] = rr[at + k][0];
            }
            if (scalar)  // the reference: interval.hpp's own, corners by the scalar kernel
                for (std::size_t k = 0; k < m; ++k)
                    best[k] = interval::interval_shortest(p[k], q[k], radius[k]);
            else
                solve_block(p, q, radius, m, block, best);
            for (std::size_t k = 0; k < m; ++k) {
                out[at + k] = best[k].length;
                o0[at + k] = best[k].h0;
                o1[at + k] = best[k].h1;
            }
        }
    });
}

}  // namespace

void bind_interval(nb::module_& m) {
    m.attr("INTERVAL_TOL") = interval::kIntervalTol;
    m.def("interval_shortest", &interval_shortest_many, "q0"_a, "half0"_a, "q1"_a, "half1"_a,
          "r"_a, "length"_a, "h0"_a, "h1"_a, "workers"_a = 0, "scalar"_a = false,
          "The Dubins interval problem of every pair: the shortest length from (x, y) of q0,\n"
          "heading within half0 of q0's, to q1's point, heading within half1 of q1's; with the\n"
          "end headings of a path attaining it. scalar: the corners by the scalar kernel (the\n"
          "reference) instead of the batch kernel.");
}
