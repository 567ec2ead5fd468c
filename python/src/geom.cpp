// oakink._oakink.geom: meshes as (V, F) numpy arrays, signed distance and closest points
// (all cores, GIL released), watertight repair, surface sampling, the topology report.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <thread>

#include "bindings.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/geom/watertight.hpp"

namespace py = pybind11;

namespace oakink::python {

geom::MatX3d points_of(const Array& a, const std::string& name) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw InvalidInputError(name + " must have shape (N, 3), not " + std::to_string(a.ndim()) + "-d");
  geom::MatX3d P(a.shape(0), 3);
  std::copy_n(a.data(), a.size(), P.data());
  return P;
}

geom::Mesh mesh_of(const Array& V, const IndexArray& F, const std::string& what) {
  geom::Mesh m;
  m.V = points_of(V, what + " vertices");
  if (F.ndim() != 2 || F.shape(1) != 3) throw InvalidInputError(what + " faces must have shape (M, 3)");
  m.F.resize(F.shape(0), 3);
  std::copy_n(F.data(), F.size(), m.F.data());
  geom::validate(m, what);
  return m;
}

namespace {

py::array_t<double> to_numpy(const geom::MatX3d& P) {
  py::array_t<double> a({py::ssize_t(P.rows()), py::ssize_t(3)});
  std::copy_n(P.data(), P.size(), a.mutable_data());
  return a;
}

py::array_t<int> faces_numpy(const geom::MatX3i& F) {
  py::array_t<int> a({py::ssize_t(F.rows()), py::ssize_t(3)});
  std::copy_n(F.data(), F.size(), a.mutable_data());
  return a;
}

py::tuple mesh_tuple(const geom::Mesh& m) { return py::make_tuple(to_numpy(m.V), faces_numpy(m.F)); }

}  // namespace

namespace {
geom::SignMethod sign_method(const std::string& sign) {
  if (sign == "winding") return geom::SignMethod::WindingNumber;
  if (sign == "pseudonormal") return geom::SignMethod::PseudoNormal;
  throw InvalidInputError("sign must be 'winding' or 'pseudonormal', not '" + sign + "'");
}
}  // namespace

void bind_geom(py::module_ m) {
  py::class_<geom::SdfGrid>(m, "SdfGrid",
                            "A dense signed distance grid with trilinear interpolation (the one Tink and the "
                            "annotation fit use): negative inside, metres; outside the box the clamped value "
                            "plus the distance to the box")
      .def(py::init([](const Array& V, const IndexArray& F, double pitch_m, double padding_m, const std::string& sign) {
             const geom::Mesh mesh = mesh_of(V, F);
             if (!(pitch_m > 0)) throw InvalidInputError("pitch_m must be positive, not " + std::to_string(pitch_m));
             if (!(padding_m >= 0)) throw InvalidInputError("padding_m must be >= 0, not " + std::to_string(padding_m));
             const geom::SignMethod method = sign_method(sign);
             const geom::AABB box = geom::bounding_box(mesh);
             const Eigen::Vector3d ext = (box.max - box.min).array() + 2 * padding_m;
             const double nodes = (ext.array() / pitch_m + 2).prod();
             if (nodes > double(1 << 28))
               throw InvalidInputError("the grid would have " + std::to_string(std::llround(nodes)) +
                                       " nodes (at most 2^28): use a larger pitch_m");
             py::gil_scoped_release release;
             const geom::SignedDistance sd(mesh, method);
             return geom::SdfGrid(sd, box, pitch_m, padding_m);
           }),
           py::arg("V"), py::arg("F"), py::arg("pitch_m") = 0.002, py::arg("padding_m") = 0.015, py::arg("sign") = "winding",
           "Sample the mesh's signed distance on its bounding box grown by padding_m, every pitch_m (all cores).")
      .def("value",
           [](const geom::SdfGrid& g, const Array& points) {
             const geom::MatX3d P = points_of(points, "points");
             py::array_t<double> out(py::ssize_t(P.rows()));
             double* o = out.mutable_data();
             py::gil_scoped_release release;
             for (Eigen::Index i = 0; i < P.rows(); ++i) o[i] = g.value(P.row(i).transpose());
             return out;
           },
           py::arg("points"), "Interpolated signed distance (P,) m of (P, 3) points")
      .def("value_and_gradient",
           [](const geom::SdfGrid& g, const Array& points) {
             const geom::MatX3d P = points_of(points, "points");
             py::array_t<double> out(py::ssize_t(P.rows())), grad({py::ssize_t(P.rows()), py::ssize_t(3)});
             double *o = out.mutable_data(), *gr = grad.mutable_data();
             {
               py::gil_scoped_release release;
               for (Eigen::Index i = 0; i < P.rows(); ++i) {
                 geom::Vec3 d;
                 o[i] = g.value_and_gradient(P.row(i).transpose(), &d);
                 gr[3 * i] = d.x(), gr[3 * i + 1] = d.y(), gr[3 * i + 2] = d.z();
               }
             }
             return py::make_tuple(out, grad);
           },
           py::arg("points"), "(values (P,) m, gradients (P, 3)) of the interpolant")
      .def_property_readonly("origin", [](const geom::SdfGrid& g) {
             const auto& o = g.grid().origin;
             return std::make_tuple(o.x(), o.y(), o.z());
           }, "The first node (m)")
      .def_property_readonly("pitch", [](const geom::SdfGrid& g) { return g.grid().pitch; }, "Node spacing (m)")
      .def_property_readonly("shape", [](const geom::SdfGrid& g) {
             return std::make_tuple(g.grid().nx, g.grid().ny, g.grid().nz);
           }, "(nx, ny, nz)")
      .def_property_readonly("values", [](const geom::SdfGrid& g) {
             const auto& G = g.grid();
             // x fastest in memory: as a C-ordered array that is (nz, ny, nx).
             py::array_t<double> a({py::ssize_t(G.nz), py::ssize_t(G.ny), py::ssize_t(G.nx)});
             std::copy(G.values.begin(), G.values.end(), a.mutable_data());
             return a;
           }, "Node values (nz, ny, nx) m (a copy); node (i, j, k) at origin + pitch * (i, j, k) is values[k, j, i]");

  m.def("read_mesh", [](const std::string& path) {
        const geom::Mesh mesh = geom::read_mesh(path);
        py::dict d;
        d["V"] = to_numpy(mesh.V);
        d["F"] = faces_numpy(mesh.F);
        d["labels"] = mesh.labels.empty() ? py::object(py::none()) : py::object(py::array_t<int>(
            py::ssize_t(mesh.labels.size()), mesh.labels.data()));
        return d;
      }, py::arg("path"),
      "Read an OBJ or PLY (ASCII or binary): {'V': (N, 3) m, 'F': (M, 3) int32, 'labels': (N,) or None}. "
      "Raises oakink.IOError naming the file, line or element.");
  m.def("write_mesh", [](const std::string& path, const Array& V, const IndexArray& F) {
        geom::write_mesh(path, mesh_of(V, F));
      }, py::arg("path"), py::arg("V"), py::arg("F"), "Write an OBJ or binary PLY (by the extension).");
  m.def("signed_distance", [](const Array& V, const IndexArray& F, const Array& points, const std::string& sign) {
        const geom::Mesh mesh = mesh_of(V, F);
        const geom::MatX3d P = points_of(points, "points");
        const geom::SignMethod method = sign_method(sign);
        Eigen::VectorXd d;
        {
          py::gil_scoped_release release;
          const geom::SignedDistance sd(mesh, method);
          d = sd(P);
        }
        py::array_t<double> out(py::ssize_t(d.size()));
        std::copy_n(d.data(), d.size(), out.mutable_data());
        return out;
      }, py::arg("V"), py::arg("F"), py::arg("points"), py::arg("sign") = "winding",
      "Signed distance (m, negative inside) of (P, 3) points; the sign from the winding number (open "
      "scans too) or the pseudo-normal (closed meshes). All cores, GIL released.");
  m.def("closest_points", [](const Array& V, const IndexArray& F, const Array& points) {
        const geom::Mesh mesh = mesh_of(V, F);
        const geom::MatX3d P = points_of(points, "points");
        geom::MatX3d C(P.rows(), 3);
        std::vector<int> face(P.rows());
        std::vector<double> dist(P.rows());
        {
          py::gil_scoped_release release;
          const geom::Bvh bvh(mesh);
          parallel_for(int(P.rows()), 0, [&](int i, int) {
            const geom::ClosestPoint c = bvh.closest_point(P.row(i).transpose());
            C.row(i) = c.point.transpose();
            face[i] = c.face;
            dist[i] = c.distance;
          });
        }
        return py::make_tuple(to_numpy(C), py::array_t<double>(py::ssize_t(dist.size()), dist.data()),
                              py::array_t<int>(py::ssize_t(face.size()), face.data()));
      }, py::arg("V"), py::arg("F"), py::arg("points"),
      "Closest surface points: (points (P, 3) m, distances (P,) m, faces (P,)).");
  m.def("make_watertight", [](const Array& V, const IndexArray& F, double pitch_m) {
        const geom::Mesh mesh = mesh_of(V, F);
        geom::WatertightOptions o;
        o.pitch_m = pitch_m;
        geom::Mesh out;
        {
          py::gil_scoped_release release;
          out = geom::make_watertight(mesh, o);
        }
        return mesh_tuple(out);
      }, py::arg("V"), py::arg("F"), py::arg("pitch_m") = 0.002,
      "A closed, manifold, outward copy of a scan (morphological closing on a grid of pitch_m): (V, F).");
  m.def("sample_surface", [](const Array& V, const IndexArray& F, int count, std::uint64_t seed, bool poisson) {
        const geom::Mesh mesh = mesh_of(V, F);
        const geom::SurfaceSamples s = poisson ? geom::sample_poisson_disk(mesh, count, seed) : geom::sample_uniform(mesh, count, seed);
        return py::make_tuple(to_numpy(s.points), to_numpy(s.normals), py::array_t<int>(py::ssize_t(s.faces.size()), s.faces.data()));
      }, py::arg("V"), py::arg("F"), py::arg("count"), py::arg("seed") = 0, py::arg("poisson") = false,
      "Area-uniform (or Poisson-disk) surface samples: (points (count, 3), face normals (count, 3), faces (count,)).");
  m.def("topology", [](const Array& V, const IndexArray& F) {
        const geom::TopologyReport r = geom::check_topology(mesh_of(V, F));
        py::dict d;
        d["vertices"] = r.vertices;
        d["faces"] = r.faces;
        d["boundary_edges"] = r.boundary_edges;
        d["boundary_loops"] = r.boundary_loops;
        d["nonmanifold_edges"] = r.nonmanifold_edges;
        d["components"] = r.components;
        d["watertight"] = r.watertight;
        d["manifold"] = r.manifold;
        d["oriented"] = r.oriented;
        d["outward"] = r.outward;
        d["summary"] = r.summary();
        return d;
      }, py::arg("V"), py::arg("F"), "The topology report (watertight, manifold, oriented, outward, counts, summary).");
  m.def("volume", [](const Array& V, const IndexArray& F) { return geom::signed_volume(mesh_of(V, F)); },
        py::arg("V"), py::arg("F"), "Signed volume (m^3; positive for a closed outward mesh).");
}

}  // namespace oakink::python
