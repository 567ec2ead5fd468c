// Binary answers and pictures: object and hand meshes, contact per object vertex, Tink's
// mapped contact and interpolation path, thumbnails and the survey's four views.
#include <filesystem>
#include <functional>

#include "oakink/learn/interpolation.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/views.hpp"
#include "oakink/serve/api_impl.hpp"
#include "oakink/tink/transfer.hpp"

namespace oakink::serve {

namespace fs = std::filesystem;

namespace {

Response mesh_answer(const geom::Mesh& mesh, bool labels) {
  std::vector<float> xyz(std::size_t(mesh.num_vertices()) * 3);
  for (int i = 0; i < mesh.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * std::size_t(i) + std::size_t(k)] = float(mesh.V(i, k));
  std::vector<int> faces(std::size_t(mesh.num_faces()) * 3);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) faces[3 * std::size_t(f) + std::size_t(k)] = mesh.F(f, k);
  const bool with_labels = labels && int(mesh.labels.size()) == mesh.num_vertices();
  Response r;
  r.content_type = "application/octet-stream";
  r.body = encode_mesh(xyz.data(), std::size_t(mesh.num_vertices()), faces.data(), std::size_t(mesh.num_faces()),
                       with_labels ? mesh.labels.data() : nullptr);
  return r;
}

oak::Object load_object(repo::Repository& r, const std::string& id) {
  if (!r.contains(id)) throw HttpError(404, "no object '" + id + "' in the repository");
  return r.load_object(id);
}

nlohmann::json points_json(const tink::ContactPoints& c) {
  std::vector<double> flat;
  flat.reserve(std::size_t(c.size()) * 3);
  for (int i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) flat.push_back(std::round(c.points(i, k) * 1e6) / 1e6);
  return {{"count", c.size()}, {"points_m", flat}, {"region", c.region}, {"contactness", c.contactness}};
}

// What a transfer's path needs: the source contact on the source object, the path shapes
// (cache/path-<key>/) and the mapping options it ran with.
struct TransferPath {
  std::string source_object, target_object;
  learn::ShapePath path;
  tink::MappingOptions mapping;
};

TransferPath transfer_path(Api::Impl& impl, const std::string& id) {
  auto r = impl.reader();
  const ink::Interaction x = r->load_interaction(id);
  if (x.provenance.kind != ink::ProvenanceKind::Transferred)
    throw HttpError(404, "interaction '" + id + "' is not a transfer: it has no interpolation path");
  const nlohmann::json& st = x.provenance.settings;
  if (!st.contains("path_key") || !st["path_key"].is_string())
    throw HttpError(404, "transfer '" + id + "' does not record its path (no path_key in its settings)");
  TransferPath tp;
  tp.target_object = x.object_id;
  if (st.contains("source_object") && st["source_object"].is_string())
    tp.source_object = st["source_object"].get<std::string>();
  else if (const auto src = r->find_interaction(x.provenance.source_interaction))
    tp.source_object = src->object_id;
  if (tp.source_object.empty() || !r->contains(tp.source_object))
    throw HttpError(404, "the source object of transfer '" + id + "' is not in the repository");
  auto cached = learn::read_cached_path((fs::path(r->root()) / "cache").string(), st["path_key"].get<std::string>());
  if (!cached)
    throw HttpError(404, "the path shapes of transfer '" + id + "' are no longer in the cache (" +
                             (fs::path(r->root()) / "cache" / ("path-" + st["path_key"].get<std::string>())).string() +
                             "); `oakink tink run` decodes them again");
  tp.path = std::move(*cached);
  if (st.contains("options") && st["options"].contains("mapping")) {
    const nlohmann::json& m = st["options"]["mapping"];
    if (m.contains("method")) tp.mapping.method = tink::parse_mapping_method(m["method"].get<std::string>());
    tp.mapping.icp_iterations = m.value("icp_iterations", tp.mapping.icp_iterations);
    tp.mapping.surface_samples = m.value("surface_samples", tp.mapping.surface_samples);
    tp.mapping.seed = m.value("seed", tp.mapping.seed);
  }
  return tp;
}

int step_param(const Request& req, const TransferPath& tp) {
  return int(int_param(req, "step", 0, 0, (long long)tp.path.meshes.size() + 1));
}

}  // namespace

Response route_object_mesh(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  return impl.cached("object.mesh|" + id, req, [&] {
    auto r = impl.reader();
    return mesh_answer(load_object(*r, id).mesh, true);
  });
}

Response route_hand_mesh(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  return impl.cached("hand.mesh|" + id, req, [&] {
    auto r = impl.reader();
    const ink::Interaction x = r->load_interaction(id);
    return mesh_answer(ink::hand_mesh(impl.hand_layers().get(x.hand.side), x.hand), false);
  });
}

Response route_contact(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  auto r = impl.reader();
  const auto c = r->find_contact(id);
  if (!c) throw HttpError(404, "interaction '" + id + "' has no stored contact (`oakink ink metrics` computes it)");
  std::vector<double> contactness;
  contactness.reserve(c->map.contactness.size());
  for (double v : c->map.contactness) contactness.push_back(std::round(v * 1000.0) / 1000.0);
  return json_response({{"interaction_id", id},
                        {"method", c->method},
                        {"vertices", c->map.size()},
                        {"in_contact", c->map.num_in_contact()},
                        {"region", c->map.region},
                        {"contactness", contactness}});
}

Response route_mapped_contact(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  auto r = impl.reader();
  const auto m = r->find_mapped_contact(id);
  if (!m) throw HttpError(404, "interaction '" + id + "' has no mapped contact (only Tink's transfers do)");
  tink::ContactPoints c{m->points, m->region, m->contactness, {}};
  nlohmann::json out = points_json(c);
  out["interaction_id"] = id;
  out["method"] = m->method;
  return json_response(out);
}

Response route_path(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  const TransferPath tp = transfer_path(impl, id);
  nlohmann::json steps = nlohmann::json::array();
  steps.push_back({{"step", 0}, {"weight", 0.0}, {"shape", "source"}, {"object_id", tp.source_object}});
  for (std::size_t i = 0; i < tp.path.meshes.size(); ++i)
    steps.push_back({{"step", i + 1},
                     {"weight", i < tp.path.weights.size() ? tp.path.weights[i] : double(i + 1) / double(tp.path.meshes.size() + 1)},
                     {"shape", "path"},
                     {"vertices", tp.path.meshes[i].num_vertices()}});
  steps.push_back({{"step", tp.path.meshes.size() + 1}, {"weight", 1.0}, {"shape", "target"}, {"object_id", tp.target_object}});
  return json_response({{"interaction_id", id},
                        {"key", tp.path.key},
                        {"mapping", tink::mapping_method_name(tp.mapping.method)},
                        {"steps", steps}});
}

Response route_path_mesh(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  const std::string step = req.param("step", "0");
  return impl.cached("path.mesh|" + id + "|" + step, req, [&] {
    const TransferPath tp = transfer_path(impl, id);
    const int k = step_param(req, tp);
    auto r = impl.reader();
    if (k == 0) return mesh_answer(load_object(*r, tp.source_object).mesh, true);
    if (k == int(tp.path.meshes.size()) + 1) return mesh_answer(load_object(*r, tp.target_object).mesh, true);
    return mesh_answer(tp.path.meshes[std::size_t(k - 1)], false);
  });
}

Response route_path_contact(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  const Summary& s = impl.summary(*impl.current_index(), id);
  const std::string step = req.param("step", "0");
  return impl.cached("path.contact|" + id + "|" + step, req, [&] {
    const TransferPath tp = transfer_path(impl, id);
    const int k = step_param(req, tp);
    const int last = int(tp.path.meshes.size()) + 1;
    auto r = impl.reader();
    nlohmann::json out;
    if (k == last) {  // the contact the refinement pulled towards, as stored
      const auto m = r->find_mapped_contact(id);
      if (!m) throw HttpError(404, "transfer '" + id + "' has no stored mapped contact");
      out = points_json({m->points, m->region, m->contactness, {}});
    } else {
      const oak::Object source = load_object(*r, tp.source_object);
      const auto c = r->find_contact(s.source_interaction);
      if (!c) throw HttpError(404, "the source grasp '" + s.source_interaction + "' has no stored contact");
      const tink::ContactPoints src = tink::contact_points(source.mesh, c->map);
      if (k == 0) {
        out = points_json(src);
      } else {
        // Carried along source -> path[0] -> ... -> path[k-1], as the transfer carried it.
        const std::vector<geom::Mesh> before(tp.path.meshes.begin(), tp.path.meshes.begin() + (k - 1));
        const tink::ContactMapper mapper(source.mesh, before, tp.path.meshes[std::size_t(k - 1)], tp.mapping);
        out = points_json(mapper.map(src));
      }
    }
    out["interaction_id"] = id;
    out["step"] = k;
    return json_response(out);
  });
}

namespace {

// A picture of an interaction's grasp (object and posed hand), cached per id and size.
Response grasp_picture(Api::Impl& impl, const Request& req, const std::string& kind, int default_size, int min_size,
                       const std::function<render::Image(const geom::Mesh& object, const geom::Mesh& hand, int size)>& draw) {
  const std::string id = Api::Impl::id_param(req);
  const int size = int(int_param(req, "size", default_size, min_size, 1024));
  impl.summary(*impl.current_index(), id);
  return impl.cached(kind + "|" + id + "|" + std::to_string(size), req, [&] {
    auto r = impl.reader();
    const ink::Interaction x = r->load_interaction(id);
    const oak::Object o = load_object(*r, x.object_id);
    const geom::Mesh hand = ink::hand_mesh(impl.hand_layers().get(x.hand.side), x.hand);
    Response out;
    out.content_type = "image/png";
    out.body = render::encode_png(draw(o.mesh, hand, size));
    return out;
  });
}

}  // namespace

Response route_thumbnail(Api::Impl& impl, const Request& req) {
  return grasp_picture(impl, req, "thumb", 160, 32, [](const geom::Mesh& object, const geom::Mesh& hand, int size) {
    return render::hand_object_view(object, &hand, size);
  });
}

Response route_views(Api::Impl& impl, const Request& req) {
  // The survey's four views (supplementary D): around the object, a quarter turn apart.
  return grasp_picture(impl, req, "views", 256, 64, [](const geom::Mesh& object, const geom::Mesh& hand, int size) {
    std::vector<render::Image> views;
    for (double az : {30.0, 120.0, 210.0, 300.0}) views.push_back(render::hand_object_view(object, &hand, size, "", az));
    return render::tile(views, 2, render::Color(1, 1, 1), 2);
  });
}

}  // namespace oakink::serve
