// Categories, objects (Oak's records with parts and phrases, the Oak queries of
// repo::ObjectQuery, affordance neighbours) and contact heat maps per object.
#include <cmath>
#include <map>

#include "oakink/core/errors.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/render/image.hpp"
#include "oakink/serve/api_impl.hpp"

namespace oakink::serve {

namespace {

nlohmann::json object_json(const oak::Object& o, const Index& index) {
  nlohmann::json parts = nlohmann::json::array();
  for (std::size_t i = 0; i < o.parts.size(); ++i)
    parts.push_back({{"index", i}, {"name", o.parts[i].name}, {"phrases", o.parts[i].phrases},
                     {"vertices", o.parts[i].vertex_count}});
  const auto it = index.per_object.find(o.id);
  const std::size_t interactions = it == index.per_object.end() ? 0 : it->second;
  return {{"id", o.id},
          {"name", o.name},
          {"category", o.category},
          {"source", oak::to_string(o.source)},
          {"vertices", o.num_vertices},
          {"faces", o.num_faces},
          {"parts", parts},
          {"interactions", interactions}};
}

oak::Object require_object(repo::Repository& r, const std::string& id) {
  auto o = r.find_object(id);
  if (!o) throw HttpError(404, "no object '" + id + "' in the repository");
  return *o;
}

// The stored contact maps of the object's interactions (of one intent when given) and how
// many interactions had none.
std::vector<ink::ContactMap> object_contacts(repo::Repository& r, const Index& index, const std::string& object_id,
                                             const std::string& intent, std::size_t& without) {
  std::vector<ink::ContactMap> maps;
  without = 0;
  for (const Summary& s : index.items) {
    if (s.object_id != object_id || (!intent.empty() && s.intent != intent)) continue;
    if (auto c = r.find_contact(s.id))
      maps.push_back(std::move(c->map));
    else
      ++without;
  }
  return maps;
}

std::string intent_param(const Request& req) {
  if (!req.has("intent") || req.param("intent").empty()) return {};
  return ink::intent_name(ink::parse_intent(req.param("intent")));
}

}  // namespace

Response route_categories(Api::Impl& impl, const Request&) {
  auto r = impl.reader();
  const auto index = impl.current_index();
  std::map<std::string, std::pair<std::size_t, std::size_t>> counts;  // objects, interactions
  for (const oak::Object& o : r->find_objects()) ++counts[o.category].first;
  for (const Summary& s : index->items) ++counts[s.category].second;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [name, c] : counts) {
    const oak::Category* cat = r->taxonomy().find(name);
    out.push_back({{"name", name},
                   {"top_class", cat ? oak::to_string(cat->top_class) : ""},
                   {"definition", cat ? cat->definition : ""},
                   {"objects", c.first},
                   {"interactions", c.second}});
  }
  return json_response(out);
}

Response route_objects(Api::Impl& impl, const Request& req) {
  auto r = impl.reader();
  const auto index = impl.current_index();
  repo::ObjectQuery q;
  q.category = req.param("category");
  q.top_class = req.param("top_class");
  q.phrase = req.param("phrase");
  q.source = req.param("source");
  std::vector<oak::Object> objects;
  try {
    objects = r->find_objects(q);
  } catch (const ConsistencyError& e) {  // an unknown category, class or phrase
    throw HttpError(400, e.what());
  }
  nlohmann::json out = nlohmann::json::array();
  for (const oak::Object& o : objects) out.push_back(object_json(o, *index));
  return json_response(out);
}

Response route_object(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  auto r = impl.reader();
  const auto index = impl.current_index();
  const oak::Object o = require_object(*r, id);
  nlohmann::json out = object_json(o, *index);
  nlohmann::json similar = nlohmann::json::array();
  for (const oak::SimilarObject& s : r->similar(id, 5))
    similar.push_back({{"id", s.id}, {"category", s.category}, {"similarity", s.similarity}});
  out["similar"] = similar;
  std::map<std::string, int> intents;
  for (const Summary& s : index->items)
    if (s.object_id == id) ++intents[s.intent];
  out["intents"] = intents;
  return json_response(out);
}

Response route_object_heatmap(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  const std::string intent = intent_param(req);
  auto r = impl.reader();
  const auto index = impl.current_index();
  const oak::Object o = require_object(*r, id);
  std::size_t without = 0;
  const std::vector<ink::ContactMap> maps = object_contacts(*r, *index, id, intent, without);
  nlohmann::json out = {{"object_id", id},
                        {"intent", intent.empty() ? nlohmann::json() : nlohmann::json(intent)},
                        {"interactions", maps.size()},
                        {"interactions_without_contact", without},
                        {"touch_contactness", ink::kTouchContactness},
                        {"vertices", o.num_vertices}};
  std::vector<double> freq;
  if (!maps.empty()) freq = ink::contact_frequency(maps, ink::kTouchContactness);
  if (!freq.empty() && int(freq.size()) != o.num_vertices)
    throw HttpError(409, "the stored contact maps of '" + id + "' do not match its mesh");
  nlohmann::json values = nlohmann::json::array();
  for (double f : freq) values.push_back(std::round(f * 1000.0) / 1000.0);
  out["frequency"] = values;  // per object vertex, share of the interactions touching it
  return json_response(out);
}

Response route_object_heatmap_png(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  const std::string intent = intent_param(req);
  const int size = int(int_param(req, "size", 192, 32, 1024));
  const auto index = impl.current_index();
  const std::string key = "heatmap.png|" + id + "|" + intent + "|" + std::to_string(size) + "|" +
                          std::to_string(index->version);
  return impl.cached(key, req, [&] {
    auto r = impl.reader();
    const oak::Object o = [&] {
      require_object(*r, id);
      return r->load_object(id);
    }();
    std::size_t without = 0;
    const std::vector<ink::ContactMap> maps = object_contacts(*r, *index, id, intent, without);
    std::vector<double> freq(std::size_t(o.mesh.num_vertices()), 0.0);
    if (!maps.empty()) freq = ink::contact_frequency(maps, ink::kTouchContactness);
    ink::HeatmapRenderOptions ho;
    ho.size_px = size;
    ho.views = 2;
    Response out;
    out.content_type = "image/png";
    out.body = render::encode_png(ink::render_heatmap(o.mesh, freq, ho));
    return out;
  });
}

}  // namespace oakink::serve
