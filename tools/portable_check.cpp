// The core's answers on deterministic problems, printed exactly, so that two builds of the
// same sources (x86-64 with its AVX copies, the portable baseline, aarch64 under qemu) can be
// compared problem by problem: tools/check_portable.sh builds and compares them.
//
// It uses the core's headers and sources only (no Python): random pairs through the batch
// shortest-length driver at the build's best level and through the scalar kernel, and random
// touring problems (the three constraint cases, heading windows on a tenth) through the exact
// solver. Each line is one answer in hexadecimal floating point (%a), which round-trips.
//
//     portable_check [pairs] [tours] > answers.txt
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "dubtour/kernel.hpp"
#include "dubtour/simd/batch.hpp"
#include "dubtour/tour.hpp"
#include "dubtour/tour_margin.hpp"

namespace {

// splitmix64: the same stream on every platform (the standard library's distributions are not)
struct Stream {
    std::uint64_t s;
    double uniform(double lo, double hi) {
        std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        z ^= z >> 31;
        return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
    }
};

void pairs(std::size_t n, Stream& rng) {
    std::vector<double> q0(3 * n), q1(3 * n), r(n), batch(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 2; ++k) {
            q0[3 * i + k] = rng.uniform(-4, 4);
            q1[3 * i + k] = rng.uniform(-4, 4);
        }
        q0[3 * i + 2] = rng.uniform(-7, 7);
        q1[3 * i + 2] = rng.uniform(-7, 7);
        r[i] = rng.uniform(0.2, 2.0);
    }
    const dubtour::simd::Rows rows{q0.data(), 3, q1.data(), 3, r.data(), 1};
    dubtour::simd::shortest(rows, 0x3f, batch.data(), 0, n, dubtour::simd::active_level());
    for (std::size_t i = 0; i < n; ++i) {
        const double* a = &q0[3 * i];
        const double* b = &q1[3 * i];
        const double scalar =
            dubtour::pair_shortest(dubtour::Pose::of(a[0], a[1], a[2]),
                                   dubtour::Pose::of(b[0], b[1], b[2]), r[i],
                                   dubtour::WordSet::all()) * r[i];
        std::printf("pair %zu %a %a\n", i, scalar, batch[i]);
    }
}

void tours(std::size_t n, Stream& rng) {
    dubtour::Workspace ws;
    for (std::size_t i = 0; i < n; ++i) {
        dubtour::TourProblem pr{};
        double q[6];  // one draw a statement: the order of a call's arguments is unspecified
        for (double& v : q) v = rng.uniform(-3, 3);
        const double h0 = rng.uniform(-7, 7), h1 = rng.uniform(-7, 7);
        pr.start = dubtour::Pose::of(q[0], q[1], h0);
        pr.goal = dubtour::Pose::of(q[2], q[3], h1);
        pr.tx = q[4];
        pr.ty = q[5];
        pr.r = rng.uniform(0.3, 2.0);
        const int kind = static_cast<int>(i % 3);  // no segment, approach only, both
        pr.la = kind == 0 ? 0.0 : rng.uniform(0, 1.5);
        pr.lb = kind == 2 ? rng.uniform(-pr.la, 1.5) : 0.0;
        pr.window_lo = 0.0;
        pr.window_span = dubtour::kTwoPi;
        if (i % 10 == 9) {
            pr.window_lo = rng.uniform(0, dubtour::kTwoPi);
            pr.window_span = rng.uniform(0, dubtour::kTwoPi);
        }
        pr.allowed = dubtour::WordSet::all();
        const dubtour::TourSolution s = dubtour::solve(pr, 128, false, ws);
        // and the heading reported (a breakpoint moved off its knife edge: the lanes kernel's
        // ladder where the build has it, pair_words' elsewhere)
        const dubtour::Cleared c = dubtour::clear_heading(pr, s.alpha, s.total, s.at_event);
        std::printf("tour %zu %a %a %d %" PRId64 " %a %a %" PRId64 "\n", i, s.alpha, s.total,
                    static_cast<int>(s.at_event), s.evaluations, c.heading, c.length,
                    c.evaluations);
    }
}

}  // namespace

int main(int argc, char** argv) {
    const std::size_t n_pairs = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 20000;
    const std::size_t n_tours = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 3000;
    Stream rng{2026};
    std::fprintf(stderr, "level %s\n",
                 dubtour::simd::level_name(dubtour::simd::active_level()));
    pairs(n_pairs, rng);
    tours(n_tours, rng);
    return 0;
}
