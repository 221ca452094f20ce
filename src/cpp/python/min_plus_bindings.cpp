// The min-plus matrix product for NumPy (the Held-Karp recursion over cells of
// dubtour.bound_cells_hk): out[i, j] = min over k of x[i, k] + y[k, j], the GIL released.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <limits>

#include "arrays.hpp"

namespace nb = nanobind;
using namespace dubtour::bindings;
using namespace nb::literals;

namespace {

// x (m, k), y (k, n), out (m, n). A row of x's that is inf (a state not reached) adds nothing.
void min_plus(const Matrix& x, const Matrix& y, OutMatrix& out) {
    const std::size_t m = x.shape(0), k = x.shape(1), n = y.shape(1);
    need(y.shape(0) == k, "y: expected as many rows as x has columns");
    need(out.shape(0) == m && out.shape(1) == n, "out: expected (x rows, y columns)");
    const double* xp = x.data();
    const double* yp = y.data();
    double* op = out.data();
    constexpr double inf = std::numeric_limits<double>::infinity();
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < m; ++i) {
        double* o = op + i * n;
        for (std::size_t j = 0; j < n; ++j) o[j] = inf;
        for (std::size_t l = 0; l < k; ++l) {
            const double a = xp[i * k + l];
            if (!(a < inf)) continue;
            const double* row = yp + l * n;
            for (std::size_t j = 0; j < n; ++j) {
                const double v = a + row[j];
                o[j] = v < o[j] ? v : o[j];
            }
        }
    }
}

}  // namespace

void bind_min_plus(nb::module_& m) {
    m.def("min_plus", &min_plus, "x"_a, "y"_a, "out"_a.noconvert(),
          "out[i, j] = min over k of x[i, k] + y[k, j] (x (m, k), y (k, n), out (m, n)).");
}
