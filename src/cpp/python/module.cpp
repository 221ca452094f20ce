// dubtour._core: the compiled core as a Python module. Each part of the core binds itself in its
// own file; this one only assembles them.
#include <nanobind/nanobind.h>

namespace nb = nanobind;

void bind_kernel(nb::module_& m);
void bind_tour(nb::module_& m);
void bind_chain(nb::module_& m);
void bind_interval(nb::module_& m);
void bind_held_karp(nb::module_& m);
void bind_gdip(nb::module_& m);
void bind_min_plus(nb::module_& m);
void bind_cell_recursion(nb::module_& m);

NB_MODULE(_core, m) {
    m.doc() = "dubtour's compiled core: the six-word Dubins kernel and the touring solvers.";
    bind_kernel(m);
    bind_tour(m);
    bind_chain(m);
    bind_interval(m);
    bind_held_karp(m);
    bind_gdip(m);
    bind_min_plus(m);
    bind_cell_recursion(m);
}
