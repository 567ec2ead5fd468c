// Interactions: the filtered, paged list, one interaction's record, handover pairs.
#include <algorithm>
#include <cmath>

#include "oakink/repo/review.hpp"
#include "oakink/serve/api_impl.hpp"

namespace oakink::serve {

namespace {

constexpr long long kMaxPage = 500;

// min_<metric> / max_<metric> parameters as (metric, bound, is_min).
struct MetricBound {
  std::string metric;
  double bound = 0;
  bool is_min = true;
};

std::vector<MetricBound> metric_bounds(const Index& index, const Request& r) {
  std::vector<MetricBound> out;
  for (const auto& [key, value] : r.params) {
    const bool is_min = key.rfind("min_", 0) == 0, is_max = key.rfind("max_", 0) == 0;
    if (!is_min && !is_max) continue;
    const std::string metric = key.substr(4);
    if (!index.metric_units.count(metric)) {
      std::string known;
      for (const auto& [name, unit] : index.metric_units) known += (known.empty() ? "" : ", ") + name;
      throw HttpError(400, "parameter '" + key + "': no metric '" + metric + "' in the repository (" +
                               (known.empty() ? "none is measured" : "known: " + known) + ")");
    }
    out.push_back({metric, number_param(r, key), is_min});
  }
  return out;
}

}  // namespace

nlohmann::json summary_json(const Summary& s) {
  nlohmann::json metrics = nlohmann::json::object();
  for (const ink::Metric& m : s.metrics) metrics[m.name] = m.value;
  nlohmann::json j = {{"id", s.id},
                      {"object_id", s.object_id},
                      {"object_name", s.object_name},
                      {"category", s.category},
                      {"intent", s.intent},
                      {"provenance", s.provenance},
                      {"review", s.review},
                      {"votes", {{"accept", s.accepts}, {"reject", s.rejects}}},
                      {"metrics", metrics},
                      {"rating", {{"count", s.ratings}, {"mean", s.ratings ? nlohmann::json(s.rating_sum / s.ratings) : nlohmann::json()}}}};
  if (!s.source_interaction.empty()) j["source_interaction"] = s.source_interaction;
  if (!s.partner.empty()) j["handover_partner"] = s.partner;
  return j;
}

std::vector<const Summary*> filter_summaries(Api::Impl& impl, const Index& index, const Request& r) {
  std::string category = r.param("category");
  if (!category.empty()) {
    auto conn = impl.reader();
    const oak::Category* c = conn->taxonomy().find(category);
    if (!c) throw HttpError(400, "parameter 'category': no category '" + category + "'");
    category = c->name;
  }
  const std::string object = r.param("object");
  const std::string intent = r.param("intent").empty() ? "" : ink::intent_name(ink::parse_intent(r.param("intent")));
  const std::string provenance =
      r.param("provenance").empty() ? "" : ink::provenance_name(ink::parse_provenance(r.param("provenance")));
  const std::string review =
      r.param("review").empty() ? "" : ink::review_status_name(ink::parse_review_status(r.param("review")));
  const std::vector<MetricBound> bounds = metric_bounds(index, r);
  std::vector<const Summary*> out;
  for (const Summary& s : index.items) {
    if (!category.empty() && s.category != category) continue;
    if (!object.empty() && s.object_id != object) continue;
    if (!intent.empty() && s.intent != intent) continue;
    if (!provenance.empty() && s.provenance != provenance) continue;
    if (!review.empty() && s.review != review) continue;
    bool ok = true;
    for (const MetricBound& b : bounds) {
      const ink::Metric* m = s.metric(b.metric);
      if (!m || (b.is_min ? m->value < b.bound : m->value > b.bound)) {
        ok = false;
        break;
      }
    }
    if (ok) out.push_back(&s);
  }
  if (r.has("sort") && !r.param("sort").empty()) {
    const std::string metric = r.param("sort");
    if (!index.metric_units.count(metric)) throw HttpError(400, "parameter 'sort': no metric '" + metric + "'");
    const bool desc = r.param("order") == "desc";
    std::stable_sort(out.begin(), out.end(), [&](const Summary* a, const Summary* b) {
      const ink::Metric *ma = a->metric(metric), *mb = b->metric(metric);
      if (!ma || !mb) return ma != nullptr && mb == nullptr;  // unmeasured last
      return desc ? ma->value > mb->value : ma->value < mb->value;
    });
  }
  return out;
}

nlohmann::json page_json(const std::vector<const Summary*>& items, const Request& r) {
  const long long offset = int_param(r, "offset", 0, 0, 1LL << 40);
  const long long limit = int_param(r, "limit", 100, 1, kMaxPage);
  nlohmann::json list = nlohmann::json::array();
  for (long long i = offset; i < std::min<long long>(offset + limit, (long long)items.size()); ++i)
    list.push_back(summary_json(*items[std::size_t(i)]));
  return {{"total", items.size()}, {"offset", offset}, {"limit", limit}, {"items", list}};
}

Response route_interactions(Api::Impl& impl, const Request& r) {
  const auto index = impl.current_index();
  return json_response(page_json(filter_summaries(impl, *index, r), r));
}

Response route_interaction(Api::Impl& impl, const Request& req) {
  const std::string id = Api::Impl::id_param(req);
  const auto index = impl.current_index();
  const Summary& s = impl.summary(*index, id);
  auto r = impl.reader();
  const ink::Interaction x = r->load_interaction(id);
  nlohmann::json out = summary_json(s);
  out["record"] = x;  // the full record: hand parameters, pose, provenance settings, metrics with units, review
  nlohmann::json units = nlohmann::json::object();
  if (x.quality)
    for (const ink::Metric& m : x.quality->values) units[m.name] = m.unit;
  out["metric_units"] = units;
  out["has_contact"] = r->find_contact(id).has_value();
  out["has_mapped_contact"] = r->find_mapped_contact(id).has_value();
  nlohmann::json votes = nlohmann::json::array();
  for (const repo::ReviewVote& v : r->review_votes(id))
    votes.push_back({{"reviewer", v.reviewer}, {"accept", v.accept}, {"comment", v.comment}, {"time", v.time}});
  out["review_votes"] = votes;
  nlohmann::json ratings = nlohmann::json::array();
  for (const repo::SurveyRating& v : r->survey_ratings(id))
    ratings.push_back({{"reviewer", v.reviewer}, {"score", v.score}, {"time", v.time}});
  out["survey_ratings"] = ratings;
  if (!s.source_interaction.empty()) {
    const Summary* src = index->find(s.source_interaction);
    out["source"] = src ? summary_json(*src) : nlohmann::json();
  }
  if (!s.partner.empty())
    if (const Summary* p = index->find(s.partner)) out["handover"] = summary_json(*p);
  nlohmann::json transfers = nlohmann::json::array();
  for (const Summary& t : index->items)
    if (t.source_interaction == id) transfers.push_back(t.id);
  out["transfers"] = transfers;
  return json_response(out);
}

Response route_handover_pairs(Api::Impl& impl, const Request& req) {
  auto r = impl.reader();
  nlohmann::json out = nlohmann::json::array();
  for (const ink::HandoverPair& p : r->handover_pairs(req.param("object")))
    out.push_back({{"giver", p.giver}, {"receiver", p.receiver}});
  return json_response(out);
}

}  // namespace oakink::serve
