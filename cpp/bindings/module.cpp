// sqfilm._core: one module, one bind_<topic>.cpp per topic (libigl-python-bindings layout).
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_geometry(py::module_& m);
void bind_film(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "sqfilm C++ core: half-edge film mesh, constraint surfaces, functionals, minimiser";
  py::register_exception<std::runtime_error>(m, "CoreError", PyExc_RuntimeError);
  bind_geometry(m);
  bind_film(m);
}
