// The generalised Dubins interval problem for NumPy: many pairs of (disk, heading interval) in
// one call, the GIL released and the pairs split between threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <cstdint>

#include "arrays.hpp"
#include "dubtour/gdip.hpp"
#include "dubtour/parallel.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

constexpr std::size_t kMinPairsPerThread = 256;

// q0, q1 (n, 5): x, y, disk radius, the interval's centre heading, its half-width in [0, pi];
// r (n,); each may have one row for every pair. Writes the GDIP length, the start and end
// states (n, 3) of a path attaining it and the family of its end point.
void gdip_shortest_many(const CArray& q0, const CArray& q1, const CArray& r, Array length,
                        Array start, Array goal, Index family, unsigned workers) {
    const std::size_t n = length.size();
    need(start.size() == 3 * n && goal.size() == 3 * n, "start, goal: expected (n, 3) values");
    need(family.size() == n, "family: expected n values");
    const BroadcastRows a(q0, n, 5, "q0"), b(q1, n, 5, "q1"), rr(r, n, 1, "radius");
    double* out = length.data();
    double* s0 = start.data();
    double* s1 = goal.data();
    std::int64_t* fam = family.data();
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinPairsPerThread, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
            const double* u = a[i];
            const double* v = b[i];
            const gdip::DiskEnd p{u[0], u[1], u[2], {u[3], u[4]}};
            const gdip::DiskEnd q{v[0], v[1], v[2], {v[3], v[4]}};
            const gdip::GdipPath best = gdip::gdip_shortest(p, q, rr[i][0]);
            out[i] = best.length;
            s0[3 * i] = best.x0, s0[3 * i + 1] = best.y0, s0[3 * i + 2] = best.h0;
            s1[3 * i] = best.x1, s1[3 * i + 1] = best.y1, s1[3 * i + 2] = best.h1;
            fam[i] = static_cast<std::int64_t>(best.family);
        }
    });
}

}  // namespace

void bind_gdip(nb::module_& m) {
    m.def("gdip_shortest", &gdip_shortest_many, "q0"_a, "q1"_a, "r"_a, "length"_a, "start"_a,
          "goal"_a, "family"_a, "workers"_a = 0,
          "The generalised Dubins interval problem of every pair: the shortest length from a\n"
          "point within q0's disk radius of q0's centre, heading within q0's half-width of its\n"
          "centre heading, to such a point and heading of q1's; with the start and goal states\n"
          "of a path attaining it and the family of its end point (dubtour/gdip.hpp).");
}
