// The touring solver for NumPy: a set of problems (TourProblems, built once from the arrays of
// a dubtour.tour_exact.TourSet) and drivers that evaluate, bound and solve them, writing into the
// caller's arrays. The GIL is released while they run; solve_many splits its problems between
// threads, one Workspace each.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "dubtour/parallel.hpp"
#include "dubtour/simd/batch.hpp"
#include "dubtour/simd/tables.hpp"
#include "dubtour/tour.hpp"
#include "dubtour/tour_margin.hpp"
#include "dubtour/tour_floors.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {


// Problems per thread below which solve_many stays on fewer threads.
constexpr std::size_t kMinProblemsPerThread = 16;

// Grids up to this many cells solve in the calling thread's kept workspace (below).
constexpr int kKeepWorkspaceGrid = 1024;

// The calling thread's workspace, kept from call to call: a fresh one grows its stores anew,
// which costs a one-problem call (solve_tour) about a sixth of its time. A finer grid gets a
// fresh one instead, so that its large store is not held after the call.
Workspace& thread_workspace() {
    thread_local Workspace ws;
    return ws;
}


// Many problems as the arrays of a TourSet (a tuple: start (P, 3), goal (P, 3), target (P, 2),
// radius, approach, depart (P,), allowed (P, 6), window_lo, window_span (P,)), read in place:
// a problem is assembled when it is used.
struct TourProblems {
    CArray start, goal, target, radius, approach, depart;
    CFlags allowed;
    CArray window_lo, window_span;

    explicit TourProblems(const nb::tuple& t) {
        need(nb::len(t) == 9, "problems: expected the tuple of TourSet.problems()");
        start = nb::cast<CArray>(t[0]);
        goal = nb::cast<CArray>(t[1]);
        target = nb::cast<CArray>(t[2]);
        radius = nb::cast<CArray>(t[3]);
        approach = nb::cast<CArray>(t[4]);
        depart = nb::cast<CArray>(t[5]);
        allowed = nb::cast<CFlags>(t[6]);
        window_lo = nb::cast<CArray>(t[7]);
        window_span = nb::cast<CArray>(t[8]);
        const std::size_t n = radius.size();
        need_size(start, 3 * n, "start");
        need_size(goal, 3 * n, "goal");
        need_size(target, 2 * n, "target");
        need_size(approach, n, "approach");
        need_size(depart, n, "depart");
        need_size(allowed, kWords * n, "allowed");
        need_size(window_lo, n, "window_lo");
        need_size(window_span, n, "window_span");
    }

    std::size_t size() const { return radius.size(); }

    TourProblem operator[](std::size_t i) const {
        const double* s = start.data() + 3 * i;
        const double* g = goal.data() + 3 * i;
        const WordSet set = word_set(allowed.data() + kWords * i);
        return TourProblem{Pose::of(s[0], s[1], s[2]),
                           Pose::of(g[0], g[1], g[2]),
                           target.data()[2 * i],
                           target.data()[2 * i + 1],
                           radius.data()[i],
                           approach.data()[i],
                           depart.data()[i],
                           window_lo.data()[i],
                           window_span.data()[i],
                           set};
    }

    // Problem pid[i] (the caller has checked the indices).
    TourProblem at(const CIndex& pid, std::size_t i) const {
        return (*this)[static_cast<std::size_t>(pid(i))];
    }

    void check(const CIndex& pid) const {
        for (std::size_t i = 0; i < pid.shape(0); ++i)
            if (pid(i) < 0 || static_cast<std::size_t>(pid(i)) >= size())
                throw std::out_of_range("pid: problem " + std::to_string(pid(i)) +
                                        " out of range");
    }
};

void put_table(const WordTable& t, double* tab, double* marg) {
    for (int w = 0; w < kWords; ++w) {
        tab[3 * w] = t.seg[w].t;
        tab[3 * w + 1] = t.seg[w].p;
        tab[3 * w + 2] = t.seg[w].q;
        if (marg) marg[w] = t.margin[w];
    }
}

WordTable get_table(const double* tab, const double* marg) {
    WordTable t;
    for (int w = 0; w < kWords; ++w) {
        t.seg[w] = {tab[3 * w], tab[3 * w + 1], tab[3 * w + 2]};
        t.margin[w] = marg ? marg[w] : kNaN;
    }
    return t;
}

// Both legs' tables (n, 2, 6, 3) and margins (n, 2, 6) of problem pid[i] at heading alpha[i].
void evaluate(const nb::tuple& problems, const CIndex& pid, const CArray& alpha, Array tab,
              Array marg) {
    const TourProblems ps(problems);
    const std::size_t n = alpha.size();
    need_size(pid, n, "pid");
    need_size(tab, n * 2 * kWords * 3, "tab");
    need_size(marg, n * 2 * kWords, "marg");
    ps.check(pid);
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const TourProblem pr = ps.at(pid, i);
        const LegTables t = evaluate_both(pr, pr.allowed, alpha.data()[i]);
        for (int leg = 0; leg < 2; ++leg)
            put_table(t[leg], tab.data() + (2 * i + leg) * kWords * 3,
                      marg.data() + (2 * i + leg) * kWords);
    }
}

// Problem i at one heading, for solve_tour's result: both legs' tables as 18 floats each (word
// by word, t, p, q) and the exit point B, as tour_evaluate and tour_ends give them, in one call.
nb::tuple at_one(const nb::tuple& problems, std::size_t i, double alpha) {
    const TourProblems ps(problems);
    need(i < ps.size(), "problem out of range");
    const TourProblem pr = ps[i];
    const LegTables t = evaluate_both(pr, pr.allowed, alpha);
    const Ends e = pr.ends(std::cos(alpha), std::sin(alpha));
    nb::list legs;
    for (int leg = 0; leg < 2; ++leg) {
        nb::list tab;
        for (int w = 0; w < kWords; ++w)
            for (int seg = 0; seg < 3; ++seg) tab.append(segment(t[leg], w, seg));
        legs.append(tab);
    }
    return nb::make_tuple(legs[0], legs[1], e.bx, e.by);
}

using Signatures = nb::ndarray<std::uint32_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Ranks = nb::ndarray<std::int32_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

// The touring solver's lanes kernel (simd/tables.hpp) on pairs of states, for the tests of its
// error flags: tables into tab (n, 6, 3), margins into marg (n, 6), flags into doubt (n,), each
// word's length into len (n, 6), the signature bits into sig (n,), the shortest word into rank
// (n,), the next shortest length into runner_up (n,) and the near ties at tie_margin into tie
// (n,) (simd::LaneTables), at level avx2 or avx512 (which the CPU must run) with the bound
// arc_margin (what the solver gives: tour_lanes_arc_margin); n must be a multiple of
// simd::kTableLanes (8). With rows, the kernel writes each pair's segments and margins as one
// row of 24, the solver's layout (then copied out), else into tab and marg directly.
void lanes_tables(const CArray& q0, const CArray& q1, double r, const CFlags1& allowed,
                  double arc_margin, const std::string& level, Array tab, Array marg,
                  Flags1 doubt, Array len, Signatures sig, Ranks rank, Array runner_up,
                  Flags1 tie, double tie_margin, bool rows) {
#if DUBTOUR_X86
    const std::size_t n = doubt.shape(0);
    need(n % simd::kTableLanes == 0, "n must be a multiple of 8");
    need_size(q0, 3 * n, "q0");
    need_size(q1, 3 * n, "q1");
    need_size(tab, n * kWords * 3, "tab");
    need_size(marg, n * kWords, "marg");
    need_size(len, n * kWords, "len");
    need_size(sig, n, "sig");
    need_size(rank, n, "rank");
    need_size(runner_up, n, "runner_up");
    need_size(tie, n, "tie");
    need(allowed.shape(0) == kWords, "allowed: six flags");
    simd::Level lv;
    need(simd::parse_level(level.c_str(), lv) && lv >= simd::Level::avx2,
         "level: avx2 or avx512");
    need(simd::supported(lv), "level: this CPU does not run it");
    std::vector<double> col(10 * n);
    double* c = col.data();
    for (std::size_t i = 0; i < n; ++i) {
        const double* a = q0.data() + 3 * i;
        const double* b = q1.data() + 3 * i;
        const double v[10] = {a[0], a[1], a[2], std::cos(a[2]), std::sin(a[2]),
                              b[0], b[1], b[2], std::cos(b[2]), std::sin(b[2])};
        for (int k = 0; k < 10; ++k) c[k * n + i] = v[k];
    }
    const simd::PairColumns in{c, c + n, c + 2 * n, c + 3 * n, c + 4 * n,
                               c + 5 * n, c + 6 * n, c + 7 * n, c + 8 * n, c + 9 * n};
    const simd::PairWordsLanes fn =
        lv == simd::Level::avx512 ? simd::pair_words_avx512 : simd::pair_words_avx2;
    std::vector<unsigned char> flags(n), ties(n);
    constexpr std::size_t kRow = 4 * kWords;  // a pair's 18 segments, then its 6 margins
    std::vector<double> whole(rows ? n * kRow : 0);
    simd::LaneTables out{tab.data(), marg.data(), flags.data(), len.data(), sig.data()};
    if (rows) {
        out.tab = whole.data();
        out.marg = whole.data() + 3 * kWords;
        out.tab_stride = out.marg_stride = kRow;
    }
    out.rank = rank.data();
    out.runner_up = runner_up.data();
    out.tie = ties.data();
    out.tie_margin = tie_margin;
    fn(in, r, word_set(allowed.data()).bits, arc_margin, out, n);
    for (std::size_t i = 0; i < n; ++i) {
        doubt.data()[i] = flags[i] != 0;
        tie.data()[i] = ties[i] != 0;
        for (std::size_t k = 0; rows && k < kRow; ++k)
            (k < 3 * kWords ? tab.data()[i * 3 * kWords + k]
                            : marg.data()[i * kWords + k - 3 * kWords]) = whole[i * kRow + k];
    }
#else
    (void)q0, (void)q1, (void)r, (void)allowed, (void)arc_margin, (void)level, (void)tab,
        (void)marg, (void)doubt, (void)len, (void)sig, (void)rank, (void)runner_up, (void)tie,
        (void)tie_margin, (void)rows;
    throw std::invalid_argument("level: this build has no AVX2 or AVX-512 kernels");
#endif
}

// d(word length)/d(alpha) of every word of both legs into out (n, 2, 6), from the tables.
void slopes(const nb::tuple& problems, const CIndex& pid, const CArray& alpha, const CArray& tab,
            Array out) {
    const TourProblems ps(problems);
    const std::size_t n = alpha.size();
    need_size(pid, n, "pid");
    need_size(tab, n * 2 * kWords * 3, "tab");
    need_size(out, n * 2 * kWords, "out");
    ps.check(pid);
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const TourProblem pr = ps.at(pid, i);
        for (int leg = 0; leg < 2; ++leg) {
            const WordTable t = get_table(tab.data() + (2 * i + leg) * kWords * 3, nullptr);
            for (int w = 0; w < kWords; ++w)
                out.data()[(2 * i + leg) * kWords + w] = leg_slope(pr, alpha.data()[i], t, leg, w);
        }
    }
}

void word_changes(const nb::tuple& problems, const CIndex& pid, const CIndex& leg, const CIndex& wa,
                  const CIndex& wb, const CArray& lo, const CArray& hi, const CArray& flo,
                  const CArray& fhi, Array root, Index count) {
    const TourProblems ps(problems);
    const std::size_t n = root.size();
    for (const CIndex* a : {&pid, &leg, &wa, &wb}) need_size(*a, n, "word_changes");
    for (const CArray* a : {&lo, &hi, &flo, &fhi}) need_size(*a, n, "word_changes");
    need_size(count, n, "count");
    ps.check(pid);
    for (std::size_t i = 0; i < n; ++i)
        need(leg(i) >= 0 && leg(i) < 2 && wa(i) >= 0 && wa(i) < kWords && wb(i) >= 0 &&
                 wb(i) < kWords,
             "word_changes: leg or word out of range");
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        std::int64_t c = 0;
        root.data()[i] = word_change(ps.at(pid, i), static_cast<int>(leg(i)),
                                     static_cast<int>(wa(i)), static_cast<int>(wb(i)), lo.data()[i],
                                     hi.data()[i], flo.data()[i], fhi.data()[i], c);
        count.data()[i] = c;
    }
}

// The pruning bounds of cells [lo, hi] from both legs' tables at their ends: each word's floor
// into word (n, 2, 6) and the floor of L over the tours using it into cell (n, 2, 6).
void floors_many(const nb::tuple& problems, const CIndex& pid, const CArray& lo, const CArray& hi,
                 const CArray& tab_lo, const CArray& tab_hi, const CArray& marg_lo,
                 const CArray& marg_hi, Array word, Array cell) {
    const TourProblems ps(problems);
    const std::size_t n = lo.size();
    need_size(pid, n, "pid");
    need_size(hi, n, "hi");
    for (const CArray* a : {&tab_lo, &tab_hi}) need_size(*a, n * 2 * kWords * 3, "tab");
    for (const CArray* a : {&marg_lo, &marg_hi}) need_size(*a, n * 2 * kWords, "marg");
    need_size(word, n * 2 * kWords, "word");
    need_size(cell, n * 2 * kWords, "cell");
    ps.check(pid);
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const TourProblem pr = ps.at(pid, i);
        LegTables a, b;
        for (int leg = 0; leg < 2; ++leg) {
            const std::size_t j = 2 * i + leg;
            a[leg] = get_table(tab_lo.data() + j * kWords * 3, marg_lo.data() + j * kWords);
            b[leg] = get_table(tab_hi.data() + j * kWords * 3, marg_hi.data() + j * kWords);
        }
        const floors::CellFloors cf = floors::cell_floors(pr, a, b, lo.data()[i], hi.data()[i]);
        for (int leg = 0; leg < 2; ++leg)
            for (int w = 0; w < kWords; ++w) {
                const std::size_t j = (2 * i + leg) * kWords + w;
                word.data()[j] =
                    floors::word_floor(pr, a[leg], b[leg], hi.data()[i] - lo.data()[i], leg, w);
                cell.data()[j] = cf.tours_with(pr, leg, w);
            }
    }
}

// The entry states A and exit states B (n, 3) of problem pid[i] at heading alpha[i].
void ends_many(const nb::tuple& problems, const CIndex& pid, const CArray& alpha, Array a, Array b) {
    const TourProblems ps(problems);
    const std::size_t n = alpha.size();
    need_size(pid, n, "pid");
    need_size(a, 3 * n, "a");
    need_size(b, 3 * n, "b");
    ps.check(pid);
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const double x = alpha.data()[i];
        const Ends e = ps.at(pid, i).ends(std::cos(x), std::sin(x));
        double* pa = a.data() + 3 * i;
        double* pb = b.data() + 3 * i;
        pa[0] = e.ax, pa[1] = e.ay, pa[2] = x;
        pb[0] = e.bx, pb[1] = e.by, pb[2] = x;
    }
}

// Every problem's best heading, length and kind into alpha, total and at_event; the headings
// evaluated are added to evals.
void solve_many(const nb::tuple& problems, int grid, Array alpha, Array total, Flags1 at_event,
                Index evals, unsigned workers) {
    const TourProblems ps(problems);
    const std::size_t n = ps.size();
    need(grid >= 1, "grid must be >= 1");
    need_size(alpha, n, "alpha");
    need_size(total, n, "total");
    need_size(at_event, n, "at_event");
    need_size(evals, n, "evals");
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinProblemsPerThread, [&](std::size_t lo, std::size_t hi) {
        Workspace fresh;
        Workspace& ws = grid <= kKeepWorkspaceGrid ? thread_workspace() : fresh;
        for (std::size_t i = lo; i < hi; ++i) {
            const TourSolution s = solve(ps[i], grid, false, ws);
            alpha.data()[i] = s.alpha;
            total.data()[i] = s.total;
            at_event.data()[i] = s.at_event;
            evals.data()[i] += s.evaluations;
        }
    });
}

// Each optimum moved a margin inside its feasible side where it is a breakpoint (see
// tour_margin.hpp): heading and length in place, evaluations added to evals. exact: pair_words
// at every heading of the ladder (clear_heading_exact, the reference), not the lanes kernel.
void clear_many(const nb::tuple& problems, Array heading, Array length, const CFlags1& at_event,
                Index evals, unsigned workers, bool exact) {
    const TourProblems ps(problems);
    const std::size_t n = ps.size();
    need_size(heading, n, "heading");
    need_size(length, n, "length");
    need_size(at_event, n, "at_event");
    need_size(evals, n, "evals");
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinProblemsPerThread, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
            const Cleared c = (exact ? clear_heading_exact : clear_heading)(
                ps[i], heading.data()[i], length.data()[i], at_event.data()[i]);
            heading.data()[i] = c.heading;
            length.data()[i] = c.length;
            evals.data()[i] += c.evaluations;
        }
    });
}

// solve_many, clear_many and legs_many in one pass a problem: the infimum (alpha, total,
// at_event), the heading and length reported (heading, length) and the tour there (legs, w1,
// w2), the same bits as the three passes give. The tour at the heading is taken from the search
// or the ladder where either evaluated that very heading by pair_words, and evaluated (and
// counted) only where neither did.
void report_many(const nb::tuple& problems, int grid, Array alpha, Array total, Flags1 at_event,
                 Array heading, Array length, Array legs, Index w1, Index w2, Index evals,
                 unsigned workers) {
    const TourProblems ps(problems);
    const std::size_t n = ps.size();
    need(grid >= 1, "grid must be >= 1");
    for (const std::size_t size : {alpha.size(), total.size(), at_event.size(), heading.size(),
                                   length.size(), legs.size(), w1.size(), w2.size(),
                                   evals.size()})
        need(size == n, "report_many: one entry a problem");
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinProblemsPerThread, [&](std::size_t lo, std::size_t hi) {
        Workspace fresh;
        Workspace& ws = grid <= kKeepWorkspaceGrid ? thread_workspace() : fresh;
        for (std::size_t i = lo; i < hi; ++i) {
            const TourProblem pr = ps[i];
            const TourSolution s = solve(pr, grid, false, ws);
            const Cleared c = clear_heading(pr, s.alpha, s.total, s.at_event);
            LegsAt at = c.legs;
            std::int64_t counted = s.evaluations + c.evaluations;
            if (!std::isfinite(c.heading)) {
                at = LegsAt{};
            } else if (!(at.legs == at.legs)) {  // the ladder did not evaluate the heading
                if (c.heading == s.alpha && s.legs == s.legs) {
                    at = {s.legs, s.word};
                } else {
                    at = legs_of(evaluate_both(pr, pr.allowed, c.heading), pr.r);
                    ++counted;
                }
            }
            alpha.data()[i] = s.alpha;
            total.data()[i] = s.total;
            at_event.data()[i] = s.at_event;
            heading.data()[i] = c.heading;
            length.data()[i] = c.length;
            legs.data()[i] = at.legs;
            w1.data()[i] = at.word[0];
            w2.data()[i] = at.word[1];
            evals.data()[i] += counted;
        }
    });
}

// Each problem's tour at its reported heading: the legs' length (inf where the heading is NaN)
// and each leg's shortest word (the first of equals; kWords where the heading is NaN), from
// pair_words' tables there (legs_of); one heading evaluated is added to evals where it is
// finite. The reference report_many's reused tours are tested against.
void legs_many(const nb::tuple& problems, const CArray& heading, Array legs, Index w1, Index w2,
               Index evals, unsigned workers) {
    const TourProblems ps(problems);
    const std::size_t n = ps.size();
    for (const std::size_t size : {heading.size(), legs.size(), w1.size(), w2.size(),
                                   evals.size()})
        need(size == n, "legs_many: one entry a problem");
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinProblemsPerThread, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
            const double x = heading.data()[i];
            std::int64_t* best[2] = {w1.data() + i, w2.data() + i};
            if (!std::isfinite(x)) {
                legs.data()[i] = kInf;
                *best[0] = *best[1] = kWords;
                continue;
            }
            const TourProblem pr = ps[i];
            const LegsAt at = legs_of(evaluate_both(pr, pr.allowed, x), pr.r);
            legs.data()[i] = at.legs;
            *best[0] = at.word[0];
            *best[1] = at.word[1];
            evals.data()[i] += 1;
        }
    });
}

// One problem, every event refined: (alpha, total, at_event, evaluations, knot headings (K,),
// knot tables (K, 2, 6, 3) in heading order, events (E, 6): kind, leg, word, segment, lo, hi).
// With keep false, the pruned search and no knots or events.
nb::tuple solve_one(const nb::tuple& problems, std::size_t i, int grid, bool keep) {
    const TourProblems ps(problems);
    need(i < ps.size(), "problem out of range");
    need(grid >= 1, "grid must be >= 1");
    Workspace ws;
    TourSolution s;
    std::vector<double> kal, ktab, ev;
    {
        nb::gil_scoped_release release;
        s = solve(ps[i], grid, keep, ws);
        if (keep) {
            for (int o : ws.order) {
                const Knot& k = ws.knots[o];
                const LegTables& t = ws.tables[o];
                kal.push_back(k.alpha);
                for (int leg = 0; leg < 2; ++leg)
                    for (int w = 0; w < kWords; ++w)
                        for (int seg = 0; seg < 3; ++seg)
                            ktab.push_back(segment(t[leg], w, seg));
            }
            for (const Event& e : ws.events)
                for (double x : {double(e.kind), double(e.leg), double(e.word), double(e.seg), e.lo,
                                 e.hi})
                    ev.push_back(x);
        }
    }
    const std::size_t m = kal.size(), ne = ev.size() / 6;
    return nb::make_tuple(s.alpha, s.total, s.at_event, s.evaluations,
                          to_numpy(std::move(kal), {m}),
                          to_numpy(std::move(ktab), {m, 2, std::size_t(kWords), 3}),
                          to_numpy(std::move(ev), {ne, 6}));
}

}  // namespace

void bind_tour(nb::module_& m) {
    m.attr("EVENT_HALF_WIDTH") = kEventHalfWidth;
    m.attr("NUDGE") = kNudge;
    m.attr("NEIGHBOUR_GAP") = kNeighbourGap;
    m.attr("EXIST_MARGIN") = kExistMargin;
    m.attr("EVENT_ROUNDS") = kEventRounds;
    m.attr("FLOOR_SLACK") = kFloorSlack;
    m.attr("KIND_WRAP") = int(kWrap);
    m.attr("KIND_EXIST") = int(kExist);
    m.attr("PRUNED") = int(kPruned);
    m.def("tour_evaluate", &evaluate, "problems"_a, "pid"_a, "alpha"_a, "tab"_a, "marg"_a,
          "Both legs' tables (n, 2, 6, 3) and margins (n, 2, 6) at the headings.");
    m.def("tour_slopes", &slopes, "problems"_a, "pid"_a, "alpha"_a, "tab"_a, "out"_a,
          "d(word length)/d(alpha) of every word of both legs into out (n, 2, 6).");
    m.def("tour_word_changes", &word_changes, "problems"_a, "pid"_a, "leg"_a, "wa"_a, "wb"_a,
          "lo"_a, "hi"_a, "flo"_a, "fhi"_a, "root"_a, "count"_a,
          "Where a leg's word wa stops being shorter than wb, by Illinois.");
    m.def("tour_floors", &floors_many, "problems"_a, "pid"_a, "lo"_a, "hi"_a, "tab_lo"_a,
          "tab_hi"_a, "marg_lo"_a, "marg_hi"_a, "word"_a, "cell"_a,
          "The pruning bounds of cells [lo, hi] (word floors and tour floors, (n, 2, 6)).");
    m.def("tour_at", &at_one, "problems"_a, "i"_a, "alpha"_a,
          "Problem i at one heading: (inbound table, outbound table (18 floats each), B x, "
          "B y).");
    m.def("tour_lanes_arc_margin", &simd::lanes_arc_margin, "h0"_a, "h1"_a,
          "The bound of the lanes kernel's arc error the solver uses at these headings.");
    m.def("tour_lanes_tables", &lanes_tables, "q0"_a, "q1"_a, "r"_a, "allowed"_a,
          "arc_margin"_a, "level"_a, "tab"_a, "marg"_a, "doubt"_a, "len"_a, "sig"_a,
          "rank"_a, "runner_up"_a, "tie"_a, "tie_margin"_a, "rows"_a,
          "The solver's lanes kernel on pairs (tests): tables, margins, error flags, word "
          "lengths, signature bits, shortest word, next shortest length and near ties.");
    m.def("tour_ends", &ends_many, "problems"_a, "pid"_a, "alpha"_a, "a"_a, "b"_a,
          "Entry and exit states (n, 3) of the constraint segment.");
    m.def("tour_solve_many", &solve_many, "problems"_a, "grid"_a, "alpha"_a, "total"_a,
          "at_event"_a, "evals"_a, "workers"_a = 0,
          "Every problem's best heading, length and kind (pruned search), on threads.");
    m.def("tour_clear_many", &clear_many, "problems"_a, "heading"_a, "length"_a, "at_event"_a,
          "evals"_a, "workers"_a = 0, "exact"_a = false,
          "Breakpoint optima moved a margin inside their feasible side, in place (exact: "
          "pair_words at every heading of the ladder, not the lanes kernel).");
    m.attr("ARC_MARGIN") = kArcMargin;
    m.attr("EXIST_CLEARANCE") = kExistClearance;
    m.attr("ABSENT_MARGIN") = kAbsentMargin;
    m.attr("MARGIN_COST") = kMarginCost;
    m.def("tour_report_many", &report_many, "problems"_a, "grid"_a, "alpha"_a, "total"_a,
          "at_event"_a, "heading"_a, "length"_a, "legs"_a, "w1"_a, "w2"_a, "evals"_a,
          "workers"_a = 0,
          "tour_solve_many, tour_clear_many and tour_legs_many in one pass, in place.");
    m.def("tour_legs_many", &legs_many, "problems"_a, "heading"_a, "legs"_a, "w1"_a, "w2"_a,
          "evals"_a, "workers"_a = 0,
          "Each problem's legs' length and shortest words at its heading, in place.");
    m.def("tour_solve_one", &solve_one, "problems"_a, "i"_a, "grid"_a, "keep"_a,
          "One problem: (alpha, total, at_event, evaluations, knot headings, knot tables, "
          "events).");
}
