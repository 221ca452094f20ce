// The Dubins interval problem (DIP): the shortest path of bounded curvature from a point with
// its heading anywhere in one interval to a point with its heading anywhere in another.
//
// Why closed forms suffice (Manyam, Rathinam, Casbeer & Garcia, "Shortest paths of bounded
// curvature for the Dubins interval problem", arXiv 1507.06980; used for the DTSP bound in
// Manyam & Rathinam, arXiv 1506.08752). An optimal path exists (Filippov) and every piece of it
// is a Dubins path, so it is CSC or CCC. With lambda the costate of Pontryagin's principle,
// lambda_h is, along the path, proportional to the signed distance to a fixed line l (the
// switching line): arcs switch on l, straights lie on l. A heading interior to its interval is
// free, so its transversality condition puts that end on l:
//   - with a straight in the path (normal case, |lambda_xy| = lambda_0) every contact with l
//     is tangent, so an arc leaving l never comes back: a free start gives S C, a free end C S,
//     both free S alone;
//   - without one, every arc from l back to l turns the same 2 pi - 2 alpha >= pi (alpha the
//     angle at which the path crosses l, pi / 2 in the abnormal case): a free start gives C C
//     with the first arc from l to l, or C C C with its first two arcs equal; both ends free
//     give one to three equal arcs whose chords lie along the segment between the points.
// With both headings on their boundaries the path is the Dubins shortest path between those
// (kernel.hpp). The DIP length is the least of the candidates whose free headings land in
// their intervals. Every candidate is a path that can be flown (the tests fly each one through
// the kernel), so the least is the DIP length itself, not only a bound of it.
//
// Rounding: headings are accepted up to kIntervalTol outside their interval and angles of the
// ill-conditioned closed forms are rounded the way that shortens the path, so that errors can
// only lower the value; the caller (dubtour.order) subtracts a margin for what is left.
//
// Map of this header:
//   HeadingInterval, IntervalEnd, IntervalPath ... the problem's ends and a candidate
//   turning helpers ...... circle centres, headings on circles, turns in a direction
//   free_start ........... a free start heading, a fixed end heading (S C, C C, C C C)
//   free_both ............ both headings free (S, one to three equal arcs)
//   interval_shortest .... the least over the corners and every candidate
#pragma once

#include <cmath>

#include "dubtour/kernel.hpp"

namespace dubtour::interval {

// How far (radians) outside its interval a candidate's heading may be and still count: more
// than the rounding of the ill-conditioned closed forms near their singular ends.
constexpr double kIntervalTol = 1e-8;
constexpr double kEps = 2.220446049250313e-16;

// x wrapped to [-pi, pi).
inline double wrap_pi(double x) { return x - kTwoPi * std::floor((x + kPi) * kInvTwoPi); }

// Headings centre - half ... centre + half (half in [0, pi]; pi: every heading).
struct HeadingInterval {
    double centre = 0.0;
    double half = 0.0;
    bool full() const { return half >= kPi; }
    bool contains(double h) const {
        return full() || std::fabs(wrap_pi(h - centre)) <= half + kIntervalTol;
    }
};

// One end of the problem: a point and the interval of its heading.
struct IntervalEnd {
    double x = 0.0, y = 0.0;
    HeadingInterval heading;
};

// How a candidate path is made (C an arc of radius r, S a straight).
enum class PathFamily : int {
    none = -1,
    corner = 0,        // both headings on their boundaries: the Dubins shortest path
    straight_arc = 1,  // S C, free start (or C S, free end)
    arc_arc = 2,       // C C, the arc at the free end from the switching line back to it
    three_arcs = 3,    // C C C, the two arcs at the free end equal
    straight = 4,      // S, both free
    equal_arcs = 5,    // one to three equal arcs along the chord, both free
};

// A candidate: its length and its end headings.
struct IntervalPath {
    double length = kInf;
    double h0 = kNaN, h1 = kNaN;
    PathFamily family = PathFamily::none;
};

// ---- turning helpers (s = +1 left, -1 right) ----

struct Point {
    double x, y;
};

// Centre of the circle turned on in direction s from (x, y) with heading h.
inline Point centre_of(double x, double y, double h, double s, double r) {
    return {x - s * r * std::sin(h), y + s * r * std::cos(h)};
}

// Heading of a vehicle at (x, y) turning in direction s on the circle centred at c.
inline double heading_on(const Point& c, double x, double y, double s) {
    return std::atan2(y - c.y, x - c.x) + s * kHalfPi;
}

// The turn (radians, [0, 2 pi)) from heading h0 to h1 in direction s. mod2pi sends a value a
// rounding error below a full turn to 0: an error that can only shorten the path.
inline double turn(double h0, double h1, double s) { return mod2pi(s * (h1 - h0)); }

inline void keep(IntervalPath& best, double length, double h0, double h1, PathFamily f) {
    if (length < best.length) best = {length, h0, h1, f};
}

// ---- a free start heading, the end heading fixed at b ----

// The circle the path ends on (direction s, centre c) and where the start is from its centre.
struct EndCircle {
    Point c;
    double s;
    double vx, vy, d;  // p - c and its length
};

inline EndCircle end_circle(const IntervalEnd& p, const IntervalEnd& q, double sb, double cb,
                            double s, double r) {
    const Point c{q.x - s * r * sb, q.y + s * r * cb};
    const double vx = p.x - c.x, vy = p.y - c.y;
    return {c, s, vx, vy, std::sqrt(vx * vx + vy * vy)};
}

// S C: a straight from p tangent to the end circle, then the arc to (q, b).
inline void straight_arc(const IntervalEnd& p, const EndCircle& e, double b, double r,
                         IntervalPath& best) {
    const double d = e.d;
    if (d < r * (1.0 - 1e-9)) return;  // p inside the circle: no tangent
    const double tangent = d > r ? std::sqrt((d - r) * (d + r)) : 0.0;
    if (tangent >= best.length) return;
    // the tangent point is gamma from p's radius, toward the turn; the length is stationary in
    // d here (its slope is tangent / d), so tangent and gamma from the same d keep it accurate
    const double gamma = std::atan2(tangent, r);
    const double h0 = std::atan2(e.vy, e.vx) + e.s * (gamma + kHalfPi);
    if (!p.heading.contains(h0)) return;
    keep(best, tangent + r * turn(h0, b, e.s), h0, b, PathFamily::straight_arc);
}

// C C: an arc (direction -s) from p to the end circle, then the arc to (q, b); the circles
// tangent, the first through p: up to two solutions. (Only a first arc of pi or more can be
// optimal, so the caller skips this when a path of pi r is known.)
inline void arc_arc(const IntervalEnd& p, const EndCircle& e, double b, double r,
                    IntervalPath& best) {
    const double d = e.d, s = e.s;
    if (d < r * (1.0 - 1e-9) || d > 3.0 * r * (1.0 + 1e-9)) return;
    const double ux = e.vx / d, uy = e.vy / d;
    const double along = (d * d + 3.0 * r * r) / (2.0 * d);  // from c toward p
    const double off = std::sqrt(std::fmax(4.0 * r * r - along * along, 0.0));
    for (double side : {1.0, -1.0}) {
        const Point c1{e.c.x + along * ux - side * off * uy, e.c.y + along * uy + side * off * ux};
        const Point j{0.5 * (c1.x + e.c.x), 0.5 * (c1.y + e.c.y)};
        const double h0 = heading_on(c1, p.x, p.y, -s);
        if (!p.heading.contains(h0)) continue;
        const double hj = heading_on(c1, j.x, j.y, -s);
        keep(best, r * (turn(h0, hj, -s) + turn(hj, b, s)), h0, b, PathFamily::arc_arc);
    }
}

// C C C (directions s, -s, s) with the first two arcs equal, 2 pi - 2 alpha each, ending on
// the end circle. In the frame of the start heading h0 the start is at
// r (2 sin 2 alpha, s (2 cos 2 alpha - 3)) from the end circle's centre, so
// |p - c|^2 = r^2 (13 - 12 cos 2 alpha) fixes alpha and then h0. (At least 2 pi r long.)
inline void three_arcs(const IntervalEnd& p, const EndCircle& e, double b, double r,
                       IntervalPath& best) {
    const double cos2a = (13.0 - e.d * e.d / (r * r)) / 12.0;
    if (std::fabs(cos2a) > 1.0 + 1e-9) return;
    // alpha rounded up (cos 2 alpha down): the arcs 2 pi - 2 alpha rounded down
    const double two_a = std::acos(std::fmax(std::fmin(cos2a - 4.0 * kEps, 1.0), -1.0));
    const double fx = 2.0 * std::sin(two_a), fy = e.s * (2.0 * std::cos(two_a) - 3.0);
    const double h0 = std::atan2(e.vy, e.vx) - std::atan2(fy, fx);
    if (!p.heading.contains(h0)) return;
    const double arc = kTwoPi - two_a;
    keep(best, r * (2.0 * arc + turn(h0, b, e.s)), h0, b, PathFamily::three_arcs);
}

// Every candidate with the start heading free and the end heading b; the families that
// cannot beat the best path known (by their least length) are skipped.
inline void free_start(const IntervalEnd& p, const IntervalEnd& q, double b, double r,
                       IntervalPath& best) {
    const double sb = std::sin(b), cb = std::cos(b);
    for (double s : {1.0, -1.0}) {
        const EndCircle e = end_circle(p, q, sb, cb, s, r);
        straight_arc(p, e, b, r, best);
        if (best.length > kPi * r) arc_arc(p, e, b, r, best);
        if (best.length > kTwoPi * r) three_arcs(p, e, b, r, best);
    }
}

// The same with the end free and the start heading a: the reversed path (the end flown
// backwards, headings turned by pi, left and right swapped) has the same length.
inline void free_end(const IntervalEnd& p, double a, const IntervalEnd& q, double r,
                     IntervalPath& best) {
    IntervalEnd rq = q, rp = p;
    rq.heading.centre += kPi;
    IntervalPath back;
    free_start(rq, rp, a + kPi, r, back);
    if (back.length < best.length) best = {back.length, a, back.h0 - kPi, back.family};
}

// ---- both headings free ----

inline void free_both(const IntervalEnd& p, const IntervalEnd& q, double r, IntervalPath& best) {
    const double dx = q.x - p.x, dy = q.y - p.y;
    const double d = std::sqrt(dx * dx + dy * dy);
    if (d == 0.0) {  // one point: the empty path where the intervals meet
        const HeadingInterval& i = p.heading;
        const HeadingInterval& j = q.heading;
        if (i.full() || j.full() ||
            std::fabs(wrap_pi(i.centre - j.centre)) <= i.half + j.half + kIntervalTol) {
            // a heading in both: j's centre, or the end of i nearest it
            const double h = i.full() ? j.centre
                                      : i.centre + std::fmax(-i.half, std::fmin(
                                                     i.half, wrap_pi(j.centre - i.centre)));
            keep(best, 0.0, h, h, PathFamily::straight);
        }
    }
    const double phi = std::atan2(dy, dx);
    if (d > 0.0 && p.heading.contains(phi) && q.heading.contains(phi))
        keep(best, d, phi, phi, PathFamily::straight);
    // k arcs of 2 pi - 2 alpha each, crossing the chord at alpha: d = 2 k r sin alpha; at
    // least k pi r long
    for (int k = 1; k <= 3 && best.length > k * kPi * r; ++k) {
        const double x = d / (2.0 * k * r);
        if (x > 1.0 + 1e-12) continue;
        const double alpha = std::asin(std::fmin(x * (1.0 + 4.0 * kEps), 1.0));  // rounded up
        const double arc = kTwoPi - 2.0 * alpha;
        for (double s : {1.0, -1.0}) {
            const double h0 = phi + kPi + s * alpha;
            const double h1 = k % 2 ? h0 + s * arc : h0;
            if (p.heading.contains(h0) && q.heading.contains(h1))
                keep(best, k * r * arc, h0, h1, PathFamily::equal_arcs);
        }
    }
}

// ---- the whole problem ----

// The boundary headings of an interval: one for a single heading or a full circle, else two.
inline int boundaries(const HeadingInterval& i, double out[2]) {
    if (i.half == 0.0 || i.full()) {
        out[0] = i.full() ? i.centre + kPi : i.centre;
        return 1;
    }
    out[0] = i.centre - i.half;
    out[1] = i.centre + i.half;
    return 2;
}

// The corners: every pair of boundary headings (at most four).
struct Corners {
    int n = 0;
    double h0[4], h1[4];
};

inline Corners corners(const IntervalEnd& p, const IntervalEnd& q) {
    double hp[2], hq[2];
    const int np = boundaries(p.heading, hp), nq = boundaries(q.heading, hq);
    Corners c;
    for (int i = 0; i < np; ++i)
        for (int j = 0; j < nq; ++j) {
            c.h0[c.n] = hp[i];
            c.h1[c.n++] = hq[j];
        }
    return c;
}

// The candidates with a free heading, given the best corner (or any path known) in best.
inline void free_candidates(const IntervalEnd& p, const IntervalEnd& q, double r,
                            IntervalPath& best) {
    double hp[2], hq[2];
    const int np = boundaries(p.heading, hp), nq = boundaries(q.heading, hq);
    if (p.heading.half > 0.0)
        for (int j = 0; j < nq; ++j) free_start(p, q, hq[j], r, best);
    if (q.heading.half > 0.0)
        for (int i = 0; i < np; ++i) free_end(p, hp[i], q, r, best);
    if (p.heading.half > 0.0 && q.heading.half > 0.0) free_both(p, q, r, best);
}

// The shortest path from p (heading in its interval) to q (heading in its), radius r: its
// length and end headings. (The array driver prices the corners by the batch kernel instead.)
inline IntervalPath interval_shortest(const IntervalEnd& p, const IntervalEnd& q, double r) {
    IntervalPath best;
    const Corners c = corners(p, q);
    for (int i = 0; i < c.n; ++i)
        keep(best,
             r * pair_shortest(Pose::of(p.x, p.y, c.h0[i]), Pose::of(q.x, q.y, c.h1[i]), r,
                               WordSet::all()),
             c.h0[i], c.h1[i], PathFamily::corner);
    free_candidates(p, q, r, best);
    return best;
}

}  // namespace dubtour::interval
