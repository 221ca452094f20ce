// The Dubins interval problem for NumPy: many pairs of (point, heading interval) in one call,
// the GIL released and the pairs split between threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <stdexcept>
#include <string>

#include "arrays.hpp"
#include "dubtour/interval.hpp"
#include "dubtour/parallel.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

constexpr std::size_t kMinPairsPerThread = 2048;

// A column of `width` values per pair: row i, or row 0 for an array of one row.
struct Rows {
    const double* data;
    std::size_t step;
    Rows(const CArray& a, std::size_t n, std::size_t width, const char* name) : data(a.data()) {
        need(a.size() % width == 0, std::string(name) + ": expected rows of " +
                                        std::to_string(width) + " values");
        const std::size_t rows = a.size() / width;
        need(rows == 1 || rows == n, std::string(name) + ": expected 1 or n rows");
        step = rows == 1 ? 0 : width;
    }
    const double* operator[](std::size_t i) const { return data + step * i; }
};

// q0, q1 (n, 3): x, y, the interval's centre heading; half0, half1 (n,): half-widths in
// [0, pi]; r (n,); each of them may have one row for every pair. Writes the DIP length and
// the end headings of the path attaining it.
void interval_shortest_many(const CArray& q0, const CArray& half0, const CArray& q1,
                            const CArray& half1, const CArray& r, Array length, Array h0, Array h1,
                            unsigned workers) {
    const std::size_t n = length.size();
    need(h0.size() == n && h1.size() == n, "h0, h1: expected n values");
    const Rows a(q0, n, 3, "q0"), b(q1, n, 3, "q1"), wa(half0, n, 1, "half0"),
        wb(half1, n, 1, "half1"), rr(r, n, 1, "radius");
    double* out = length.data();
    double* o0 = h0.data();
    double* o1 = h1.data();
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinPairsPerThread, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
            const double* p = a[i];
            const double* q = b[i];
            const interval::IntervalEnd start{p[0], p[1], {p[2], wa[i][0]}};
            const interval::IntervalEnd goal{q[0], q[1], {q[2], wb[i][0]}};
            const interval::IntervalPath best = interval::interval_shortest(start, goal, rr[i][0]);
            out[i] = best.length;
            o0[i] = best.h0;
            o1[i] = best.h1;
        }
    });
}

}  // namespace

void bind_interval(nb::module_& m) {
    m.attr("INTERVAL_TOL") = interval::kIntervalTol;
    m.def("interval_shortest", &interval_shortest_many, "q0"_a, "half0"_a, "q1"_a, "half1"_a,
          "r"_a, "length"_a, "h0"_a, "h1"_a, "workers"_a = 0,
          "The Dubins interval problem of every pair: the shortest length from (x, y) of q0,\n"
          "heading within half0 of q0's, to q1's point, heading within half1 of q1's; with the\n"
          "end headings of a path attaining it.");
}
