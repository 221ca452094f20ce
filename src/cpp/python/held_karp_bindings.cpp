// Held–Karp over orders for Python: the sampled graph's link matrix, node ranges per target and
// (with a depot) the first and last legs as arrays.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>

#include <optional>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "dubtour/held_karp.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

// link (N, N); offsets (n + 1,): target i's nodes at [offsets[i], offsets[i + 1]); first, last
// (N,) with a depot, both None for a closed tour. Returns (length of the legs or inf, order
// (n,) of targets, node (n,) flown at each).
nb::tuple held_karp_order(const CArray& link, const CIndex& offsets,
                          const std::optional<CArray>& first, const std::optional<CArray>& last,
                          unsigned workers) {
    need(offsets.shape(0) >= 2, "offsets: expected n + 1 >= 2 values");
    need(first.has_value() == last.has_value(), "first, last: both arrays or both None");
    HeldKarpGraph g;
    for (std::size_t i = 0; i < offsets.shape(0); ++i) {
        need(offsets(i) >= 0 && (i == 0 ? offsets(i) == 0 : offsets(i) >= offsets(i - 1)),
             "offsets: expected non-decreasing from 0");
        g.offsets.push_back(static_cast<std::size_t>(offsets(i)));
    }
    const std::size_t N = g.nodes();
    need_size(link, N * N, "link");
    g.link = link.data();
    if (first) {
        need_size(*first, N, "first");
        need_size(*last, N, "last");
        g.first = first->data();
        g.last = last->data();
    }
    HeldKarpResult res;
    {
        nb::gil_scoped_release release;
        res = held_karp(g, workers);
    }
    return nb::make_tuple(res.length, index_array(std::move(res.order)),
                          index_array(std::move(res.nodes)));
}

}  // namespace

void bind_held_karp(nb::module_& m) {
    m.def("held_karp_order", &held_karp_order, "link"_a, "offsets"_a, "first"_a.none(),
          "last"_a.none(), "workers"_a = 1,
          "Held-Karp over orders of a sampled GTSP: (length of the legs, order, nodes).");
    m.attr("HELD_KARP_OPEN_TARGETS") = kHeldKarpOpenTargets;
    m.attr("HELD_KARP_CLOSED_TARGETS") = kHeldKarpClosedTargets;
}
