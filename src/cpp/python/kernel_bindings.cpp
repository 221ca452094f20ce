// Array drivers of the kernel for NumPy: one loop over the pairs, writing straight into the
// caller's arrays. States are (n, 3) or (1, 3) and radii (n,) or (1,): an array of one row is
// used for every pair (broadcasting without a copy). The GIL is released while they run, and
// the long ones split their pairs between threads.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "dubtour/kernel.hpp"
#include "dubtour/parallel.hpp"
#include "dubtour/simd/batch.hpp"
#include "dubtour/simd/bounds.hpp"

namespace nb = nanobind;
using namespace dubtour;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {


constexpr std::size_t kMinPairsPerThread = 16384;

// An (n, 3) array of states, checked as such.
const CArray& states(const CArray& a, const char* name) {
    need(a.ndim() == 2 && a.shape(1) == 3, std::string(name) + ": expected an (n, 3) array");
    return a;
}

// Rows of states that broadcast over n pairs: row i, or row 0 for a batch of one.
struct StateRows : BroadcastRows {
    StateRows(const CArray& a, std::size_t n, const char* name)
        : BroadcastRows(states(a, name), n, 3, name) {}
    Pose pose(std::size_t i) const {
        const double* q = (*this)[i];
        return Pose::of(q[0], q[1], q[2]);
    }
};

struct Radii {
    const double* data;
    std::size_t step;
    Radii(const CArray& a, std::size_t n) : data(a.data()) {
        if (a.ndim() != 1) throw std::invalid_argument("radius: expected a 1-d array");
        step = a.shape(0) == 1 ? 0 : 1;
        if (step && a.shape(0) != n) throw std::invalid_argument("radius: expected 1 or n values");
    }
    double operator[](std::size_t i) const { return data[step * i]; }
};

void check_rows(const Array& out, std::size_t n, std::size_t width, const char* name) {
    if (out.size() != n * width) throw std::invalid_argument(std::string(name) + ": wrong size");
}

void tables(const CArray& q0, const CArray& q1, const CArray& r, const CFlags1& allowed, Array out,
            Array margins) {
    const std::size_t n = out.shape(0);
    check_rows(out, n, 3 * kWords, "out");
    check_rows(margins, n, kWords, "margins");
    const StateRows a(q0, n, "q0"), b(q1, n, "q1");
    const Radii rr(r, n);
    const WordSet flags = word_set(allowed);
    double* o = out.data();
    double* m = margins.data();
    nb::gil_scoped_release release;
    parallel_for(n, 0, kMinPairsPerThread, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
            const WordTable t = pair_words(a.pose(i), b.pose(i), rr[i], flags);
            for (int w = 0; w < kWords; ++w) {
                double* s = o + (i * kWords + w) * 3;
                s[0] = t.seg[w].t;
                s[1] = t.seg[w].p;
                s[2] = t.seg[w].q;
                m[i * kWords + w] = t.margin[w];
            }
        }
    });
}

simd::Level level_of(const std::string& name) {
    if (name.empty()) return simd::active_level();
    simd::Level level;
    if (!simd::parse_level(name.c_str(), level))
        throw std::invalid_argument("simd: expected avx512, avx2, baseline or scalar, got " + name);
    if (!simd::supported(level))
        throw std::invalid_argument("simd: this CPU does not run " + name);
    return level;
}

// Full blocks of eight pairs go to the block kernel of the chosen SIMD level (the process's,
// or `simd`), the rest of each thread's slice and the lanes a block flags to the scalar kernel.
void shortest(const CArray& q0, const CArray& q1, const CArray& r, const CFlags1& allowed, Array out,
              unsigned workers, const std::string& simd_name) {
    const std::size_t n = out.size();
    const StateRows a(q0, n, "q0"), b(q1, n, "q1");
    const Radii rr(r, n);
    const WordSet flags = word_set(allowed);
    const simd::Level level = level_of(simd_name);
    const simd::Rows rows{a.data, a.step, b.data, b.step, rr.data, rr.step};
    double* o = out.data();
    nb::gil_scoped_release release;
    parallel_for(n, workers, kMinPairsPerThread, [&](std::size_t lo, std::size_t hi) {
        simd::shortest(rows, flags.bits, o, lo, hi, level);
    });
}

// shortest on one thread, and a 1 in redone at every pair a block handed to the scalar kernel.
void shortest_redone(const CArray& q0, const CArray& q1, const CArray& r, const CFlags1& allowed,
                     Array out, nb::ndarray<std::uint8_t, nb::ndim<1>, nb::c_contig, nb::device::cpu> redone,
                     const std::string& simd_name) {
    const std::size_t n = out.size();
    if (redone.shape(0) != n) throw std::invalid_argument("redone: expected n flags");
    const StateRows a(q0, n, "q0"), b(q1, n, "q1");
    const Radii rr(r, n);
    const WordSet flags = word_set(allowed);
    const simd::Level level = level_of(simd_name);
    const simd::Rows rows{a.data, a.step, b.data, b.step, rr.data, rr.step};
    nb::gil_scoped_release release;
    std::fill(redone.data(), redone.data() + n, std::uint8_t{0});
    simd::shortest(rows, flags.bits, out.data(), 0, n, level, redone.data());
}

// The block kernel's sin/cos/atan2/acos of one SIMD level over arrays (fn: "sin", "cos",
// "atan2" (y = x, x = y), "acos"), for the tests of their error bounds.
void simd_math(const std::string& fn, const CArray& x, const CArray& y, Array out,
               const std::string& simd_name) {
    const char* names[] = {"sin", "cos", "atan2", "acos"};
    int f = -1;
    for (int i = 0; i < 4; ++i)
        if (fn == names[i]) f = i;
    if (f < 0) throw std::invalid_argument("fn: expected sin, cos, atan2 or acos");
    const simd::Level level = level_of(simd_name);
    if (level == simd::Level::scalar) throw std::invalid_argument("simd: scalar has no block math");
    if (x.size() != out.size() || (f == 2 && y.size() != x.size()))
        throw std::invalid_argument("simd_math: arrays of unequal length");
    nb::gil_scoped_release release;
    simd::math(level, f, x.data(), f == 2 ? y.data() : nullptr, out.data(), x.size());
}

std::vector<std::string> simd_levels() {
    std::vector<std::string> out;
    for (simd::Level l : simd::supported_levels()) out.emplace_back(simd::level_name(l));
    return out;
}

void margins_many(const CArray& q0, const CArray& q1, const CArray& r, Array out) {
    const std::size_t n = out.shape(0);
    check_rows(out, n, kWords, "out");
    const StateRows a(q0, n, "q0"), b(q1, n, "q1");
    const Radii rr(r, n);
    double* o = out.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const Margins m = pair_margins(a.pose(i), b.pose(i), rr[i]);
        for (int w = 0; w < kWords; ++w) o[i * kWords + w] = m[w];
    }
}

void mod2pi_many(const CArray& x, Array out) {
    if (out.size() != x.size()) throw std::invalid_argument("out: wrong size");
    const double* xi = x.data();
    double* o = out.data();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < x.size(); ++i) o[i] = mod2pi(xi[i]);
}

void advance_many(const CArray& x, const CArray& y, const CArray& h, const CArray& k,
                  const CArray& s, const CArray& r, Array ox, Array oy, Array oh) {
    const std::size_t n = x.size();
    for (const CArray* a : {&y, &h, &k, &s, &r})
        if (a->size() != n) throw std::invalid_argument("advance: arrays of unequal length");
    for (const Array* a : {&ox, &oy, &oh})
        if (a->size() != n) throw std::invalid_argument("advance: outputs of the wrong length");
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const State e = advance({x.data()[i], y.data()[i], h.data()[i]}, k.data()[i], s.data()[i],
                                r.data()[i]);
        ox.data()[i] = e.x;
        oy.data()[i] = e.y;
        oh.data()[i] = e.h;
    }
}

void costate_many(const CArray& q0, const CIndex& word, const CArray& params, const CArray& r,
                  Array out) {
    const std::size_t n = word.shape(0);
    if (q0.size() != 3 * n || params.size() != 3 * n || r.size() != n || out.size() != 3 * n)
        throw std::invalid_argument("costate: arrays of unequal length");
    for (std::size_t i = 0; i < n; ++i)
        if (word(i) < 0 || word(i) >= kWords) throw std::invalid_argument("costate: bad word");
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) {
        const double* q = q0.data() + 3 * i;
        const double* p = params.data() + 3 * i;
        const Costate c = costate({q[0], q[1], q[2]}, static_cast<int>(word(i)),
                                  {p[0], p[1], p[2]}, r.data()[i]);
        double* o = out.data() + 3 * i;
        o[0] = c.lx;
        o[1] = c.ly;
        o[2] = c.lh;
    }
}

// The largest |x| or |y| of a (..., 3) array of states, or -1 if a row is not finite or has
// |heading| > max_heading: the checks of the NumPy API in one pass over a large batch (the
// messages, when one fails, are worked out in Python).
double state_bounds(const CArray& q, double max_heading) {
    const std::size_t n = q.size();
    if (n % 3) return -1.0;
    const double* p = q.data();
    nb::gil_scoped_release release;
    constexpr double kMax = std::numeric_limits<double>::max();
    bool ok = true;
    double far = 0.0;
    for (std::size_t i = 0; i < n; i += 3) {  // comparisons, which NaN fails: no libm call
        const double ax = std::fabs(p[i]), ay = std::fabs(p[i + 1]);
        ok &= (ax <= kMax) & (ay <= kMax) & (std::fabs(p[i + 2]) <= max_heading);
        far = ax > far ? ax : far;
        far = ay > far ? ay : far;
    }
    return ok ? far : -1.0;
}

}  // namespace

void bind_kernel(nb::module_& m) {
    m.attr("TWO_PI") = kTwoPi;
    m.attr("WRAP_SNAP") = kWrapSnap;
    m.attr("EXIST_TOL") = kExistTol;
    m.attr("COINCIDE") = kCoincide;
    m.attr("TANGENT_CLAMP") = kTangentClamp;
    m.def("tables", &tables, "q0"_a, "q1"_a, "r"_a, "allowed"_a, "out"_a, "margins"_a,
          "Every word's normalised (t, p, q) into out (n, 6, 3), existence margins into (n, 6).");
    m.def("shortest", &shortest, "q0"_a, "q1"_a, "r"_a, "allowed"_a, "out"_a, "workers"_a = 1,
          "simd"_a = "",
          "Shortest length over the allowed words of every pair into out (inf if none); simd\n"
          "names the block kernel (avx512, avx2, baseline, or scalar for the reference kernel\n"
          "alone; default: simd_level()).");
    m.def("simd_level", [] { return std::string(simd::level_name(simd::active_level())); },
          "The SIMD level shortest uses by default: DUBTOUR_SIMD if set, else the best the CPU runs.");
    m.def("simd_levels", &simd_levels, "The SIMD levels this CPU runs, lowest first.");
    m.def("simd_math", &simd_math, "fn"_a, "x"_a, "y"_a, "out"_a, "simd"_a = "",
          "The block kernel's sin, cos, atan2(x, y) or acos of x into out, at one SIMD level.");
    m.attr("SIMD_SINCOS_ERR") = simd::kSinCosErr;
    m.attr("SIMD_ATAN2_ERR") = simd::kAtan2Err;
    m.attr("SIMD_ACOS_ERR") = simd::kAcosErr;
    m.def("shortest_redone", &shortest_redone, "q0"_a, "q1"_a, "r"_a, "allowed"_a, "out"_a,
          "redone"_a, "simd"_a = "",
          "shortest on one thread, marking in redone (uint8, n) the pairs of full blocks that\n"
          "the block kernel handed to the scalar kernel (a diagnostic of its flags).");
    m.def("margins_many", &margins_many, "q0"_a, "q1"_a, "r"_a, "out"_a,
          "Each word's existence margin of every pair into out (n, 6).");
    m.def("state_bounds", &state_bounds, "q"_a, "max_heading"_a,
          "Largest |x|, |y| of the states, or -1 if one is not finite or its |heading| is\n"
          "above max_heading (one pass, GIL released).");
    m.def("mod2pi_many", &mod2pi_many, "x"_a, "out"_a, "mod2pi of every element.");
    m.def("advance_many", &advance_many, "x"_a, "y"_a, "h"_a, "k"_a, "s"_a, "r"_a, "ox"_a,
          "oy"_a, "oh"_a, "State after flying arc length s with curvature sign k.");
    m.def("costate_many", &costate_many, "q0"_a, "word"_a, "params"_a, "r"_a, "out"_a,
          "Gradient of each word's length with respect to its end state, into out (n, 3).");
}
