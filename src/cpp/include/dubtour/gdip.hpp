// The generalised Dubins interval problem (GDIP) between two disks: the shortest path of bounded
// curvature from any point within rho0 of c0, heading in interval I0, to any point within rho1
// of c1, heading in I1. Candidate families after Váňa & Faigl, "Optimal solution of the
// Generalized Dubins Interval Problem" (RSS 2018; Autonomous Robots 2020,
// doi 10.1007/s10514-020-09932-x); the derivation and the code here are this project's own.
//
// Why a finite set of end points suffices.
//  1. Reduction to one disk. Dubins lengths depend on the ends only through p1 - p0, and the
//     set of p1 - p0 over the two disks is the disk of radius R = rho0 + rho1 round c1 - c0
//     (a Minkowski sum). So the GDIP is the problem P: from the point O = 0, heading in I0, to
//     a point v of the disk D (centre c = c1 - c0, radius R), heading in I1. (R = 0: the DIP.)
//  2. An optimum of P exists (Filippov) and satisfies Pontryagin's principle with the
//     transversality conditions of its end sets. lambda_xy is constant; lambda_h is
//     proportional to the signed distance to a line l parallel to lambda_xy (interval.hpp).
//     - v inside D: v is free, lambda_xy = 0, so lambda_h is constant and nonzero (H = 0):
//       the path is empty (O in D, the intervals meet) or one arc from a boundary heading of
//       I0 to one of I1.
//     - v on the circle G bounding D: lambda_xy is along the normal, so l is parallel to
//       v - c. A heading interior to its interval puts that end on l (as in the DIP).
//  3. The families (a = a boundary heading of I0, b one of I1, s the turn directions):
//     empty; one arc (a to b) ending inside D; one arc from a crossing G (any end heading);
//     end heading free: l through c and v, so
//        S (both free, along the line O c: v = c -+ R c/|c|; the equal-arcs families of the
//        DIP with both ends free lie on the same line), C S with the straight aimed at c,
//        C C with the last arc from l to l (a quadratic in the tangency angle), C C C with the
//        last two arcs equal (a quadratic in the crossing angle's sine);
//     both headings on boundaries: l parallel to v - c, so
//        C S C with the straight parallel to v - c (n(beta) . w = const: two or four beta),
//        C C with the end circle on a circle of radius R round c' and tangent to the start
//        circle (two circles' intersections), C C C with the end circle's centre on the line
//        through the start circle's centre f and c' (the switching points' chord f c' / 2 is
//        along l): the same two points as the same-side C S C's (its straight is along f c');
//     start heading free, end heading on a boundary: the path reversed (headings + pi) is a
//     path of the same problem from O to -v with the disk round -c and the intervals swapped,
//     whose start heading is on a boundary: the free-end families there.
//     The optimal path ends at one of these candidate points v, so the least over them of the
//     DIP from (O, I0) to (v, I1) (interval.hpp, exact for two points) is the GDIP value;
//     every candidate is a path that can be flown (the tests fly each), so the least is not
//     below the GDIP either. A family that starts at a boundary heading a is priced with the
//     start heading fixed at a (still a flyable path, and exact at that family's optimum).
//  Families that cannot beat the best length known are skipped: C C with a free end is at
//  least max(pi r, |c| - R + (pi - 2) r) long, C C C with a free end max(2 pi r,
//  |c| - R + (2 pi - 4) r); a corner (or pair of corners) whose floor over the whole disk is
//  no shorter than the best is skipped whole; a candidate whose floor is no shorter is not
//  priced. The C S C (same side, circles over 4 r apart) and the C S with a free end are
//  priced as those paths in closed form, not by the DIP at their end points: at the family's
//  optimum that is the optimum, and elsewhere it is a path that is flown, so the least over
//  the candidates is unchanged (checked on 10^5 random pairs against the DIP-priced version).
//
// Rounding: the points are on G to rounding and the DIP rounds down (interval.hpp); the caller
// subtracts a margin.
#pragma once

#include <cmath>

#include "dubtour/interval.hpp"
#include "dubtour/kernel.hpp"

namespace dubtour::gdip {

using interval::HeadingInterval;
using interval::IntervalEnd;
using interval::Point;

// One end of the problem: a disk (centre, radius rho >= 0) and the interval of the heading.
struct DiskEnd {
    double x = 0.0, y = 0.0, rho = 0.0;
    HeadingInterval heading;
};

// How the best candidate point was found.
enum class Family : int {
    none = -1,
    point = 0,         // rho0 + rho1 = 0: the DIP itself
    empty = 1,         // the start in the disk: the empty path
    arc_inside = 2,    // one arc from a boundary heading to one, ending inside
    arc_crossing = 3,  // one arc crossing the circle
    line = 4,          // both free: the line from the start through the centre
    arc_straight = 5,  // C S, the straight aimed at the centre
    csc = 6,           // C S C, the straight parallel to the end's normal
    arc_arc = 7,       // C C, both headings on boundaries
    arc_arc_free = 8,  // C C, the last arc from l to l
    ccc_free = 9,      // C C C, the last two arcs equal
    centred = 10,      // concentric disks: lines through the centre
    centre = 11,       // the disk's centre (once a seed; no longer tried)
};

// A solution: its length, the start and end states, and the family of its end point.
struct GdipPath {
    double length = kInf;
    double x0 = kNaN, y0 = kNaN, h0 = kNaN;
    double x1 = kNaN, y1 = kNaN, h1 = kNaN;
    Family family = Family::none;
};

namespace detail {

// n(h): the unit normal to the left of heading h; u(h) the unit vector of h.
inline Point unit(double h) { return {std::cos(h), std::sin(h)}; }
inline Point left_normal(double h) { return {-std::sin(h), std::cos(h)}; }

// The boundary headings of an interval (none for a full turn).
inline int corners_of(const HeadingInterval& i, double out[2]) {
    if (i.full()) return 0;
    if (i.half == 0.0) {
        out[0] = i.centre;
        return 1;
    }
    out[0] = i.centre - i.half;
    out[1] = i.centre + i.half;
    return 2;
}

// A floor of every path from (O, heading in i0) to a point at least d away, in a direction
// within spread of phi, heading in i1 (the floors of dubtour.bound._link_bound, proved there):
// the distance d; the turn between the intervals; and with a (b) the least angle between the
// start (end) interval and the chord's direction, d + r (a - sin a) once d > r sin a (likewise
// b), d + r (a - sin a) + r (b - sin b) once d > r min(sin a + b, sin b + a). Every step holds
// for any d, a, b at or below the path's own.
inline double floor_of(double d, double phi, double spread, const HeadingInterval& i0,
                       const HeadingInterval& i1, double r) {
    double out = d;
    const double rot = std::fabs(interval::wrap_pi(i1.centre - i0.centre)) - std::fmin(i0.half, kPi)
                       - std::fmin(i1.half, kPi);
    out = std::fmax(out, r * rot);
    if (d == 0.0) return out * (1.0 - 1e-12);
    const double a =
        std::fmax(std::fabs(interval::wrap_pi(phi - i0.centre)) - i0.half - spread, 0.0);
    const double b =
        std::fmax(std::fabs(interval::wrap_pi(phi - i1.centre)) - i1.half - spread, 0.0);
    const double sa = std::sin(a), sb = std::sin(b);
    const double ea = r * (a - sa), eb = r * (b - sb);
    if (d > r * sa) out = std::fmax(out, d + ea);
    if (d > r * sb) out = std::fmax(out, d + eb);
    if (d > r * std::fmin(sa + b, sb + a)) out = std::fmax(out, d + ea + eb);
    // shaved by a relative 1e-12 so that rounding never lifts it above a path
    return out * (1.0 - 1e-12);
}

// The floor of every path from (O, heading in i0) to (v, heading in i1), cheap beside the DIP.
inline double floor_to(double vx, double vy, const HeadingInterval& i0,
                       const HeadingInterval& i1, double r) {
    const double d = std::sqrt(vx * vx + vy * vy);
    return floor_of(d, d == 0.0 ? 0.0 : std::atan2(vy, vx), 0.0, i0, i1, r);
}

// Where the disk D of P is seen from O: every point v of it (and every candidate point, which
// is on its circle to rounding: the radius is raised for that) is at least d away, in a
// direction within spread of phi. A family of candidates whose floor from here is no shorter
// than the best path known is skipped whole.
struct DiskView {
    double d = 0.0, phi = 0.0, spread = kPi;
    double floor(const HeadingInterval& i0, const HeadingInterval& i1, double r) const {
        return floor_of(d, phi, spread, i0, i1, r);
    }
};

inline DiskView view_of(double cx, double cy, double R) {
    const double dc = std::sqrt(cx * cx + cy * cy), Rs = R * (1.0 + 1e-9) + 1e-15 * dc;
    if (!(dc > Rs)) return {};
    return {dc - Rs, std::atan2(cy, cx), std::asin(Rs / dc) * (1.0 + 1e-12) + 1e-15};
}

// The reduced problem P (point, interval) -> (disk, interval), in the start's frame, and
// where its disk is seen from O.
struct Reduced {
    double cx, cy, R;
    HeadingInterval i0, i1;
    DiskView view;
};

// The least DIP over the candidate points of P. A candidate is priced in the frame of `orig`;
// one found on the reversed problem is mapped back (v -> -v, the fixed headings swapped).
struct Search {
    const Reduced& orig;
    double r;
    GdipPath best;  // x1, y1: the end point v in P's frame (x0 = y0 = 0)
    bool reversed = false;

    // A path from (O, a) to (v, b) of this length, built by a family, in the current
    // problem's frame (mapped back if reversed, as in add).
    void add_path(double vx, double vy, double a, double b, double length, Family f) {
        if (!(length < best.length)) return;
        if (reversed)
            best = {length, 0.0, 0.0, b + kPi, -vx, -vy, a + kPi, f};
        else
            best = {length, 0.0, 0.0, a, vx, vy, b, f};
    }

    // v in the current problem's frame; fix0 / fix1: that end's heading fixed at a / b.
    void add(double vx, double vy, bool fix0, double a, bool fix1, double b, Family f) {
        if (reversed) {
            vx = -vx, vy = -vy;
            const bool f0 = fix1, f1 = fix0;
            const double a0 = b + kPi, b1 = a + kPi;
            fix0 = f0, fix1 = f1, a = a0, b = b1;
        }
        const HeadingInterval j0 = fix0 ? HeadingInterval{a, 0.0} : orig.i0;
        const HeadingInterval j1 = fix1 ? HeadingInterval{b, 0.0} : orig.i1;
        if (!(vx * vx + vy * vy < best.length * best.length)) return;  // NaN, or too far
        if (!(floor_to(vx, vy, j0, j1, r) < best.length)) return;       // cannot be shorter
        if (fix0 && fix1) {
            const double len =
                r * pair_shortest(Pose::of(0.0, 0.0, a), Pose::of(vx, vy, b), r, WordSet::all());
            if (len < best.length) best = {len, 0.0, 0.0, a, vx, vy, b, f};
            return;
        }
        // a family with a free heading at an end is priced by the DIP's families with that
        // heading free only: its optimum has that heading inside its interval (one on the
        // interval's end is a corner family's, at that family's own points)
        const IntervalEnd p{0.0, 0.0, j0};
        const IntervalEnd q{vx, vy, j1};
        interval::IntervalPath path{best.length, kNaN, kNaN, interval::PathFamily::none};
        if (fix0)
            interval::free_end(p, a, q, r, path);
        else if (fix1)
            interval::free_start(p, q, b, r, path);
        else
            interval::free_both(p, q, r, path);
        if (path.length < best.length)
            best = {path.length, 0.0, 0.0, path.h0, vx, vy, path.h1, f};
    }
};

// The points of the circles (a, ra) and (b, rb) (none, one or two).
inline int circle_meet(Point a, double ra, Point b, double rb, Point out[2]) {
    const double dx = b.x - a.x, dy = b.y - a.y, d = std::sqrt(dx * dx + dy * dy);
    if (d == 0.0 || d > ra + rb || d < std::fabs(ra - rb)) return 0;
    const double along = (d * d + ra * ra - rb * rb) / (2.0 * d);
    const double off = std::sqrt(std::fmax(ra * ra - along * along, 0.0));
    const double ux = dx / d, uy = dy / d;
    out[0] = {a.x + along * ux - off * uy, a.y + along * uy + off * ux};
    out[1] = {a.x + along * ux + off * uy, a.y + along * uy - off * ux};
    return 2;
}

// The real roots of a x^2 + b x + c = 0 (a != 0), at most two.
inline int quadratic(double a, double b, double c, double out[2]) {
    const double disc = b * b - 4.0 * a * c;
    if (!(disc >= -1e-12 * (b * b + std::fabs(4.0 * a * c)))) return 0;
    const double sq = std::sqrt(std::fmax(disc, 0.0));
    out[0] = (-b - sq) / (2.0 * a);
    out[1] = (-b + sq) / (2.0 * a);
    return 2;
}

// ---- the families with the start heading at a boundary a and the end heading free ----

// One arc from (O, a) in direction s, where its circle crosses G.
inline void arc_crossing(const Reduced& P, double a, double s, double r, Search& S) {
    const Point n = left_normal(a);
    const Point f{s * r * n.x, s * r * n.y};
    Point v[2];
    const int k = circle_meet(f, r, {P.cx, P.cy}, P.R, v);
    for (int i = 0; i < k; ++i) S.add(v[i].x, v[i].y, true, a, false, 0.0, Family::arc_crossing);
}

// C S: the tangent from the start circle that is aimed at c, stopped R before it.
inline void arc_straight(const Reduced& P, double a, double s, double r, Search& S) {
    const Point n = left_normal(a);
    const double wx = P.cx - s * r * n.x, wy = P.cy - s * r * n.y;
    const double d = std::sqrt(wx * wx + wy * wy);
    if (d < r) return;
    const double L = std::sqrt(std::fmax((d - r) * (d + r), 0.0));
    const double psi = std::atan2(wy, wx) - s * std::atan2(L, r) + s * kHalfPi;
    // priced as that path, the arc a -> psi and the straight, where its end heading psi is
    // free (inside I1) and the straight reaches G before c
    if (!(L >= P.R) || !P.i1.contains(psi)) return;
    const Point e = unit(psi);
    S.add_path(P.cx - P.R * e.x, P.cy - P.R * e.y, a, psi, r * mod2pi(s * (psi - a)) + (L - P.R),
               Family::arc_straight);
}

// C C, the last arc from l back to l with l through c: with w = c - f (f the start circle's
// centre), the second circle at f + 2 r u(gamma) and x = cos(gamma - angle w), the power of c
// gives R^2 |c - j|^2 = (|c - g|^2 - r^2)^2, a quadratic in x; v is on the line j c, R from c.
inline void arc_arc_free(const Reduced& P, double a, double s, double r, Search& S) {
    const Point n = left_normal(a);
    const Point f{s * r * n.x, s * r * n.y};
    const double wx = P.cx - f.x, wy = P.cy - f.y, rho = std::sqrt(wx * wx + wy * wy);
    if (rho == 0.0) return;
    const double k = rho * rho + 3.0 * r * r, R2 = P.R * P.R;
    double x[2];
    const int m = quadratic(16.0 * rho * rho * r * r, 2.0 * R2 * rho * r - 8.0 * rho * r * k,
                            k * k - R2 * (rho * rho + r * r), x);
    const double phi = std::atan2(wy, wx);
    for (int i = 0; i < m; ++i) {
        if (std::fabs(x[i]) > 1.0 + 1e-9) continue;
        const double dg = std::acos(std::fmax(std::fmin(x[i], 1.0), -1.0));
        for (double sg : {1.0, -1.0}) {
            const Point u = unit(phi + sg * dg);
            const double jx = f.x + r * u.x, jy = f.y + r * u.y;
            const double dx = P.cx - jx, dy = P.cy - jy, dl = std::sqrt(dx * dx + dy * dy);
            if (dl == 0.0) continue;
            // of the two points R from c on the line j c, the one on the second circle
            const double gx = f.x + 2.0 * r * u.x, gy = f.y + 2.0 * r * u.y;
            const double ax = P.cx + P.R * dx / dl - gx, ay = P.cy + P.R * dy / dl - gy;
            const double bx = P.cx - P.R * dx / dl - gx, by = P.cy - P.R * dy / dl - gy;
            const double t = std::fabs(std::sqrt(ax * ax + ay * ay) - r) <=
                                     std::fabs(std::sqrt(bx * bx + by * by) - r)
                                 ? 1.0
                                 : -1.0;
            S.add(P.cx + t * P.R * dx / dl, P.cy + t * P.R * dy / dl, true, a, false, 0.0,
                  Family::arc_arc_free);
        }
    }
}

// C C C, the last two arcs equal (each 2 pi - 2 alpha, crossing l at alpha), l through c: in
// l's frame (u along l) f - c = (sigma R - 5 tau r sin alpha) u - s' r cos alpha u_perp, so
// |f - c|^2 = R^2 + r^2 - 10 sigma tau R r x + 24 r^2 x^2 with x = sin alpha.
inline void ccc_free(const Reduced& P, double a, double s, double r, Search& S) {
    const Point n = left_normal(a);
    const double gx = s * r * n.x - P.cx, gy = s * r * n.y - P.cy;
    const double rho2 = gx * gx + gy * gy, phi = std::atan2(gy, gx);
    for (double eps : {1.0, -1.0}) {
        double x[2];
        const int m = quadratic(24.0 * r * r, -10.0 * eps * P.R * r, P.R * P.R + r * r - rho2, x);
        for (int i = 0; i < m; ++i) {
            if (x[i] < -1e-9 || x[i] > 1.0 + 1e-9) continue;
            const double xs = std::fmax(std::fmin(x[i], 1.0), 0.0);
            // the last two arcs alone are 2 (2 pi - 2 alpha) r (alpha rounded up)
            if (2.0 * r * (kTwoPi - 2.0 * std::asin(std::fmin(xs * (1.0 + 1e-9), 1.0))) >=
                S.best.length)
                continue;
            const double ca = std::sqrt(std::fmax(1.0 - xs * xs, 0.0));
            for (double sigma : {1.0, -1.0})
                for (double side : {1.0, -1.0}) {
                    const double tau = eps * sigma;
                    const double theta =
                        phi - std::atan2(-side * r * ca, sigma * P.R - 5.0 * tau * r * xs);
                    const Point u = unit(theta);
                    S.add(P.cx + sigma * P.R * u.x, P.cy + sigma * P.R * u.y, true, a, false,
                          0.0, Family::ccc_free);
                }
        }
    }
}

// Every family with the start heading at a boundary and the end heading free.
inline void corner_free(const Reduced& P, double r, Search& S) {
    double c0[2], floor0[2];
    const int n0 = corners_of(P.i0, c0);
    // a corner from which no path to the disk can beat the best known has no candidate to add
    for (int i = 0; i < n0; ++i) floor0[i] = P.view.floor({c0[i], 0.0}, P.i1, r);
    for (int i = 0; i < n0; ++i)
        for (double s : {1.0, -1.0}) {
            if (!(floor0[i] < S.best.length)) continue;
            arc_straight(P, c0[i], s, r, S);
            arc_crossing(P, c0[i], s, r, S);
        }
    // C C: |v| <= r a1 + 2 r (the first arc, then the second's chord) and the second arc is
    // at least pi r, so the path is at least |v| + (pi - 2) r; C C C likewise (two arcs of at
    // least pi r each, two chords of 2 r) at least |v| + (2 pi - 4) r
    if (S.best.length > std::fmax(kPi * r, (P.view.d + (kPi - 2.0) * r) * (1.0 - 1e-12)))
        for (int i = 0; i < n0; ++i)
            for (double s : {1.0, -1.0})
                if (floor0[i] < S.best.length) arc_arc_free(P, c0[i], s, r, S);
    if (S.best.length > std::fmax(kTwoPi * r, (P.view.d + (kTwoPi - 4.0) * r) * (1.0 - 1e-12)))
        for (int i = 0; i < n0; ++i)
            for (double s : {1.0, -1.0})
                if (floor0[i] < S.best.length) ccc_free(P, c0[i], s, r, S);
}

// ---- the families with both headings at boundaries ----

inline void corner_corner(const Reduced& P, double a, double b, double r, Search& S) {
    const Point na = left_normal(a), nb = left_normal(b);
    for (double s0 : {1.0, -1.0}) {
        const Point f{s0 * r * na.x, s0 * r * na.y};
        // one arc from a to b ending inside the disk
        const Point v{f.x - s0 * r * nb.x, f.y - s0 * r * nb.y};
        const double ix = v.x - P.cx, iy = v.y - P.cy;
        if (ix * ix + iy * iy <= P.R * P.R)
            S.add_path(v.x, v.y, a, b, r * mod2pi(s0 * (b - a)), Family::arc_inside);
        for (double s1 : {1.0, -1.0}) {
            // c': where the end circle's centre is when v = c; it moves on a circle of R
            const Point cp{P.cx + s1 * r * nb.x, P.cy + s1 * r * nb.y};
            const double wx = cp.x - f.x, wy = cp.y - f.y, W = std::sqrt(wx * wx + wy * wy);
            if (W == 0.0) continue;
            const double phi = std::atan2(wy, wx);
            // C S C: the straight along +-u(beta) tangent to both circles: n(beta) . w = kappa
            // (priced as that C S C itself, arcs a -> psi -> b on the two circles and the
            // straight between their tangent points, a path that is flown and, at the
            // family's optimum, the optimum; same side, where the circles are within 4 r, by
            // the kernel, since the same points are C C C's)
            if (s0 == s1) {
                // beta = phi or phi + pi: the end circle's centre e = c' + R u(beta), and
                // e - f = (W + t R) u(phi), along which the straight runs
                for (double t : {1.0, -1.0}) {
                    const double ux = t * wx / W, uy = t * wy / W;
                    const double vx = P.cx + P.R * ux, vy = P.cy + P.R * uy, sep = W + t * P.R;
                    if (std::fabs(sep) > 4.0 * r) {
                        const double psi = sep > 0.0 ? phi : phi + kPi;
                        S.add_path(vx, vy, a, b,
                                   std::fabs(sep) +
                                       r * (mod2pi(s0 * (psi - a)) + mod2pi(s0 * (b - psi))),
                                   Family::csc);
                    } else {
                        S.add(vx, vy, true, a, true, b, Family::csc);
                    }
                }
            } else {
                for (double kappa : {2.0 * r, -2.0 * r}) {
                    if (W < std::fabs(kappa)) continue;
                    // the straight's heading psi is beta (sigma = 1) or beta + pi; of the two
                    // solutions, those whose straight runs forward from f's circle to e's
                    const double sigma = kappa / ((s1 - s0) * r);
                    const double del = std::asin(kappa / W);
                    for (double beta : {phi - del, phi - kPi + del}) {
                        const Point u = unit(beta);
                        const double ex = cp.x + P.R * u.x - f.x, ey = cp.y + P.R * u.y - f.y;
                        const double straight = sigma * (u.x * ex + u.y * ey);
                        if (straight < -1e-9 * (W + P.R)) continue;
                        const double psi = sigma > 0.0 ? beta : beta + kPi;
                        S.add_path(P.cx + P.R * u.x, P.cy + P.R * u.y, a, b,
                                   std::fmax(straight, 0.0) +
                                       r * (mod2pi(s0 * (psi - a)) + mod2pi(s1 * (b - psi))),
                                   Family::csc);
                    }
                }
                // C C: the end circle tangent to the start circle, priced as that path (the
                // arcs a -> hj on f and hj -> b on e, hj the heading where they touch)
                Point e[2];
                const int k = circle_meet(f, 2.0 * r, cp, P.R, e);
                for (int i = 0; i < k; ++i) {
                    const double hj = std::atan2(e[i].y - f.y, e[i].x - f.x) + s0 * kHalfPi;
                    S.add_path(P.cx + e[i].x - cp.x, P.cy + e[i].y - cp.y, a, b,
                               r * (mod2pi(s0 * (hj - a)) + mod2pi(s1 * (b - hj))),
                               Family::arc_arc);
                }
            }
        }
    }
}

inline void corners_both(const Reduced& P, double r, Search& S) {
    double c0[2], c1[2];
    const int n0 = corners_of(P.i0, c0), n1 = corners_of(P.i1, c1);
    for (int i = 0; i < n0; ++i)
        for (int j = 0; j < n1; ++j)
            if (P.view.floor({c0[i], 0.0}, {c1[j], 0.0}, r) < S.best.length)
                corner_corner(P, c0[i], c1[j], r, S);
}

// ---- both headings free ----

inline void free_free(const Reduced& P, double r, Search& S) {
    const double d = std::sqrt(P.cx * P.cx + P.cy * P.cy);
    if (d > 1e-12 * (P.R + r)) {
        for (double t : {-1.0, 1.0})
            S.add(P.cx + t * P.R * P.cx / d, P.cy + t * P.R * P.cy / d, false, 0.0, false, 0.0,
                  Family::line);
        return;
    }
    // concentric: l is any line through O; the both-free paths along it are the straight and
    // k equal arcs of chord R, whose end headings fix the line's direction: try the
    // directions that put a heading at an end or the centre of its interval
    for (int k = 1; k <= 3; ++k) {
        const double al = std::asin(std::fmin(P.R / (2.0 * k * r), 1.0));
        const double arc = kTwoPi - 2.0 * al;
        for (double s : {1.0, -1.0}) {
            const double back = kPi + s * al;  // h0 = theta + back
            const double turned = k % 2 ? s * arc : 0.0;
            for (double w : {-1.0, 0.0, 1.0}) {
                const double t0 = P.i0.centre + w * std::fmin(P.i0.half, kPi) - back;
                const double t1 = P.i1.centre + w * std::fmin(P.i1.half, kPi) - back - turned;
                for (double theta : {t0, t1}) {
                    const Point u = unit(theta);
                    S.add(P.R * u.x, P.R * u.y, false, 0.0, false, 0.0, Family::centred);
                }
            }
        }
    }
    for (double theta : {P.i0.centre, P.i1.centre}) {
        const Point u = unit(theta);
        S.add(P.R * u.x, P.R * u.y, false, 0.0, false, 0.0, Family::centred);
    }
}

}  // namespace detail

// The GDIP between disks p and q for turning radius r: its length and the states of a path
// attaining it (start within p.rho of p's centre, end within q.rho of q's).
inline GdipPath gdip_shortest(const DiskEnd& p, const DiskEnd& q, double r) {
    const double R = p.rho + q.rho;
    if (!(R > 0.0)) {
        const interval::IntervalPath d = interval::interval_shortest(
            {p.x, p.y, p.heading}, {q.x, q.y, q.heading}, r);
        return {d.length, p.x, p.y, d.h0, q.x, q.y, d.h1, Family::point};
    }
    const detail::Reduced P{q.x - p.x, q.y - p.y, R, p.heading, q.heading,
                            detail::view_of(q.x - p.x, q.y - p.y, R)};
    detail::Search S{P, r, GdipPath{}, false};
    const bool free0 = p.heading.half > 0.0, free1 = q.heading.half > 0.0;
    if (P.cx * P.cx + P.cy * P.cy <= R * R)
        S.add(0.0, 0.0, false, 0.0, false, 0.0, Family::empty);
    detail::corners_both(P, r, S);  // the most frequent winners first: they prune the rest
    if (free0 && free1) detail::free_free(P, r, S);
    if (free1) detail::corner_free(P, r, S);
    if (free0) {  // the start free: the free-end families of the reversed problem
        HeadingInterval i0 = q.heading, i1 = p.heading;
        i0.centre += kPi, i1.centre += kPi;
        detail::DiskView back = P.view;  // the disk round -c
        back.phi += kPi;
        const detail::Reduced Q{-P.cx, -P.cy, R, i0, i1, back};
        S.reversed = true;
        detail::corner_free(Q, r, S);
    }
    GdipPath out = S.best;
    if (!(out.length < kInf)) return out;
    // the DIP's closed forms round their headings near tangencies (interval.hpp): the value is
    // at most the kernel's length of the path returned
    out.length = std::fmin(out.length, r * pair_shortest(Pose::of(0.0, 0.0, out.h0),
                                                         Pose::of(out.x1, out.y1, out.h1), r,
                                                         WordSet::all()));
    // v = c + w, |w| <= R: the start moves by -w rho0 / R from p, the end by w rho1 / R from q
    const double wx = out.x1 - P.cx, wy = out.y1 - P.cy;
    out.x0 = p.x - wx * p.rho / R, out.y0 = p.y - wy * p.rho / R;
    out.x1 = q.x + wx * q.rho / R, out.y1 = q.y + wy * q.rho / R;
    return out;
}

}  // namespace dubtour::gdip
