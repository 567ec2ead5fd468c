// The API's routing, connections, index, cache and hand layers (api_impl.hpp), and /api/info.
#include "oakink/serve/api.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "oakink/core/errors.hpp"
#include "oakink/core/md5.hpp"
#include "oakink/render/color.hpp"
#include "oakink/render/views.hpp"
#include "oakink/repo/review.hpp"
#include "oakink/serve/api_impl.hpp"

namespace oakink::serve {

namespace fs = std::filesystem;

// ------------------------------------------------------------------ http.hpp

std::string Request::param(const std::string& key, const std::string& fallback) const {
  const auto it = params.find(key);
  return it == params.end() ? fallback : it->second;
}

Response json_response(const nlohmann::json& value, int status) {
  Response r;
  r.status = status;
  r.body = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

Response error_response(int status, const std::string& message) { return json_response({{"error", message}}, status); }

std::string etag_of(const std::string& body) { return "\"" + md5_hex(body) + "\""; }

long long int_param(const Request& r, const std::string& key, long long fallback, long long min, long long max) {
  if (!r.has(key)) return fallback;
  const std::string v = r.param(key);
  long long x = 0;
  std::size_t used = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size())
    throw HttpError(400, "parameter '" + key + "' is '" + v.substr(0, 64) + "', not an integer");
  if (x < min || x > max)
    throw HttpError(400, "parameter '" + key + "' is " + v + ", outside " + std::to_string(min) + ".." + std::to_string(max));
  return x;
}

double number_param(const Request& r, const std::string& key) {
  const std::string v = r.param(key);
  double x = 0;
  std::size_t used = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size() || !std::isfinite(x))
    throw HttpError(400, "parameter '" + key + "' is '" + v.substr(0, 64) + "', not a finite number");
  return x;
}

// ------------------------------------------------------------------ mesh binary

std::string encode_mesh(const float* xyz, std::size_t vertex_count, const int* faces, std::size_t face_count,
                        const int* labels) {
  std::string out;
  out.reserve(16 + vertex_count * 12 + face_count * 12 + (labels ? vertex_count * 4 : 0));
  auto put_u32 = [&](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out.append("OAKM", 4);
  put_u32(std::uint32_t(vertex_count));
  put_u32(std::uint32_t(face_count));
  put_u32(labels ? 1u : 0u);
  out.append(reinterpret_cast<const char*>(xyz), vertex_count * 12);
  for (std::size_t i = 0; i < 3 * face_count; ++i) put_u32(std::uint32_t(faces[i]));
  if (labels) out.append(reinterpret_cast<const char*>(labels), vertex_count * 4);
  return out;
}

// ------------------------------------------------------------------ the index and the cache

const ink::Metric* Summary::metric(const std::string& name) const {
  for (const ink::Metric& m : metrics)
    if (m.name == name) return &m;
  return nullptr;
}

const Summary* Index::find(const std::string& id) const {
  const auto it = by_id.find(id);
  return it == by_id.end() ? nullptr : &items[it->second];
}

std::shared_ptr<const Response> AnswerCache::get(const std::string& key) {
  std::lock_guard lock(m_);
  const auto it = where_.find(key);
  if (it == where_.end()) return nullptr;
  order_.splice(order_.begin(), order_, it->second);
  return it->second->second;
}

void AnswerCache::put(const std::string& key, std::shared_ptr<const Response> value) {
  std::lock_guard lock(m_);
  if (const auto it = where_.find(key); it != where_.end()) {
    bytes_ -= it->second->second->body.size();
    order_.erase(it->second);
    where_.erase(it);
  }
  if (value->body.size() > budget_) return;
  bytes_ += value->body.size();
  order_.emplace_front(key, std::move(value));
  where_[key] = order_.begin();
  while (bytes_ > budget_ && !order_.empty()) {
    bytes_ -= order_.back().second->body.size();
    where_.erase(order_.back().first);
    order_.pop_back();
  }
}

std::size_t AnswerCache::bytes() const {
  std::lock_guard lock(m_);
  return bytes_;
}

// ------------------------------------------------------------------ Impl

Api::Impl::Lease::~Lease() {
  std::lock_guard lock(impl_.pool_m);
  impl_.pool.push_back(std::move(r_));
}

Api::Impl::Lease Api::Impl::reader() {
  {
    std::lock_guard lock(pool_m);
    if (!pool.empty()) {
      auto r = std::move(pool.back());
      pool.pop_back();
      return Lease(*this, std::move(r));
    }
  }
  auto r = std::make_unique<repo::Repository>(repo::Repository::open(options.repo_dir, repo::OpenMode::ReadOnly));
  r->set_busy_timeout_ms(5000);
  return Lease(*this, std::move(r));
}

void Api::Impl::write(const std::function<void(repo::Repository&)>& fn) {
  if (!writer)
    throw HttpError(403, "the viewer is read-only: start it with --review NAME to vote and rate");
  std::lock_guard lock(writer_m);
  fn(*writer);
}

std::shared_ptr<const Index> Api::Impl::current_index() {
  std::lock_guard lock(index_m);
  const std::int64_t version = watch->data_version();
  if (index && index->version == version) return index;
  const auto t0 = std::chrono::steady_clock::now();
  auto next = std::make_shared<Index>();
  next->version = version;
  Lease r = reader();
  std::unordered_map<std::string, std::string> object_names;
  for (const oak::Object& o : r->find_objects()) object_names[o.id] = o.name;
  repo::InteractionQuery everything;
  everything.with_settings = false;
  for (ink::Interaction& x : r->find_interactions(everything)) {
    Summary s;
    s.id = x.id;
    s.object_id = x.object_id;
    s.object_name = object_names[x.object_id];
    s.category = x.category;
    s.intent = ink::intent_name(x.intent);
    s.provenance = ink::provenance_name(x.provenance.kind);
    s.source_interaction = x.provenance.source_interaction;
    s.review = ink::review_status_name(x.review.status);
    if (x.quality)
      for (const ink::Metric& m : x.quality->values) {
        s.metrics.push_back(m);
        next->metric_units.emplace(m.name, m.unit);
      }
    next->by_id.emplace(s.id, next->items.size());
    ++next->per_object[s.object_id];
    next->items.push_back(std::move(s));
  }
  for (const repo::ReviewVote& v : r->all_review_votes())
    if (const auto it = next->by_id.find(v.interaction_id); it != next->by_id.end())
      ++(v.accept ? next->items[it->second].accepts : next->items[it->second].rejects);
  for (const repo::SurveyRating& v : r->all_survey_ratings())
    if (const auto it = next->by_id.find(v.interaction_id); it != next->by_id.end()) {
      Summary& s = next->items[it->second];
      ++s.ratings;
      s.rating_sum += v.score;
      s.raters.push_back(v.reviewer);
    }
  for (const ink::HandoverPair& p : r->handover_pairs()) {
    const auto g = next->by_id.find(p.giver), c = next->by_id.find(p.receiver);
    if (g != next->by_id.end()) next->items[g->second].partner = p.receiver;
    if (c != next->by_id.end()) next->items[c->second].partner = p.giver;
  }
  next->build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  index = std::move(next);
  return index;
}

const Summary& Api::Impl::summary(const Index& idx, const std::string& id) const {
  const Summary* s = idx.find(id);
  if (!s) throw HttpError(404, "no interaction '" + id + "' in the repository");
  return *s;
}

std::string Api::Impl::id_param(const Request& r, const std::string& key) {
  if (!r.has(key)) throw HttpError(400, "parameter '" + key + "' (an id of the store) is missing");
  const std::string id = r.param(key);
  if (id.empty() || id.size() > 512) throw HttpError(400, "parameter '" + key + "' must hold 1 to 512 bytes");
  for (unsigned char c : id)
    if (c < 0x20 || c == 0x7f) throw HttpError(400, "parameter '" + key + "' holds a control character");
  return id;
}

ink::HandLayers Api::Impl::hand_layers() {
  std::call_once(layers_once, [&] {
    try {
      layers = ink::hand_layers_from_spec(model);
    } catch (const std::exception& e) {
      layers_error = e.what();
    }
  });
  if (!layers)
    throw HttpError(503, "the hand model '" + model + "' cannot be loaded (" + layers_error +
                             "); start the viewer with --model pointing at it");
  return layers->get();
}

Response Api::Impl::cached(const std::string& key, const Request& request, const std::function<Response()>& make) {
  std::shared_ptr<const Response> hit = cache.get(key);
  if (!hit) {
    Response made = make();
    if (made.etag.empty()) made.etag = etag_of(made.body);
    if (made.cache_control.empty()) made.cache_control = "no-cache";  // revalidate with the ETag
    hit = std::make_shared<const Response>(std::move(made));
    if (hit->status == 200) cache.put(key, hit);
  }
  if (!request.if_none_match.empty() && request.if_none_match == hit->etag) {
    Response r;
    r.status = 304;
    r.content_type.clear();
    r.etag = hit->etag;
    r.cache_control = hit->cache_control;
    return r;
  }
  return *hit;
}

// ------------------------------------------------------------------ Api

namespace {

std::string model_from_repository(const repo::Repository& r) {
  if (const auto opts = r.info("build.options")) {
    try {
      const nlohmann::json j = nlohmann::json::parse(*opts);
      if (j.contains("model") && j["model"].is_string() && !j["model"].get<std::string>().empty())
        return j["model"].get<std::string>();
    } catch (const std::exception&) {
    }
  }
  return "open";
}

}  // namespace

Api::Api(ApiOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  if (!impl_->options.reviewer.empty()) {
    // Writable first: it migrates an older store (survey ratings need schema 5).
    impl_->writer = std::make_unique<repo::Repository>(
        repo::Repository::open(impl_->options.repo_dir, repo::OpenMode::ReadWrite));
    impl_->writer->set_busy_timeout_ms(10000);
  }
  impl_->watch = std::make_unique<repo::Repository>(repo::Repository::open(impl_->options.repo_dir, repo::OpenMode::ReadOnly));
  impl_->model = impl_->options.model.empty() ? model_from_repository(*impl_->watch) : impl_->options.model;
}

Api::~Api() = default;

const ApiOptions& Api::options() const { return impl_->options; }

std::string Api::model_spec() const { return impl_->model; }

Response Api::handle(const Request& request) {
  using Handler = Response (*)(Impl&, const Request&);
  static const std::map<std::string, Handler> get_routes = {
      {"/api/info", route_info},
      {"/api/categories", route_categories},
      {"/api/objects", route_objects},
      {"/api/object", route_object},
      {"/api/object/mesh", route_object_mesh},
      {"/api/object/heatmap", route_object_heatmap},
      {"/api/object/heatmap.png", route_object_heatmap_png},
      {"/api/interactions", route_interactions},
      {"/api/interaction", route_interaction},
      {"/api/interaction/hand", route_hand_mesh},
      {"/api/interaction/contact", route_contact},
      {"/api/interaction/mapped-contact", route_mapped_contact},
      {"/api/interaction/path", route_path},
      {"/api/interaction/path/mesh", route_path_mesh},
      {"/api/interaction/path/contact", route_path_contact},
      {"/api/interaction/thumb.png", route_thumbnail},
      {"/api/interaction/views.png", route_views},
      {"/api/handover-pairs", route_handover_pairs},
      {"/api/generation", route_generation},
      {"/api/review", route_review_summary},
      {"/api/review/queue", route_review_queue},
  };
  static const std::map<std::string, Handler> post_routes = {
      {"/api/interaction/review", route_review_post},
  };
  try {
    const bool get = request.method == "GET" || request.method == "HEAD";
    const auto& routes = get ? get_routes : post_routes;
    const auto it = routes.find(request.path);
    if (it == routes.end()) {
      const auto& other = get ? post_routes : get_routes;
      if (other.count(request.path) || (request.method != "GET" && request.method != "HEAD" && request.method != "POST"))
        return error_response(405, request.method + " is not answered at " + request.path);
      return error_response(404, "no such route: " + request.path.substr(0, 200) + " (docs/serve.md lists them)");
    }
    return it->second(*impl_, request);
  } catch (const HttpError& e) {
    return error_response(e.status(), e.what());
  } catch (const InvalidInputError& e) {
    return error_response(400, e.what());
  } catch (const ConsistencyError& e) {
    return error_response(409, e.what());
  } catch (const std::exception& e) {
    return error_response(500, std::string("internal error: ") + e.what());
  }
}

// ------------------------------------------------------------------ /api/info, /api/generation

namespace {

nlohmann::json rgb(const render::Color& c) { return {c[0], c[1], c[2]}; }

// The colours of the server's pictures, so the web app's 3D views use the same (sRGB, 0..1).
nlohmann::json colours() {
  nlohmann::json palette = nlohmann::json::array(), contact = nlohmann::json::array();
  for (int i = 0; i < render::kPaletteSize; ++i) palette.push_back(rgb(render::palette_color(i)));
  for (int i = 0; i <= 10; ++i) contact.push_back(rgb(render::colormap(render::Colormap::Contact, i / 10.0)));
  return {{"parts", palette},
          {"no_part", rgb(render::palette_color(-1))},
          {"skin", rgb(render::kSkin)},
          {"giver_skin", rgb(render::kGiverSkin)},
          {"contact", contact}};
}

}  // namespace

Response route_info(Api::Impl& impl, const Request&) {
  auto r = impl.reader();
  const auto index = impl.current_index();
  std::map<std::string, int> provenances, intents;
  for (const Summary& s : index->items) {
    ++provenances[s.provenance];
    ++intents[s.intent];
  }
  nlohmann::json units = nlohmann::json::object();
  for (const auto& [name, unit] : index->metric_units) units[name] = unit;
  int required = repo::kDefaultRequiredReviewers;
  try {
    required = repo::required_reviewers(*r);
  } catch (const std::exception&) {
  }
  return json_response({
      {"repository", fs::absolute(impl.options.repo_dir).lexically_normal().string()},
      {"schema_version", r->schema_version()},
      {"objects", r->count_objects()},
      {"interactions", index->items.size()},
      {"handover_pairs", r->handover_pairs().size()},
      {"provenances", provenances},
      {"intents", intents},
      {"metric_units", units},
      {"model", impl.model},
      {"read_only", impl.writer == nullptr},
      {"reviewer", impl.options.reviewer.empty() ? nlohmann::json() : nlohmann::json(impl.options.reviewer)},
      {"required_reviewers", required},
      {"index_build_ms", index->build_ms},
      {"colours", colours()},
  });
}

Response route_generation(Api::Impl& impl, const Request&) {
  auto r = impl.reader();
  nlohmann::json out = {{"stage", nullptr}, {"models", nlohmann::json::array()}};
  if (const auto stage = r->info("build.stage.gen")) {
    try {
      out["stage"] = nlohmann::json::parse(*stage);
    } catch (const std::exception&) {
      out["stage"] = *stage;
    }
  }
  const fs::path models = fs::path(r->root()) / "models" / "gen";
  std::error_code ec;
  if (fs::is_directory(models, ec))
    for (const auto& e : fs::directory_iterator(models, ec))
      if (e.is_directory()) out["models"].push_back(e.path().filename().string());
  std::size_t generated = 0;
  for (const Summary& s : impl.current_index()->items) generated += s.provenance == "generated";
  out["generated_interactions"] = generated;
  return json_response(out);
}

}  // namespace oakink::serve
