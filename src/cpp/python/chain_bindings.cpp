// The mission chain's dynamic programme for NumPy (see dubtour/chain.hpp). The GIL is released
// while it runs, and each layer's candidates are split between threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <stdexcept>
#include <string>

#include "dubtour/chain.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace nb::literals;

namespace {

using CArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using CFlags = nb::ndarray<const bool, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using CIndex = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Index = nb::ndarray<std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

void need(bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
}

// The candidates of target i are headings[offsets[i]:offsets[i + 1]] (none empty). Writes the
// chosen candidate of each target into choice and returns the legs' length (inf: no chain).
double chain_programme(const CArray& start, const CArray& goal, double radius,
                       const CFlags& allowed, const CArray& target, const CArray& approach,
                       const CArray& depart, const CArray& headings, const CIndex& offsets,
                       Index choice, unsigned workers) {
    const std::size_t n = approach.size();
    need(start.size() == 3 && goal.size() == 3, "start, goal: expected (x, y, heading)");
    need(allowed.shape(0) == kWords, "allowed: expected 6 flags");
    need(target.size() == 2 * n && depart.size() == n && choice.size() == n,
         "targets: arrays of unequal length");
    need(offsets.shape(0) == n + 1 && offsets(0) == 0 &&
             offsets(n) == static_cast<std::int64_t>(headings.size()),
         "offsets: expected n + 1 offsets into the headings");
    ChainProblem pb;
    pb.start = Pose::of(start.data()[0], start.data()[1], start.data()[2]);
    pb.goal = Pose::of(goal.data()[0], goal.data()[1], goal.data()[2]);
    pb.r = radius;
    pb.allowed = WordSet::none();
    for (int w = 0; w < kWords; ++w)
        if (allowed(w)) pb.allowed.bits |= static_cast<std::uint8_t>(1u << w);
    for (std::size_t i = 0; i < n; ++i) {
        need(offsets(i + 1) > offsets(i), "offsets: every target needs a candidate");
        pb.targets.push_back({target.data()[2 * i], target.data()[2 * i + 1], approach.data()[i],
                              depart.data()[i], headings.data() + offsets(i),
                              static_cast<std::size_t>(offsets(i + 1) - offsets(i))});
    }
    ChainSolution s;
    {
        nb::gil_scoped_release release;
        s = solve_chain(pb, workers);
    }
    for (std::size_t i = 0; i < n; ++i) choice.data()[i] = static_cast<std::int64_t>(s.choice[i]);
    return s.cost;
}

}  // namespace

void bind_chain(nb::module_& m) {
    m.def("chain_programme", &chain_programme, "start"_a, "goal"_a, "radius"_a, "allowed"_a,
          "target"_a, "approach"_a, "depart"_a, "headings"_a, "offsets"_a, "choice"_a,
          "workers"_a = 0,
          "The mission chain's best candidate per target (a min-plus sweep over the layers); "
          "returns the legs' length.");
}
