#pragma once
// One function per submodule of `oakink._oakink`.
#include <pybind11/pybind11.h>

namespace oakink::python {

void bind_hand(pybind11::module_ m);
void bind_geom(pybind11::module_ m);
void bind_metrics(pybind11::module_ m);
void bind_repo(pybind11::module_ m);

}  // namespace oakink::python
