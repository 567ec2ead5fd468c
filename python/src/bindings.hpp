#pragma once
// One function per submodule of `oakink._oakink`, and the array conversions they share.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "oakink/geom/mesh.hpp"

namespace oakink::python {

// float64 / int32 numpy arrays in C order (other dtypes and layouts are converted).
using Array = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;
using IndexArray = pybind11::array_t<int, pybind11::array::c_style | pybind11::array::forcecast>;

// (N, 3) points; InvalidInputError naming `name` for another shape.
geom::MatX3d points_of(const Array& a, const std::string& name);
// A mesh from V (N, 3) and F (M, 3), validated (errors name `what`).
geom::Mesh mesh_of(const Array& V, const IndexArray& F, const std::string& what = "the mesh (V, F)");

void bind_hand(pybind11::module_ m);
void bind_geom(pybind11::module_ m);
void bind_metrics(pybind11::module_ m);
void bind_repo(pybind11::module_ m);

}  // namespace oakink::python
