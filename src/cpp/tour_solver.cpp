// The exact single-target solver, one problem at a time.
//
// For a fixed pair of words (one per leg) the tour length is smooth in alpha except at that
// pair's own events: an arc of a word wrapping through 0 / 2 pi (its length jumps by 2 pi r) or
// the word appearing or disappearing. L(alpha) is the minimum over word pairs, so its global
// minimum is the best of (a) the stationary points of every pair on its smooth pieces and (b) the
// one-sided limits at every event. The search runs in four phases, one method each of Search:
//
// 1. place_knots: both legs on a grid of headings, plus the ends of a heading window and the
//    closed-form headings where a leg's two same-side turning circles come closest (there it
//    collapses to one arc): these are the knots;
// 2. search_events: brackets each event between neighbouring knots and refines it by the
//    Illinois method on a function that is smooth through it (the signed arc for a wrap, the
//    existence margin for an appearance), puts a knot on either side of it, and looks again
//    between the new knots (two events of a word can share a cell), in up to kEventRounds
//    rounds; an event whose cell cannot hold the optimum (tour_floors.hpp) is only recorded as
//    pruned. Then nudge_knots puts a knot just inside every appearance;
// 3. search_stationary: brackets every sign change of the closed-form dL/dalpha of each word
//    pair that is best at a knot and at a discrete local minimum there, on a smooth piece, and
//    refines the root;
// 4. best_of_all: the best knot or root inside the window; among equals, a stationary root.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include "dubtour/simd/batch.hpp"
#include "dubtour/simd/bounds.hpp"
#include "dubtour/simd/tables.hpp"
#include "dubtour/tour.hpp"
#include "dubtour/tour_floors.hpp"

namespace dubtour {
namespace {

// Bits of a knot's signature per word: whether it exists, and for each turning segment whether
// it is past half a turn. Word w of leg l starts at bit l * kSigLeg + kSigAt[w] and has
// kSigWidth[w] bits.
// (The layout is simd/tables.hpp's, which the lanes kernel fills in on its registers.)
constexpr const int* kSigAt = simd::kSignatureAt;
constexpr const int* kSigWidth = simd::kSignatureWidth;
constexpr int kSigLeg = simd::kSignatureLeg;

constexpr double kEps = 2.220446049250313e-16;  // 2^-52

// Where leg 1's words start in the bits of Workspace::covered.
constexpr int kCoverLeg = 8;

// What the event search compares between neighbouring knots: where two knots' signatures agree
// on a word, it has no event between them (an arc can only wrap between knots where it is past
// half a turn at one and not at the other; a word can only appear where it exists at one).
std::uint64_t signature(const LegTables& tab) {
    std::uint64_t sig = 0;
    for (int leg = 0; leg < 2; ++leg)
        for (int w = 0; w < kWords; ++w) {
            // the bits of one word, without branches: exists, then each turning segment
            // (t, q for CSC; t, p, q for CCC) past half a turn (NaN: no bit)
            const Segments& g = tab[leg].seg[w];
            std::uint64_t b = std::uint64_t{g.t == g.t} | std::uint64_t{g.t > kPi} << 1;
            if (w < RLR)
                b |= std::uint64_t{g.q > kPi} << 2;
            else
                b |= std::uint64_t{g.p > kPi} << 2 | std::uint64_t{g.q > kPi} << 3;
            sig |= b << (leg * kSigLeg + kSigAt[w]);
        }
    return sig;
}

// The smooth function whose sign change is the event: the signed arc, or the existence margin
// (the kernel's existence test is margin >= -kExistTol: the event is where that changes).
double event_value(int kind, int w, int seg, const WordTable& t) {
    if (kind == kExist) return t.margin[w] + kExistTol;
    const double arc = segment(t, w, seg);
    return arc > kPi ? arc - kTwoPi : arc;
}

// Which side of its event a heading is on: the word exists / the arc is past half a turn.
bool event_side(int kind, int w, int seg, const WordTable& t) {
    const double arc = segment(t, w, seg);
    if (kind == kExist) return arc == arc;
    return arc > kPi;
}

// The first index of sorted a[:n] whose item is not below x (std::lower_bound's), halving
// without branches: the searches land anywhere, so a branch would be mispredicted every other
// step.
int lower_bound_of(const std::vector<double>& a, int n, double x) {
    if (n <= 0) return 0;
    const double* first = a.data();
    for (int len = n; len > 1;) {  // the answer is in [first, first + len]
        const int half = len / 2;
        first = first[half - 1] < x ? first + half : first;
        len -= half;
    }
    return static_cast<int>(first - a.data()) + (*first < x);
}

// A grid heading 2 pi i / grid and its cosine and sine.
struct GridHeading {
    double h, c, s;
};

// The grid's headings, i = 0..grid: the same for every problem, so each thread works them out
// once per grid size (a tenth of a problem's sines and cosines, and a division a heading).
const std::vector<GridHeading>& grid_headings(int grid) {
    thread_local std::vector<GridHeading> hs;
    thread_local int of = 0;
    if (of != grid) {
        hs.resize(grid + 1);
        for (int i = 0; i <= grid; ++i) {
            const double x = kTwoPi * i / grid;
            hs[i] = {x, std::cos(x), std::sin(x)};
        }
        of = grid;
    }
    return hs;
}

class Search {
  public:
    // lanes: the lanes kernel for the grid (simd/tables.hpp), or null for pair_words
    Search(const TourProblem& pr, int grid, bool keep, Workspace& ws, simd::PairWordsLanes lanes)
        : pr_(pr), grid_(grid), keep_(keep),
          lanes_(keep || !(arc_margin_of(pr) > 0) ? nullptr : lanes), ws_(ws) {}

    TourSolution run() {
        ws_.approx.clear();
        ws_.order.clear();
        ws_.events.clear();
        ws_.roots.clear();
        place_knots();
        search_events();
        nudge_knots();
        search_stationary();
        return best_of_all();
    }

  private:
    const TourProblem& pr_;
    const int grid_;
    const bool keep_;
    // the grid by the lanes kernel (not for the analysis, which reports the knots' tables, nor
    // at headings beyond kHeadingMax), or by pair_words where null
    const simd::PairWordsLanes lanes_;
    Workspace& ws_;
    const double arc_margin_ = arc_margin_of(pr_);         // an arc's error in the lanes kernel
    const double len_margin_ = 4.0 * pr_.r * arc_margin_;  // a word length's
    const double slope_margin_ = slope_margin_of(pr_, arc_margin_);  // a CSC pair slope's
    int nk_ = 0;               // knots stored
    std::int64_t count_ = 0;   // headings evaluated
    double best_ = kInf;       // the best knot in the window so far

    Knot& knot(int i) { return ws_.knots[i]; }
    LegTables& tab(int i) { return ws_.tables[i]; }

    // Evaluate at x into slot i of the knot store (a new slot at the end, or the last one
    // again): the tables, the signature, every word's length, L and each leg's best word.
    Knot& put(int i, double x) { return put(i, x, std::cos(x), std::sin(x)); }

    // The same, given c = cos(x) and s = sin(x).
    Knot& put(int i, double x, double c, double s) {
        Knot& k = slot(i);
        if (static_cast<std::size_t>(i) < ws_.approx.size()) ws_.approx[i] = 0;
        tab(i) = evaluate_both(pr_, pr_.allowed, x, c, s);
        k.u = {c, s};
        ++count_;
        return finish(i, x);
    }

    Knot& slot(int i) {
        if (static_cast<std::size_t>(i) >= ws_.knots.size()) {
            ws_.knots.resize(i + 1);
            ws_.tables.resize(i + 1);
        }
        return ws_.knots[i];
    }

    // The rest of a knot whose tables are in place.
    Knot& finish(int i, double x) {
        Knot& k = knot(i);
        const LegTables& t = tab(i);
        k.alpha = x;
        k.sig = signature(t);
        for (int leg = 0; leg < 2; ++leg)
            for (int w = 0; w < kWords; ++w) {
                const double v = t[leg].seg[w].sum() * pr_.r;
                k.len[leg][w] = v == v ? v : kInf;
            }
        return rank_words(k);
    }

    // Each leg's best word and runner-up, and L, from the knot's lengths.
    Knot& rank_words(Knot& k) {
        double b[2];
        for (int leg = 0; leg < 2; ++leg) {
            // the shortest word (the first of equals) and the next shortest length, by selects
            // rather than branches (which words are shortest varies from knot to knot)
            double lo = kInf, next = kInf;
            int at = 0;
            for (int w = 0; w < kWords; ++w) {
                const double v = k.len[leg][w];
                const bool below = v < lo;
                next = below ? lo : std::min(next, v);
                at = below ? w : at;
                lo = below ? v : lo;
            }
            b[leg] = lo;
            k.best[leg] = at;
            k.runner_up[leg] = next;
        }
        k.total = b[0] + b[1] + (pr_.la + pr_.lb);
        return k;
    }

    void add(double x) { put(nk_++, x); }

    // Insert the knots stored from `start` to nk_ into the order (knots by heading, each
    // heading once: a heading already there keeps its first knot; knots stay in their slots).
    void insert_knots(int start) {
        std::vector<int>& order = ws_.order;
        for (int j = start; j < nk_; ++j) {
            const double x = knot(j).alpha;
            const auto at = std::lower_bound(order.begin(), order.end(), x,
                                             [&](int o, double v) { return knot(o).alpha < v; });
            if (at != order.end() && knot(*at).alpha == x) continue;
            order.insert(at, j);
        }
    }

    // The order of the first knots, as insert_knots(0) would make it: the grid's n_grid knots
    // (slots 0 .. n_grid - 1, in heading order already) merged with the extra ones after them
    // (sorted by heading, then slot), each heading once (its first slot).
    void order_first_knots(int n_grid) {
        std::array<int, 14> ex;
        int ne = 0;
        for (int j = n_grid; j < nk_; ++j) {  // insertion sort: a stable sort of <= 14
            int at = ne++;
            while (at > 0 && knot(ex[at - 1]).alpha > knot(j).alpha) {
                ex[at] = ex[at - 1];
                --at;
            }
            ex[at] = j;
        }
        std::vector<int>& order = ws_.order;
        order.clear();
        int g = 0, e = 0;
        while (g < n_grid || e < ne) {
            const bool take_grid =
                e == ne || (g < n_grid && knot(g).alpha <= knot(ex[e]).alpha);
            const int j = take_grid ? g++ : ex[e++];
            if (!order.empty() && knot(order.back()).alpha == knot(j).alpha) continue;
            order.push_back(j);
        }
    }

    // ---- 1. knots ----

    // The knots beside the grid: the ends of a heading window, and on either side of where a
    // leg's two same-side turning circles come closest (there the leg collapses to one arc).
    struct ExtraKnots {
        std::array<double, 14> x;
        int n = 0;
    };

    ExtraKnots extra_knots() const {
        ExtraKnots out;
        if (pr_.window_span < kTwoPi) {
            out.x[out.n++] = pr_.window_lo;
            out.x[out.n++] = py_mod(pr_.window_lo + pr_.window_span, kTwoPi);
        }
        const double r = pr_.r;
        for (double side : {1.0, -1.0}) {  // left circles, right circles
            for (int end = 0; end < 2; ++end) {
                const Pose& f = end == 0 ? pr_.start : pr_.goal;
                const double lever = end == 0 ? -pr_.la : pr_.lb;
                // fixed centre - T = rot(alpha) (lever, side r) at the closest approach
                const double wx = f.x - side * r * std::sin(f.h) - pr_.tx;
                const double wy = f.y + side * r * std::cos(f.h) - pr_.ty;
                const double a0 =
                    py_mod(std::atan2(wy, wx) - std::atan2(side * r, lever), kTwoPi);
                for (double off : {-10 * kNeighbourGap, 0.0, 10 * kNeighbourGap})
                    out.x[out.n++] = py_mod(a0 + off, kTwoPi);
            }
        }
        return out;
    }

    void place_knots() {
        const std::vector<GridHeading>& gh = grid_headings(grid_);
        const ExtraKnots extra = extra_knots();
        if (lanes_) {
            knots_in_lanes(gh, extra);
        } else {
            for (int i = 0; i <= grid_; ++i) put(nk_++, gh[i].h, gh[i].c, gh[i].s);
            for (int j = 0; j < extra.n; ++j) add(extra.x[j]);
        }
        order_first_knots(grid_ + 1);
        for (int k = 0; k < nk_; ++k)
            if (pr_.inside(knot(k).alpha)) best_ = std::min(best_, knot(k).total);
    }

    // The lanes kernel's columns in the workspace: m headings (h, c, s) and the constraint's
    // ends there (a, b), scratch for the fixed ends' columns (f: seven), and per leg
    // the signatures and flags (in the workspace's own stores). The knot slots nk_ .. nk_ + m
    // - 1 are made to exist: the kernel writes their tables and lengths (the padding's are
    // scratch, which put() overwrites).
    struct LaneColumns {
        double *h, *c, *s, *ax, *ay, *bx, *by;
        double* f;  // 7 m: both_legs_in_lanes' scratch
        std::uint32_t* sig;
        unsigned char* doubt;
        unsigned char* tie;  // per leg: its best word a near tie (simd::LaneTables::tie)
    };

    // The grid's knots and then the extra ones (in the slots put() would give them), with both
    // legs' tables from the lanes kernel (simd/tables.hpp: arcs within arc_margin_of of
    // pair_words'), written into the knots in place, the rest as put() does. The knots the
    // lanes kernel flags, and those whose values decide something at once, get pair_words'
    // tables (settle_lanes); the others stay approximate until a decision needs them
    // (make_exact).
    void knots_in_lanes(const std::vector<GridHeading>& gh, const ExtraKnots& extra) {
        const std::size_t n_grid = static_cast<std::size_t>(grid_) + 1;
        const std::size_t n = n_grid + static_cast<std::size_t>(extra.n);
        const std::size_t m = lanes_for(n);
        LaneColumns col = lane_columns(m);
        for (std::size_t i = 0; i < m; ++i) {
            if (i >= n) {  // the padding repeats the last heading
                col.h[i] = col.h[n - 1], col.c[i] = col.c[n - 1], col.s[i] = col.s[n - 1];
            } else if (i < n_grid) {
                col.h[i] = gh[i].h;
                col.c[i] = gh[i].c;
                col.s[i] = gh[i].s;
            } else {  // as put(x) does
                col.h[i] = extra.x[i - n_grid];
                col.c[i] = std::cos(col.h[i]);
                col.s[i] = std::sin(col.h[i]);
            }
        }
        knots_from_lanes(col, n, m);
    }

    // New knots at headings xs (in the slots add() would give them), as knots_in_lanes does.
    void add_in_lanes(const std::vector<double>& xs) {
        const std::size_t n = xs.size(), m = lanes_for(n);
        LaneColumns col = lane_columns(m);
        for (std::size_t i = 0; i < m; ++i) {
            if (i >= n) {  // the padding repeats the last heading
                col.h[i] = col.h[n - 1], col.c[i] = col.c[n - 1], col.s[i] = col.s[n - 1];
                continue;
            }
            col.h[i] = xs[i];
            col.c[i] = std::cos(col.h[i]);
            col.s[i] = std::sin(col.h[i]);
        }
        knots_from_lanes(col, n, m);
    }

    static std::size_t lanes_for(std::size_t n) {
        return (n + simd::kTableLanes - 1) / simd::kTableLanes * simd::kTableLanes;
    }

    // Lanes [0, n) of col (headings filled in) as the next n knots, then settled.
    void knots_from_lanes(LaneColumns& col, std::size_t n, std::size_t m) {
        both_legs_in_lanes(lanes_, pr_, {col.h, col.c, col.s, col.ax, col.ay, col.bx, col.by},
                           col.f, arc_margin_, into_knots(0, col.sig, col.doubt, col.tie),
                           into_knots(1, col.sig + m, col.doubt + m, col.tie + m), m);
        const int first = nk_;
        for (std::size_t i = 0; i < n; ++i) take_lane_knot(col, i, m);
        settle_lanes(first, nk_);
    }

    LaneColumns lane_columns(std::size_t m) {
        std::vector<double>& store = ws_.columns;
        store.resize(14 * m);
        ws_.signatures.resize(2 * m);
        ws_.doubt.resize(2 * m);
        ws_.ties.resize(2 * m);
        const std::size_t slots = static_cast<std::size_t>(nk_) + m;
        if (ws_.knots.size() < slots) {
            ws_.knots.resize(slots);
            ws_.tables.resize(slots);
        }
        if (ws_.approx.size() < slots) ws_.approx.resize(slots, 0);
        double* p = store.data();
        LaneColumns col{};
        for (double** v : {&col.h, &col.c, &col.s, &col.ax, &col.ay, &col.bx, &col.by}) {
            *v = p;
            p += m;
        }
        col.f = p;  // the last 7 m
        col.sig = ws_.signatures.data();
        col.doubt = ws_.doubt.data();
        col.tie = ws_.ties.data();
        return col;
    }

    // Where the lanes kernel puts leg `leg` of lane i: into knot slot nk_ + i's tables,
    // lengths, best word and runner-up (one Knot a lane apart), its signature into sig[i] and
    // its flag into flags[i].
    simd::LaneTables into_knots(int leg, std::uint32_t* sig, unsigned char* flags,
                                unsigned char* ties) {
        static_assert(sizeof(Knot) % sizeof(double) == 0, "knots a whole number of doubles");
        constexpr std::size_t stride = sizeof(Knot) / sizeof(double);
        constexpr std::size_t int_stride = sizeof(Knot) / sizeof(int);
        constexpr std::size_t tab_stride = sizeof(LegTables) / sizeof(double);
        Knot& k0 = ws_.knots[nk_];
        LegTables& t0 = ws_.tables[nk_];
        return {&t0[leg].seg[0].t, t0[leg].margin.data(), flags, k0.len[leg].data(),
                sig, tab_stride, tab_stride, stride, &k0.best[leg], &k0.runner_up[leg],
                int_stride, stride, ties, 4.0 * len_margin_};  // differs_by_more's margin
    }

    // Lane i as the next knot: finish()'s work, on the tables, lengths and ranks the lanes
    // kernel put in its slot, with the signature from the kernel too; its flag is either leg's.
    void take_lane_knot(const LaneColumns& col, std::size_t i, std::size_t m) {
        // flagged, or (for settle_lanes) a near tie of either leg's best word
        ws_.approx[nk_] = col.doubt[i] | col.doubt[m + i] | col.tie[i] | col.tie[m + i];
        Knot& k = knot(nk_++);
        k.u = {col.c[i], col.s[i]};
        ++count_;
        k.alpha = col.h[i];
        k.sig = col.sig[i] | std::uint64_t{col.sig[m + i]} << kSigLeg;
        k.total = k.len[0][k.best[0]] + k.len[1][k.best[1]] + (pr_.la + pr_.lb);  // rank_words'
    }

    // ---- the grid's approximate knots ----
    //
    // A lanes-kernel knot differs from pair_words' only in its arcs, each by at most
    // arc_margin_, and so in each word's length by at most 3 r arc_margin_ (len_margin_ is 4 r
    // arc_margin_), in a tour's or a word pair's by twice that; whether a word exists, the
    // signature (the lanes kernel flags arcs near its edges) and every margin are the same. So
    // a decision that compares lengths is the same as with pair_words' tables wherever the
    // values compared are further apart than the error could move them (differs_by_more: two
    // tours' errors, 3 len_margin_, and their rounding); every other decision on a knot's
    // values is taken only after make_exact, or make_word_exact of the words it reads. The
    // answers are then pair_words' bit for bit.

    // An arc's largest error in the lanes kernel at this problem's headings (0: not used).
    static double arc_margin_of(const TourProblem& pr) {
        return simd::lanes_arc_margin(pr.start.h, pr.goal.h);
    }

    bool is_approx(int i) const {
        return static_cast<std::size_t>(i) < ws_.approx.size() && ws_.approx[i];
    }

    // Knot i with pair_words' tables (at the cosine and sine it was evaluated at).
    void make_exact(int i) {
        if (!is_approx(i)) return;
        const Knot& k = knot(i);
        tab(i) = evaluate_both(pr_, pr_.allowed, k.alpha, k.u[0], k.u[1]);
        finish(i, k.alpha);  // not counted again: the heading was evaluated once
        ws_.approx[i] = 0;
    }

    // Word w of leg `leg` of knot i with pair_words' values (the same bits as make_exact gives
    // it: a word's table does not depend on the others), the rest of the knot left as it is:
    // still approximate as a whole, so decisions on its other values keep their margins.
    void make_word_exact(int i, int leg, int w) {
        if (!is_approx(i)) return;
        Knot& k = knot(i);
        const WordTable t = evaluate_leg(pr_, WordSet::only(w), k.alpha, k.u[0], k.u[1], leg);
        tab(i)[leg].seg[w] = t.seg[w];
        const double v = t.seg[w].sum() * pr_.r;
        k.len[leg][w] = v == v ? v : kInf;
    }

    // Is a above b by more than the tables' error could make up (a may be infinite)?
    bool differs_by_more(double a, double b) const {
        return a - b > 4.0 * len_margin_ + 8.0 * kEps * (std::fabs(a) + std::fabs(b));
    }

    // The decisions taken on the lanes kernel's new knots [first, end) at once: the knots it
    // flags, those whose best word is a near tie (a leg's runner-up not above its best by
    // differs_by_more: the kernel tests that on its registers, simd::LaneTables::tie, and
    // take_lane_knot marks them with the flagged ones), and those in the window that could be the
    // shortest get pair_words' tables. best_ and best_of_all then see pair_words' values: every
    // knot left approximate is longer than the shortest knot in the window (the new ones and
    // best_) by more than the error, in either tables.
    void settle_lanes(int first, int end) {
        double low = best_;
        for (int i = first; i < end; ++i) {
            const bool now = ws_.approx[i];  // flagged, or a near tie (take_lane_knot)
            ws_.approx[i] = 1;
            if (now) make_exact(i);
            if (pr_.inside(knot(i).alpha)) low = std::min(low, knot(i).total);
        }
        if (!(low < kInf)) return;
        for (int i = first; i < end; ++i)
            if (pr_.inside(knot(i).alpha) && !differs_by_more(knot(i).total, low)) make_exact(i);
    }

    // ---- 2. events ----

    // The events in rounds: each round looks between neighbouring knots where one of them is
    // new since the last round.
    void search_events() {
        int fresh = 0;  // knots stored from here on are new since the last search
        for (int round = 0; round < kEventRounds; ++round) {
            const int known = static_cast<int>(ws_.events.size());
            const int since = fresh;
            fresh = nk_;
            const int no = static_cast<int>(ws_.order.size());
            for (int j = 0; j + 1 < no; ++j) {
                const int i0 = ws_.order[j], i1 = ws_.order[j + 1];
                if (i0 < since && i1 < since) continue;  // searched, nothing new came between
                search_cell(i0, i1, known);
            }
            insert_knots(fresh);
            if (static_cast<int>(ws_.events.size()) == known) break;
        }
    }

    // The events between knots i0 and i1 (neighbours by heading); `known` events are from
    // earlier rounds.
    void search_cell(int i0, int i1, int known) {
        const std::uint64_t differ = knot(i0).sig ^ knot(i1).sig;
        if (differ == 0) return;  // no event of any word here
        const std::size_t recorded = ws_.events.size();
        if (cell_events(i0, i1, known, differ)) return;
        // an approximate end could not decide the cell: again with pair_words' tables (the
        // same signatures: the lanes kernel flags arcs near the signature's edges)
        ws_.events.resize(recorded);
        make_exact(i0);
        make_exact(i1);
        cell_events(i0, i1, known, differ);
    }

    // One cell's state while its events are looked at: its knots, the events known from
    // earlier rounds, whether an end is approximate, whether an event of it is refined yet, and
    // its floors (made from its first event that asks).
    struct CellScan {
        int i0, i1, known;
        bool approx;
        bool refined = false;
        std::optional<floors::LazyCellFloors> cf;
    };

    // search_cell's work. With an approximate end a decision is taken only where the tables'
    // error cannot change it (a wrap is a jump of nearly a full turn, an event's floor is above
    // or below the bound by more than the error); where it could, the cell is left and false
    // returned if none of its events is refined yet, else its ends are made exact and the
    // cell goes on with pair_words' tables. An event refined between approximate ends needs
    // only exact values of its own function there: an appearance's margins are pair_words'
    // already, a wrap's arc is made exact (make_word_exact).
    bool cell_events(int i0, int i1, int known, std::uint64_t differ) {
        CellScan c{i0, i1, known, is_approx(i0) || is_approx(i1), false, std::nullopt};
        // bit leg * kWords + w: the word's signature bits differ (found without branches; the
        // words are then taken in that order, leg by leg)
        unsigned words = 0;
        for (int leg = 0; leg < 2; ++leg)
            for (int w = 0; w < kWords; ++w) {
                const std::uint64_t bits =
                    (differ >> (leg * kSigLeg + kSigAt[w])) & ((1u << kSigWidth[w]) - 1);
                words |= static_cast<unsigned>(bits != 0) << (leg * kWords + w);
            }
        for (; words != 0; words &= words - 1) {
            const int at = __builtin_ctz(words), leg = at / kWords, w = at % kWords;
            const bool e0 = exists(tab(i0)[leg], w), e1 = exists(tab(i1)[leg], w);
            for (int seg = 0; seg < (e0 != e1 ? 1 : 3); ++seg)  // an appearance is one event
                if (!cell_event(c, leg, w, seg, e0, e1)) return false;
        }
        return true;
    }

    // pair_words' tables at both ends of the cell from here on; false: leave the cell instead
    // (nothing of it is done yet).
    bool go_exact(CellScan& c) {
        if (!c.refined) return false;
        make_exact(c.i0);
        make_exact(c.i1);
        c.approx = false;
        c.cf.reset();
        return true;
    }

    // The event of word w of the leg in the cell, if any: its appearance (e0 != e1: whether it
    // exists at either end) or a wrap of segment seg; refined, or recorded as pruned. False:
    // leave the cell (see cell_events).
    bool cell_event(CellScan& c, int leg, int w, int seg, bool e0, bool e1) {
        const int i0 = c.i0, i1 = c.i1;
        int kind;
        if (e0 != e1) {
            kind = kExist;
        } else if (e0 && kCurvature[w][seg] != 0.0) {
            auto jump = [&] {
                return std::fabs(segment(tab(i1)[leg], w, seg) - segment(tab(i0)[leg], w, seg));
            };
            if (c.approx && std::fabs(jump() - kPi) <= 2.0 * arc_margin_ && !go_exact(c))
                return false;
            if (!(jump() > kPi)) return true;
            kind = kWrap;
        } else {
            return true;
        }
        const double lo = knot(i0).alpha, hi = knot(i1).alpha;
        // brackets already refined are found again between their two sides
        bool seen_lo = false, seen_hi = false;
        for (int e = 0; e < c.known; ++e) {
            seen_lo = seen_lo || ws_.events[e].lo == lo;
            seen_hi = seen_hi || ws_.events[e].hi == hi;
        }
        if (seen_lo && seen_hi) return true;
        double flo = event_value(kind, w, seg, tab(i0)[leg]);
        double fhi = event_value(kind, w, seg, tab(i1)[leg]);
        // a wrap bracket whose arc merely crossed pi has no sign change here
        if (!(std::isfinite(flo) && std::isfinite(fhi)) ||
            ((flo > 0) == (fhi > 0) && (flo < 0) == (fhi < 0)))
            return true;
        if (!keep_) {  // the breakpoint report (keep) needs every event refined
            const int v = prune_verdict(c.cf, i0, i1, leg, w, c.approx);
            if (v < 0 && !go_exact(c)) return false;
            if (v == 1 || (v < 0 && prune_verdict(c.cf, i0, i1, leg, w, false) == 1)) {
                ws_.events.push_back({kind + kPruned, leg, w, seg, lo, hi, i0, i1});
                return true;
            }
        }
        if (c.approx && kind == kWrap) {  // the arcs' own bits at both ends
            make_word_exact(i0, leg, w);
            make_word_exact(i1, leg, w);
            flo = event_value(kind, w, seg, tab(i0)[leg]);
            fhi = event_value(kind, w, seg, tab(i1)[leg]);
        }
        refine_event(Event{kind, leg, w, seg, lo, hi}, flo, fhi);
        c.refined = true;
        return true;
    }

    // Can the tours with word w on leg `leg` between knots i0 and i1 be left (their floor above
    // the best knot, with a slack)? 1 yes, 0 no, -1 (approximate tables only) where their error
    // could change the answer. cf: the cell's floors, made on first use.
    int prune_verdict(std::optional<floors::LazyCellFloors>& cf, int i0, int i1, int leg, int w,
                      bool approx) {
        if (!cf)
            cf.emplace(pr_, tab(i0), tab(i1), knot(i0).alpha, knot(i1).alpha,
                       knot(i0).u, knot(i1).u, approx ? 4.0 * arc_margin_ : 0.0);  // arc tests
        const double slack = kFloorSlack * (1.0 + std::fabs(best_));
        const double floor = cf->tours_with(leg, w);
        if (!approx) return floor > best_ + slack;
        // approximate floors: each word's within 1.25 len_margin_ (three arcs and the middle
        // arc's term: floors.hpp), a tour's (two) within 2.5
        if (differs_by_more(floor, best_ + slack)) return 1;
        return differs_by_more(best_ + slack, floor) ? 0 : -1;
    }

    // Refine the event bracketed by ev.lo, ev.hi (f = flo, fhi there), put a knot on either side
    // and record it with those sides.
    void refine_event(Event ev, double flo, double fhi) {
        const int kind = ev.kind, leg = ev.leg, w = ev.word, seg = ev.seg;
        const double lo = ev.lo, hi = ev.hi;
        // an appearance needs only the margins, which cost no transcendental call
        const WordSet words = kind == kExist ? WordSet::none() : WordSet::only(w);
        const double root = illinois(
            [&](double x, double c, double s) {
                return event_value(kind, w, seg, evaluate_leg(pr_, words, x, c, s, leg));
            },
            lo, hi, flo, fhi, 1e-13, count_);
        // Sides: where a word appears its length grows like the square root of the margin, so
        // its side goes where the margin is kExistMargin, not a fixed heading offset away. Each
        // side must show the state of its own end of the bracket; one that does not (it fell in
        // the snap band, or the root is a little off) moves out tenfold.
        double near = kEventHalfWidth;
        const double slope = std::fabs((fhi - flo) / (hi - lo));
        if (kind == kExist) {
            near = std::min(std::max(kExistMargin / slope, 1e-15), kEventHalfWidth);
        } else {
            // an arc within kWrapSnap below a full turn is snapped to 0: the side below the
            // wrap starts out of that band
            near = std::max(kEventHalfWidth, 2.0 * kWrapSnap / slope);
        }
        if (!std::isfinite(near)) near = kEventHalfWidth;
        for (int which = 0; which < 2; ++which) {
            const double fend = which == 0 ? flo : fhi;
            bool want;
            double width;
            if (kind == kExist) {
                want = fend >= 0;
                width = (fhi > 0) == (which == 1) ? near : kEventHalfWidth;
            } else {
                want = fend < 0;
                width = want ? near : kEventHalfWidth;
            }
            double x = 0.0;
            for (int attempt = 0; attempt < 10; ++attempt) {
                x = which == 0 ? std::max(root - width, lo) : std::min(root + width, hi);
                put(nk_, x);
                if (event_side(kind, w, seg, tab(nk_)[leg]) == want) break;
                width *= 10.0;
            }
            if (pr_.inside(x)) best_ = std::min(best_, knot(nk_).total);
            (which == 0 ? ev.lo : ev.hi) = x;
            (which == 0 ? ev.lo_slot : ev.hi_slot) = nk_++;  // the last side tried is kept
        }
        ws_.events.push_back(ev);
    }

    // Knots just inside every existence event (by the lanes kernel where the grid's are).
    void nudge_knots() {
        const int start = nk_;
        std::vector<double>& xs = ws_.nudged;
        xs.clear();
        for (std::size_t e = 0; e < ws_.events.size(); ++e) {
            const Event ev = ws_.events[e];
            if (ev.kind != kExist) continue;
            for (double x : {ev.lo - kNudge, ev.hi + kNudge})
                if (0.0 < x && x < kTwoPi) xs.push_back(x);
        }
        if (lanes_ && !xs.empty()) {
            add_in_lanes(xs);
        } else {
            for (double x : xs) add(x);
        }
        insert_knots(start);
    }

    // ---- 3. stationary points (from here on knots are addressed by rank) ----

    // covered[k] has bit w (leg 0) or bit kCoverLeg + w (leg 1) where the interval between the
    // knots of ranks k and k + 1 lies within the sides of an event of that word: a pair of
    // words is smooth between two knots where no interval between them has its bits. The sides
    // of the refined events go into `sides`, sorted.
    void mark_cover(int m) {
        std::vector<std::uint16_t>& covered = ws_.covered;
        covered.assign(m, 0);
        std::vector<int>& rank_of = ws_.rank_of;
        rank_of.assign(nk_, -1);
        for (int k = 0; k < m; ++k) rank_of[ws_.order[k]] = k;
        // the rank of an event's side: its slot's, or (a heading that was there already, or
        // a slot not known) the rank of its heading
        auto rank = [&](int slot, double x) {
            const int r = slot >= 0 ? rank_of[slot] : -1;
            return r >= 0 ? r : lower_bound_of(ws_.ka, m, x);
        };
        ws_.sides.clear();
        for (const Event& ev : ws_.events) {
            const auto bit = static_cast<std::uint16_t>(1u << (ev.leg * kCoverLeg + ev.word));
            const int end = rank(ev.hi_slot, ev.hi);
            for (int k = rank(ev.lo_slot, ev.lo); k < end; ++k) covered[k] |= bit;
            if (ev.kind < kPruned) {  // the ends of a pruned event's cell are ordinary knots
                for (double x : {ev.lo, ev.hi})
                    ws_.sides.insert(std::upper_bound(ws_.sides.begin(), ws_.sides.end(), x), x);
            }
        }
    }

    // Is the word pair (w1, w2) free of events between the knots of ranks a and b?
    bool smooth(int a, int b, int w1, int w2) const {
        const unsigned bits = 1u << w1 | 1u << (kCoverLeg + w2);
        for (int k = std::min(a, b), end = std::max(a, b); k < end; ++k)
            if (ws_.covered[k] & bits) return false;
        return true;
    }

    double pair_slope(int rank, int w1, int w2) {
        const int i = ws_.order[rank];
        const Knot& k = knot(i);
        const double c = k.u[0], s = k.u[1];
        return leg_slope(pr_, k.alpha, c, s, tab(i)[0], 0, w1) +
               leg_slope(pr_, k.alpha, c, s, tab(i)[1], 1, w2);
    }

    double pair_length(int rank, int w1, int w2) {
        const Knot& k = knot(ws_.order[rank]);
        return k.len[0][w1] + k.len[1][w2];
    }

    void search_stationary() {
        const int m = static_cast<int>(ws_.order.size());
        std::vector<double>& ka = ws_.ka;
        ka.resize(m);
        for (int k = 0; k < m; ++k) ka[k] = knot(ws_.order[k]).alpha;
        double best = kInf;  // the best knot in the window: the optimum is at most this long
        for (int k = 0; k < m; ++k)
            if (pr_.inside(ka[k])) best = std::min(best, knot(ws_.order[k]).total);
        mark_cover(m);
        // the legs of a tour that could come down to the best knot (the pairs' lengths are the
        // legs' alone, without the constraint segment)
        const double bound = best - (pr_.la + pr_.lb) + 1e-9 * (1.0 + std::fabs(best));
        const double pair_rate = floors::csc_rate(pr_, 0) + floors::csc_rate(pr_, 1);
        int n_left = 0, kr = 0;
        for (int k = 0; k < m; ++k) {
            // the word pairs best at this knot and its two neighbours
            int pw1[3], pw2[3], npair = 0;
            for (int n : {std::max(k - 1, 0), k, std::min(k + 1, m - 1)}) {
                const Knot& kn = knot(ws_.order[n]);
                bool fresh = true;
                for (int q = 0; q < npair; ++q)
                    fresh = fresh && !(pw1[q] == kn.best[0] && pw2[q] == kn.best[1]);
                if (fresh) {
                    pw1[npair] = kn.best[0];
                    pw2[npair] = kn.best[1];
                    ++npair;
                }
            }
            // neighbours: the nearest knots at least kNeighbourGap away (closer ones, such as
            // the two sides of an event, differ by rounding only, which must not fake a minimum)
            while (n_left < m && ka[n_left] <= ka[k] - kNeighbourGap) ++n_left;
            while (kr < m && ka[kr] < ka[k] + kNeighbourGap) ++kr;
            const int kl = n_left - 1;
            for (int q = 0; q < npair; ++q)
                stationary_pair(k, kl, kr, pw1[q], pw2[q], bound, pair_rate);
        }
    }

    // a > b (1) or not (0); with approximate tables -1 where their error could change that
    // (infinities are exact: they stand for absent words, which the lanes kernel gets right)
    int above(double a, double b, bool approx) const {
        if (!approx || !(std::isfinite(a) && std::isfinite(b))) return a > b;
        if (differs_by_more(a, b)) return 1;
        if (differs_by_more(b, a)) return 0;
        return -1;
    }

    enum Verdict { kDrop, kKeep, kUnsure };

    // stationary_pair's tests on lengths, at the knots of ranks k, kl, kr: is the pair at a
    // discrete local minimum there that could come down to `bound`? With approximate tables
    // (approx) kUnsure where their error could change the answer.
    Verdict length_tests(int k, int kl, int kr, int w1, int w2, double bound, double pair_rate,
                         bool approx, double& left, double& right) {
        const int m = static_cast<int>(ws_.order.size());
        const std::vector<double>& ka = ws_.ka;
        const double f = pair_length(k, w1, w2);
        left = kInf, right = kInf;
        if (!std::isfinite(f)) return kDrop;
        // is the pair smooth all the way to the neighbour: no event of either word?
        if (kl >= 0 && smooth(k, kl, w1, w2)) left = pair_length(kl, w1, w2);
        if (kr < m && smooth(kr, k, w1, w2)) right = pair_length(kr, w1, w2);
        const int up_l = above(f, left, approx), up_r = above(f, right, approx);
        if (up_l == 1 || up_r == 1 || !(left < kInf || right < kInf)) return kDrop;
        if (up_l < 0 || up_r < 0) return kUnsure;
        // a CSC pair's slope is at most pair_rate: drop the pairs that cannot come down to the
        // best knot between the neighbours
        if (w1 < RLR && w2 < RLR) {
            double low = kInf;
            if (left < kInf) low = 0.5 * (f + left - pair_rate * (ka[k] - ka[kl]));
            if (right < kInf) low = std::min(low, 0.5 * (f + right - pair_rate * (ka[kr] - ka[k])));
            const int high = above(low, bound, approx);  // (low's error is a length's)
            if (high != 0) return high == 1 ? kDrop : kUnsure;
        }
        // the parabola through the three knots bounds the dip: drop pairs that cannot come near
        // the best knot even allowing twice that dip
        if (left < kInf && right < kInf) {
            const double ha = ka[k] - ka[kl], hb = ka[kr] - ka[k];
            if (approx) return parabola_clear(f, left, right, ha, hb, bound) ? kDrop : kUnsure;
            const double sa = (f - left) / ha, sb = (right - f) / hb;
            const double curv = 2.0 * (sb - sa) / (ha + hb);
            if (std::isfinite(curv) && curv > 0 && f - std::max(sa * sa, sb * sb) / curv > bound)
                return kDrop;
        }
        return kKeep;
    }

    // Does the parabola's test drop the pair for every f, left, right within the approximate
    // tables' error of these (the least curvature, the steepest slopes)?
    bool parabola_clear(double f, double left, double right, double ha, double hb,
                        double bound) const {
        const double e = 2.0 * len_margin_;
        const double sa_lo = (f - left - 2.0 * e) / ha, sa_hi = (f - left + 2.0 * e) / ha;
        const double sb_lo = (right - f - 2.0 * e) / hb, sb_hi = (right - f + 2.0 * e) / hb;
        const double curv = 2.0 * (sb_lo - sa_hi) / (ha + hb);
        const double s2 = std::max({sa_lo * sa_lo, sa_hi * sa_hi, sb_lo * sb_lo, sb_hi * sb_hi});
        return std::isfinite(curv) && curv > 0 && differs_by_more(f - e - s2 / curv, bound);
    }

    // The most a CSC pair's slope can be off with approximate tables: a leg's costate is the
    // straight's direction (h + t, within an arc's error) and its last arc's offset r (1 - cos
    // q); the slope weighs the direction by the lever and, for the outbound leg, by B's
    // distance from the goal (at most |goal - target| + |depart|).
    static double slope_margin_of(const TourProblem& pr, double arc_margin) {
        const double gt = std::hypot(pr.goal.x - pr.tx, pr.goal.y - pr.ty);
        return 8.0 * arc_margin * (std::fabs(pr.la) + std::fabs(pr.lb) + pr.r + gt + 1.0);
    }

    // Could the slopes of the CSC pair (w1, w2) at ranks k, kl2, kr2 bracket a root as
    // stationary_pair looks for one (dm < 0 < dr to the right, dl < 0 < dm to the left), in
    // pair_words' tables? The slopes of approximate knots are within slope_margin_.
    bool slopes_may_bracket(int k, int kl2, int kr2, int w1, int w2) {
        const double e = slope_margin_;
        const double dm = pair_slope(k, w1, w2);  // NaN (undefined) in both tables alike
        if (dm < e && kr2 > k && pair_slope(kr2, w1, w2) > -e) return true;
        return dm > -e && kl2 < k && pair_slope(kl2, w1, w2) < e;
    }

    // Bracket and refine a stationary point of the word pair (w1, w2) near the knot of rank k,
    // whose neighbours have ranks kl (-1: none) and kr (m: none), if it is a discrete local
    // minimum there that could come down to `bound`. Approximate grid knots are decided on
    // where their error cannot matter; the slopes and the root use pair_words' tables.
    void stationary_pair(int k, int kl, int kr, int w1, int w2, double bound, double pair_rate) {
        const int m = static_cast<int>(ws_.order.size());
        const std::vector<double>& ka = ws_.ka;
        auto approx_at = [&](int rank) {
            return rank >= 0 && rank < m && is_approx(ws_.order[rank]);
        };
        double left, right;
        Verdict v = kUnsure;
        if (approx_at(k) || approx_at(kl) || approx_at(kr)) {
            v = length_tests(k, kl, kr, w1, w2, bound, pair_rate, true, left, right);
            if (v == kUnsure)
                for (int rank : {k, kl, kr}) {  // the pair's two words suffice
                    if (rank < 0 || rank >= m) continue;
                    make_word_exact(ws_.order[rank], 0, w1);
                    make_word_exact(ws_.order[rank], 1, w2);
                }
        }
        if (v == kUnsure) v = length_tests(k, kl, kr, w1, w2, bound, pair_rate, false, left, right);
        if (v == kDrop) return;
        const int kl2 = left < kInf ? kl : k;
        const int kr2 = right < kInf ? kr : k;
        if (w1 < RLR && w2 < RLR && (approx_at(k) || approx_at(kl2) || approx_at(kr2)) &&
            !slopes_may_bracket(k, kl2, kr2, w1, w2))
            return;
        // the slopes where they decide (the same decisions as taking all three at once)
        auto slope = [&](int rank) {
            make_word_exact(ws_.order[rank], 0, w1);
            make_word_exact(ws_.order[rank], 1, w2);
            return pair_slope(rank, w1, w2);
        };
        const double dm = slope(k);
        double lo, hi, flo, fhi;
        double dr = kNaN;
        if (dm < 0 && kr2 > k) dr = slope(kr2);
        if (dm < 0 && dr > 0 && kr2 > k) {
            lo = ka[k], hi = ka[kr2], flo = dm, fhi = dr;
        } else {
            if (!(dm > 0 && kl2 < k)) return;
            const double dl = slope(kl2);
            if (!(dl < 0)) return;
            lo = ka[kl2], hi = ka[k], flo = dl, fhi = dm;
        }
        const WordSet one = WordSet::only(w1), two = WordSet::only(w2);
        // a heading error e costs ~L'' e^2 / 2 in length: 1e-12 is far below the last digit
        ws_.roots.push_back(illinois(
            [&](double x, double c, double s) {
                const WordTable t0 = evaluate_leg(pr_, one, x, c, s, 0);
                const WordTable t1 = evaluate_leg(pr_, two, x, c, s, 1);
                return leg_slope(pr_, x, c, s, t0, 0, w1) + leg_slope(pr_, x, c, s, t1, 1, w2);
            },
            lo, hi, flo, fhi, 1e-12, count_));
    }

    // ---- 4. the best knot or root; among equals a stationary root ----

    TourSolution best_of_all() {
        const int m = static_cast<int>(ws_.order.size());
        const std::vector<double>& sides = ws_.sides;
        const int ns = static_cast<int>(sides.size());
        TourSolution out;
        int at = 0, best_knot = -1;
        for (int k = 0; k < m; ++k) {
            const double x = ws_.ka[k];
            if (!pr_.inside(x)) continue;
            while (at < ns && sides[at] < x) ++at;
            const bool side = at < ns && sides[at] == x;
            const double v = knot(ws_.order[k]).total;
            if (v < out.total || (v == out.total && out.at_event && !side)) {
                out.alpha = x;
                out.total = v;
                out.at_event = side;
                best_knot = ws_.order[k];
            }
        }
        LegsAt at_best;  // the best root's tour
        for (double x : ws_.roots) {
            const LegTables tab = evaluate_both(pr_, pr_.allowed, x);
            ++count_;
            double b[2] = {kInf, kInf};
            for (int leg = 0; leg < 2; ++leg)
                for (int w = 0; w < kWords; ++w) {
                    const double v = tab[leg].seg[w].sum() * pr_.r;
                    if (v < b[leg]) b[leg] = v;  // NaN (absent) is never below
                }
            const double v = b[0] + b[1] + (pr_.la + pr_.lb);
            if (!pr_.inside(x)) continue;
            if (v < out.total || (v == out.total && out.at_event)) {
                out.alpha = x;
                out.total = v;
                out.at_event = false;
                best_knot = -1;
                at_best = legs_of(tab, pr_.r);
            }
        }
        report_legs(out, best_knot, at_best);
        out.alpha = py_mod(out.alpha, kTwoPi);
        out.evaluations = count_;
        return out;
    }

    // The legs at the best heading, where it was evaluated by pair_words at that very heading
    // (a knot at 2 pi is reported at 0, a heading evaluated anew).
    void report_legs(TourSolution& out, int best_knot, const LegsAt& at_root) {
        if (!(py_mod(out.alpha, kTwoPi) == out.alpha)) return;
        LegsAt legs = at_root;
        if (best_knot >= 0) {
            if (is_approx(best_knot)) return;
            const Knot& k = knot(best_knot);
            legs = {k.len[0][k.best[0]] + k.len[1][k.best[1]], {k.best[0], k.best[1]}};
        }
        out.legs = legs.legs;
        out.word = legs.word;
    }
};

// The grid's knots by the lanes kernel where the CPU has AVX2 (simd/tables.hpp; its AVX-512
// build where the level is avx512), whose approximate tables the search uses only where they
// decide as pair_words' would: the same answers as the baseline's pair_words grid, bit for bit.
// The rest of the search is one copy, built for the x86-64 baseline. (It was once compiled
// again for AVX2 and flattened, every call inlined down to pair_words: 3 % slower than this.)
// (Targets other than x86-64 have the baseline only: DUBTOUR_X86 is 0, CMakeLists.txt.)
simd::PairWordsLanes grid_lanes() {
#if DUBTOUR_X86
    static const simd::Level level = simd::active_level();
    if (level >= simd::Level::avx512) return simd::pair_words_avx512;
    if (level >= simd::Level::avx2) return simd::pair_words_avx2;
#endif
    return nullptr;
}

}  // namespace

// vatan2 and vacos are within ~1.5e-15 of libm; the few additions and mod2pi after them round
// to an ulp of at most 8 pi + |h0| + |h1| each (under 2e-15 (13 + |h0| + |h1|) in all). Taken
// with a hundredfold margin; 0 (no lanes kernel) beyond kHeadingMax, as the block kernel does.
double simd::lanes_arc_margin(double h0, double h1) {
    const double heading = std::fabs(h0) + std::fabs(h1);
    if (!(heading <= simd::kHeadingMax)) return 0.0;
    return 1e-12 + 2e-13 * heading;
}

// Chosen once, as the batch kernel's level (DUBTOUR_SIMD=baseline or scalar: none).
simd::PairWordsLanes simd::active_pair_words_lanes() {
    static const simd::PairWordsLanes lanes = grid_lanes();
    return lanes;
}

TourSolution solve(const TourProblem& pr, int grid, bool keep, Workspace& ws) {
    static const simd::PairWordsLanes lanes = grid_lanes();
    return Search(pr, grid, keep, ws, lanes).run();
}

}  // namespace dubtour
