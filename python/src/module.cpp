// The extension module `oakink._oakink`: the typed errors as Python exceptions and the
// submodules (hand.cpp, ...). The Python package (python/oakink/) re-exports them.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/version.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_oakink, m) {
  m.doc() = "oakink: hand-object interaction knowledge (C++ engine), compiled part";
  m.attr("__version__") = oakink::kVersion;
  // The C++ errors as Python exceptions with the same messages, all oakink.Error:
  // oakink.IOError is also an OSError, InvalidInputError also a ValueError.
  // pybind11 tries the translators last registered first: the base class goes first.
  const auto& error = py::register_exception<oakink::Error>(m, "Error", PyExc_Exception);
  py::register_exception<oakink::IOError>(m, "IOError", py::make_tuple(error, py::handle(PyExc_OSError)));
  py::register_exception<oakink::InvalidInputError>(m, "InvalidInputError",
                                                    py::make_tuple(error, py::handle(PyExc_ValueError)));
  py::register_exception<oakink::SecurityError>(m, "SecurityError", error);
  py::register_exception<oakink::ConsistencyError>(m, "ConsistencyError", error);
  oakink::python::bind_hand(m.def_submodule("hand", "MANO-layout hand models and the hand layer"));
  oakink::python::bind_geom(m.def_submodule("geom", "Meshes, signed distance, closest points, watertight repair"));
  oakink::python::bind_metrics(m.def_submodule("metrics", "Grasp metrics of many hands on one object"));
  oakink::python::bind_repo(m.def_submodule("repo", "Knowledge repositories"));
}
