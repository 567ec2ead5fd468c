// oakink._oakink.repo: a knowledge repository: objects with parts and phrases,
// meshes, interactions (their JSON form, docs/ink.md), contact maps, handover pairs, Oak's
// similar objects. Records cross as JSON text that the Python side parses (one schema, the
// one the CLI prints); meshes and contact as numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "bindings.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/oakink_shape.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace oakink::python {
namespace {

struct PyRepo {
  std::shared_ptr<repo::Repository> r;
};

json object_json(const oak::Object& o) {
  json parts = json::array();
  for (const auto& p : o.parts) parts.push_back({{"name", p.name}, {"phrases", p.phrases}, {"vertex_count", p.vertex_count}});
  return {{"id", o.id}, {"name", o.name}, {"category", o.category}, {"scale", o.scale}, {"parts", parts},
          {"num_vertices", o.num_vertices}, {"num_faces", o.num_faces}};
}

py::dict mesh_dict(const geom::Mesh& mesh) {
  py::array_t<double> V({py::ssize_t(mesh.V.rows()), py::ssize_t(3)});
  std::copy_n(mesh.V.data(), mesh.V.size(), V.mutable_data());
  py::array_t<int> F({py::ssize_t(mesh.F.rows()), py::ssize_t(3)});
  std::copy_n(mesh.F.data(), mesh.F.size(), F.mutable_data());
  py::dict d;
  d["V"] = V;
  d["F"] = F;
  d["labels"] = py::array_t<int>(py::ssize_t(mesh.labels.size()), mesh.labels.data());
  return d;
}

}  // namespace

void bind_repo(py::module_ m) {
  m.def("shape_split", [](const std::string& id) { return ink::shape_split(id); }, py::arg("object_id"),
        "OakInk-Shape's split of an object: md5(id) mod 10 < 8 'train', 8 'val', 9 'test' (the toolkit's rule)");
  m.def("_read_oakink_shape_json",
        [](const std::string& path) {
          ink::ImportReport report;
          std::vector<ink::Interaction> xs;
          {
            py::gil_scoped_release release;
            xs = ink::import_oakink_shape(path, &report);
          }
          return py::make_tuple(json(xs).dump(), report.summary());
        },
        py::arg("path"), "The grasps of a released OakInk-Shape folder as interaction JSON, and the reader's summary");
  m.def("released_object_mesh",
        [](const std::string& id, const std::vector<std::string>& roots, const std::string& metadata_dir) {
          return mesh_dict(repo::read_released_object_mesh(id, roots, metadata_dir));
        },
        py::arg("object_id"), py::arg("roots"), py::arg("metadata_dir") = "",
        "A released OakInk object's mesh ({'V' (N, 3) m, 'F', 'labels'}) centred on its bounding box (the frame of "
        "its OakInk-Shape grasps): <root>/<name>/align/*.obj|ply, name from metadata_dir's object_id.json / "
        "virtual_object_id.json, else the object id");

  py::class_<PyRepo>(m, "Repository", "A knowledge repository")
      .def(py::init([](const std::string& dir, const std::string& mode) {
             repo::OpenMode om;
             if (mode == "r") om = repo::OpenMode::ReadOnly;
             else if (mode == "w") om = repo::OpenMode::ReadWrite;
             else if (mode == "c") om = repo::OpenMode::Create;
             else throw InvalidInputError("mode must be 'r' (read-only), 'w' (read-write) or 'c' (create), not '" + mode + "'");
             return PyRepo{std::make_shared<repo::Repository>(repo::Repository::open(dir, om))};
           }),
           py::arg("dir"), py::arg("mode") = "r",
           "Open the repository in `dir`: 'r' read-only, 'w' read-write (an older schema is migrated), 'c' "
           "create when absent (oakink.ConsistencyError if `dir` is something else).")
      .def("_add_interactions_json",
           [](const PyRepo& p, const std::string& text) {
             // One transaction: every record is validated by the store; a refused one rolls
             // back all of them (nothing is written).
             const json list = json::parse(text);
             std::vector<ink::Interaction> xs;
             for (const auto& j : list) xs.push_back(j.get<ink::Interaction>());
             repo::Transaction tx(*p.r);
             std::vector<std::string> ids;
             for (const auto& x : xs) ids.push_back(tx.add_interaction(x));
             tx.commit();
             return ids;
           },
           py::arg("records"))
      .def("_add_object_json",
           [](const PyRepo& p, const Array& V, const IndexArray& F, const std::optional<IndexArray>& labels,
              const std::string& sidecar, const std::string& stem) {
             geom::Mesh mesh = mesh_of(V, F, "the object's mesh (V, F)");
             if (labels) {
               if (labels->ndim() != 1 || labels->shape(0) != mesh.V.rows())
                 throw InvalidInputError("labels must have one value per vertex (" + std::to_string(mesh.V.rows()) + ")");
               mesh.labels.assign(labels->data(), labels->data() + labels->shape(0));
             }
             const oak::Object o = repo::make_user_object(std::move(mesh), json::parse(sidecar), "the object description",
                                                          "the mesh", stem, p.r->vocabulary());
             repo::Transaction tx(*p.r);
             const std::string id = tx.add_object(o);
             tx.commit();
             return id;
           },
           py::arg("V"), py::arg("F"), py::arg("labels"), py::arg("sidecar"), py::arg("stem"))
      .def("add_objects",
           [](const PyRepo& p, const std::string& path, const std::string& sidecar) {
             repo::MeshImport options;
             options.sidecar = sidecar;
             return repo::import_meshes(*p.r, path, options).ids;
           },
           py::arg("path"), py::arg("sidecar") = "",
           "Add a .ply / .obj mesh with its JSON sidecar (default: same stem, .json; docs/oak.md), or every mesh "
           "of a folder, in one transaction (`oakink oak add`): a refused one adds nothing. Returns the ids.")
      .def_property_readonly("root", [](const PyRepo& p) { return p.r->root(); })
      .def("count_objects", [](const PyRepo& p) { return p.r->count_objects(); })
      .def("count_interactions", [](const PyRepo& p) { return p.r->count_interactions(); })
      .def("_objects_json",
           [](const PyRepo& p, const std::string& category, const std::string& phrase, std::size_t limit) {
             repo::ObjectQuery q;
             q.category = category;
             q.phrase = phrase;
             q.limit = limit;
             json a = json::array();
             for (const auto& o : p.r->find_objects(q)) a.push_back(object_json(o));
             return a.dump();
           },
           py::arg("category") = "", py::arg("phrase") = "", py::arg("limit") = 0)
      .def("_object_json", [](const PyRepo& p, const std::string& id) { return object_json(p.r->load_object(id)).dump(); })
      .def("object_mesh",
           [](const PyRepo& p, const std::string& id) { return mesh_dict(p.r->load_object(id).mesh); },
           py::arg("id"), "The object's mesh: {'V': (N, 3) m (canonical frame), 'F': (M, 3), 'labels': (N,) part index or -1}")
      .def("_interactions_json",
           [](const PyRepo& p, const std::string& object_id, const std::string& category, const std::string& intent,
              const std::string& provenance, std::size_t limit) {
             repo::InteractionQuery q;
             q.object_id = object_id;
             q.category = category;
             q.intent = intent;
             q.provenance = provenance;
             q.limit = limit;
             return json(p.r->find_interactions(q)).dump();
           },
           py::arg("object_id") = "", py::arg("category") = "", py::arg("intent") = "", py::arg("provenance") = "",
           py::arg("limit") = 0)
      .def("_interaction_json", [](const PyRepo& p, const std::string& id) { return json(p.r->load_interaction(id)).dump(); })
      .def("contact",
           [](const PyRepo& p, const std::string& id) -> py::object {
             const auto c = p.r->find_contact(id);
             if (!c) return py::none();
             py::dict d;
             d["region"] = py::array_t<int>(py::ssize_t(c->map.region.size()), c->map.region.data());
             d["contactness"] = py::array_t<double>(py::ssize_t(c->map.contactness.size()), c->map.contactness.data());
             d["method"] = c->method;
             return d;
           },
           py::arg("interaction_id"),
           "The stored contact map: {'region': (N,) hand region per object vertex (-1 none), 'contactness': (N,) in "
           "[0, 1], 'method'}, or None")
      .def("handover_pairs",
           [](const PyRepo& p, const std::string& object_id) {
             std::vector<std::pair<std::string, std::string>> out;
             for (const auto& h : p.r->handover_pairs(object_id)) out.emplace_back(h.giver, h.receiver);
             return out;
           },
           py::arg("object_id") = "", "(giver, receiver) interaction ids")
      .def("similar",
           [](const PyRepo& p, const std::string& id, std::size_t k) {
             std::vector<std::tuple<std::string, std::string, double>> out;
             for (const auto& s : p.r->similar(id, k)) out.emplace_back(s.id, s.category, s.similarity);
             return out;
           },
           py::arg("id"), py::arg("k") = 5, "Oak's most similar objects: (id, category, Jaccard similarity of attributes)");
}

}  // namespace oakink::python
