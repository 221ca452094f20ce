// The mission chain's dynamic programme for Python: targets and candidate headings as arrays.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <stdexcept>

#include "arrays.hpp"
#include "dubtour/chain.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

using IndexOut = nb::ndarray<nb::numpy, std::int64_t, nb::ndim<1>>;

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
    auto* choice = new std::vector<std::int64_t>(std::move(res.choice));
    nb::capsule owner(choice, [](void* p) noexcept { delete static_cast<std::vector<std::int64_t>*>(p); });
    IndexOut arr(choice->data(), {choice->size()}, owner);
    return nb::make_tuple(arr, res.cost, res.evaluations);
}

}  // namespace

void bind_chain(nb::module_& m) {
    m.def("chain_programme", &chain_programme, "start"_a, "goal"_a, "targets"_a, "radius"_a,
          "allowed"_a, "candidates"_a, "offsets"_a, "workers"_a = 1,
          "Best candidate heading of every target of a fixed-order chain (dynamic programme).");
}
