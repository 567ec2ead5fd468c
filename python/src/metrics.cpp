// oakink._oakink.metrics: the grasp metrics of many hands on one object (penetration depth,
// intersection volume, simulation displacement, contact), all cores, GIL released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>

#include "bindings.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/metrics/evaluator.hpp"

namespace py = pybind11;

namespace oakink::python {
namespace {

struct PyEvaluator {
  std::shared_ptr<metrics::GraspEvaluator> ev;
};

PyEvaluator make(const Array& V, const IndexArray& F, bool simulate, const std::vector<double>& gravity,
                 double contact_mm) {
  if (gravity.size() != 3) throw InvalidInputError("gravity must have 3 values (m/s^2)");
  metrics::MetricsOptions o;
  o.simulate = simulate;
  o.simulation.gravity = Eigen::Vector3d(gravity[0], gravity[1], gravity[2]);
  o.contact_threshold_m = contact_mm / 1000;
  const geom::Mesh object = mesh_of(V, F, "object");
  py::gil_scoped_release release;
  return {std::make_shared<metrics::GraspEvaluator>(object, o)};
}

py::dict evaluate(const PyEvaluator& e, const Array& hand_verts, const IndexArray& hand_faces, int threads) {
  if (!(hand_verts.ndim() == 3 && hand_verts.shape(2) == 3) && !(hand_verts.ndim() == 2 && hand_verts.shape(1) == 3))
    throw InvalidInputError("hand_verts must have shape (B, V, 3) or (V, 3)");
  const py::ssize_t B = hand_verts.ndim() == 3 ? hand_verts.shape(0) : 1;
  const py::ssize_t V = hand_verts.ndim() == 3 ? hand_verts.shape(1) : hand_verts.shape(0);
  if (hand_faces.ndim() != 2 || hand_faces.shape(1) != 3) throw InvalidInputError("hand_faces must have shape (M, 3)");
  std::vector<geom::Mesh> hands(B);
  for (py::ssize_t b = 0; b < B; ++b) {
    hands[b].V.resize(V, 3);
    std::copy_n(hand_verts.data() + b * V * 3, V * 3, hands[b].V.data());
    hands[b].F.resize(hand_faces.shape(0), 3);
    std::copy_n(hand_faces.data(), hand_faces.size(), hands[b].F.data());
    geom::validate(hands[b], "hand " + std::to_string(b));
  }
  std::vector<metrics::GraspMetrics> m;
  {
    py::gil_scoped_release release;
    m = e.ev->evaluate(hands, threads);
  }
  auto column = [&](auto get) {
    py::array_t<double> a(B);
    for (py::ssize_t b = 0; b < B; ++b) a.mutable_at(b) = get(m[b]);
    return a;
  };
  py::array_t<bool> contact(B);
  for (py::ssize_t b = 0; b < B; ++b) contact.mutable_at(b) = m[b].in_contact;
  py::dict d;
  d["penetration_depth_cm"] = column([](const auto& g) { return g.penetration_depth_cm; });
  d["intersection_volume_cm3"] = column([](const auto& g) { return g.intersection_volume_cm3; });
  d["sim_displacement_cm"] = column([](const auto& g) { return g.sim_displacement_cm; });
  d["sim_rotation_deg"] = column([](const auto& g) { return g.sim_rotation_deg; });
  d["min_distance_cm"] = column([](const auto& g) { return g.min_distance_cm; });
  d["in_contact"] = contact;
  return d;
}

}  // namespace

void bind_metrics(py::module_ m) {
  py::class_<PyEvaluator>(m, "GraspEvaluator",
                          "The grasp metrics of one object, prepared once (watertight copy, voxels, convex parts)")
      .def(py::init(&make), py::arg("V"), py::arg("F"), py::arg("simulate") = true,
           py::arg("gravity") = std::vector<double>{0, 0, -9.8}, py::arg("contact_mm") = 5.0,
           "Object mesh (V (N, 3) m, F (M, 3)) in its frame; gravity in m/s^2 (z-up objects: 0, 0, -9.8; the "
           "reference scripts' +y: 0, 9.8, 0); a hand vertex within contact_mm (or inside) is contact.")
      .def("__call__", &evaluate, py::arg("hand_verts"), py::arg("hand_faces"), py::arg("threads") = 0,
           "Metrics of B posed hands (hand_verts (B, V, 3) m in the object's frame, hand_faces (M, 3)): a dict of "
           "(B,) arrays penetration_depth_cm, intersection_volume_cm3, sim_displacement_cm (NaN without the "
           "simulation), sim_rotation_deg, min_distance_cm, in_contact. All cores, GIL released.")
      .def_property_readonly("report", [](const PyEvaluator& e) { return e.ev->report().summary(); },
                             "What the preprocessing of the object did");
}

}  // namespace oakink::python
