// The mission chain's dynamic programme and block descent for Python: targets, candidate
// headings and windows as arrays.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "arrays.hpp"
#include "dubtour/chain.hpp"
#include "dubtour/chain_descent.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

// The chain of the arrays: start, goal (3,); targets (n, 4): x, y, approach, depart.
ChainProblem chain_of(const CArray& start, const CArray& goal, const CArray& targets,
                      double radius, const CFlags1& allowed) {
    need(start.size() == 3 && goal.size() == 3, "start, goal: expected (3,)");
    const std::size_t n = targets.size() / 4;
    need(targets.size() == 4 * n, "targets: expected (n, 4)");
    ChainProblem pb{Pose::of(start.data()[0], start.data()[1], start.data()[2]),
                    Pose::of(goal.data()[0], goal.data()[1], goal.data()[2]),
                    {},
                    radius,
                    word_set(allowed)};
    for (std::size_t i = 0; i < n; ++i) {
        const double* t = targets.data() + 4 * i;
        pb.targets.push_back({{t[0], t[1]}, t[2], t[3]});
    }
    return pb;
}

// start, goal (3,); targets (n, 4): x, y, approach, depart; candidates flat, target i's at
// [offsets[i], offsets[i + 1]). Returns (choice (n,) or empty if no chain exists, cost, evals).
nb::tuple chain_programme(const CArray& start, const CArray& goal, const CArray& targets,
                          double radius, const CFlags1& allowed, const CArray& candidates,
                          const CIndex& offsets, unsigned workers) {
    if (start.size() != 3 || goal.size() != 3) throw std::invalid_argument("start, goal: (3,)");
    const std::size_t n = targets.size() / 4;
    if (targets.size() != 4 * n || offsets.shape(0) != n + 1 || allowed.shape(0) != kWords)
        throw std::invalid_argument("chain_programme: inconsistent shapes");
    ChainProblem pb{Pose::of(start.data()[0], start.data()[1], start.data()[2]),
                    Pose::of(goal.data()[0], goal.data()[1], goal.data()[2]),
                    {},
                    radius,
                    word_set(allowed)};
    std::vector<std::vector<double>> cands(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double* t = targets.data() + 4 * i;
        pb.targets.push_back({{t[0], t[1]}, t[2], t[3]});
        const std::int64_t lo = offsets(i), hi = offsets(i + 1);
        if (lo < 0 || hi <= lo || static_cast<std::size_t>(hi) > candidates.size())
            throw std::invalid_argument("chain_programme: empty or bad candidate range");
        cands[i].assign(candidates.data() + lo, candidates.data() + hi);
    }
    ProgrammeResult res;
    {
        nb::gil_scoped_release release;
        res = best_headings(pb, cands, workers);
    }
    return nb::make_tuple(index_array(std::move(res.choice)), res.cost, res.evaluations);
}

// Block coordinate descent from alpha (n,), in place; windows (n, 2): lo, span of each target's
// headings (span 0: fixed); width: the half-width of the slides (0: none). Returns (legs
// length, sweeps, evaluations).
nb::tuple chain_descent(const CArray& start, const CArray& goal, const CArray& targets,
                        double radius, const CFlags1& allowed, const CArray& windows, Array alpha,
                        int grid, double tol, int max_sweeps, double width, unsigned workers) {
    const ChainProblem pb = chain_of(start, goal, targets, radius, allowed);
    const std::size_t n = pb.targets.size();
    need_size(windows, 2 * n, "windows");
    need_size(alpha, n, "alpha");
    need(grid >= 1, "grid must be >= 1");
    std::vector<HeadingWindow> win(n);
    for (std::size_t i = 0; i < n; ++i) win[i] = {windows.data()[2 * i], windows.data()[2 * i + 1]};
    std::vector<double> a(alpha.data(), alpha.data() + n);
    DescentResult res;
    {
        nb::gil_scoped_release release;
        res = descend(pb, win, a, grid, tol, max_sweeps, width, workers);
    }
    std::copy(a.begin(), a.end(), alpha.data());
    return nb::make_tuple(res.cost, res.sweeps, res.evaluations);
}

}  // namespace

void bind_chain(nb::module_& m) {
    m.def("chain_descent", &chain_descent, "start"_a, "goal"_a, "targets"_a, "radius"_a,
          "allowed"_a, "windows"_a, "alpha"_a, "grid"_a, "tol"_a, "max_sweeps"_a,
          "width"_a, "workers"_a = 1,
          "Exact block coordinate descent of a fixed-order chain's headings (alpha in place).");
    m.def("chain_programme", &chain_programme, "start"_a, "goal"_a, "targets"_a, "radius"_a,
          "allowed"_a, "candidates"_a, "offsets"_a, "workers"_a = 1,
          "Best candidate heading of every target of a fixed-order chain (dynamic programme).");
}
