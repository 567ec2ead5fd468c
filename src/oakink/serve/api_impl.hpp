#pragma once
// Internal to the serve module: what an Api holds (connections, the interaction index, the
// answer cache, the hand layers), shared by the route files: api.cpp (routing, info),
// catalog.cpp (categories, objects, heat maps), listing.cpp (interactions, filters, pages),
// assets.cpp (meshes, contact, paths, pictures), review.cpp (votes and survey ratings).
#include <atomic>
#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "oakink/ink/posed_hand.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/serve/api.hpp"

namespace oakink::serve {

// One interaction as the lists show it.
struct Summary {
  std::string id, object_id, object_name, category, intent, provenance, source_interaction, review;
  std::vector<ink::Metric> metrics;
  int accepts = 0, rejects = 0;              // review votes
  int ratings = 0;                           // survey answers
  double rating_sum = 0;
  std::vector<std::string> raters;           // who answered
  std::string partner;                       // the other hand of its handover pair, if any
  const ink::Metric* metric(const std::string& name) const;
};

// Every interaction's summary, as of one data version of the store.
struct Index {
  std::vector<Summary> items;                           // insertion order
  std::unordered_map<std::string, std::size_t> by_id;
  std::unordered_map<std::string, std::size_t> per_object;  // object id -> its interactions
  std::map<std::string, std::string> metric_units;      // every metric name seen -> unit
  std::int64_t version = -1;
  double build_ms = 0;
  const Summary* find(const std::string& id) const;
};

// Least-recently-used answers up to a byte budget.
class AnswerCache {
 public:
  explicit AnswerCache(std::size_t budget) : budget_(budget) {}
  std::shared_ptr<const Response> get(const std::string& key);
  void put(const std::string& key, std::shared_ptr<const Response> value);
  std::size_t bytes() const;

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const Response>>;
  mutable std::mutex m_;
  std::list<Entry> order_;  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> where_;
  std::size_t budget_, bytes_ = 0;
};

struct Api::Impl {
  explicit Impl(ApiOptions o) : options(std::move(o)), cache(options.cache_bytes) {}
  ApiOptions options;
  std::string model;  // the resolved hand model spec

  // A read-only connection from the pool, returned when the lease ends.
  class Lease {
   public:
    Lease(Impl& impl, std::unique_ptr<repo::Repository> r) : impl_(impl), r_(std::move(r)) {}
    Lease(const Lease&) = delete;
    ~Lease();
    repo::Repository& operator*() { return *r_; }
    repo::Repository* operator->() { return r_.get(); }

   private:
    Impl& impl_;
    std::unique_ptr<repo::Repository> r_;
  };
  Lease reader();
  // The writable connection (review mode), under its lock for as long as `fn` runs.
  void write(const std::function<void(repo::Repository&)>& fn);

  // The index as of the store's current data version (rebuilt when another connection, or
  // this API's writer, committed since).
  std::shared_ptr<const Index> current_index();
  // The interaction's summary, or HttpError 404.
  const Summary& summary(const Index& index, const std::string& id) const;
  // The `id` parameter, checked: present, at most 512 bytes, printable (HttpError 400).
  static std::string id_param(const Request& r, const std::string& key = "id");

  // The hand layers of `model` (HttpError 503 naming the problem when the model cannot be loaded).
  ink::HandLayers hand_layers();

  // The cached answer for `key`, else make() cached; 304 when the request's If-None-Match
  // names its ETag.
  Response cached(const std::string& key, const Request& request, const std::function<Response()>& make);

  AnswerCache cache;

  std::mutex pool_m;
  std::vector<std::unique_ptr<repo::Repository>> pool;
  std::mutex writer_m;
  std::unique_ptr<repo::Repository> writer;
  std::mutex index_m;
  std::unique_ptr<repo::Repository> watch;  // polled for PRAGMA data_version
  std::shared_ptr<const Index> index;
  std::once_flag layers_once;
  std::optional<ink::OwnedHandLayers> layers;
  std::string layers_error;
};

// Route handlers, one group per file. Each returns the answer or throws HttpError.
Response route_info(Api::Impl& impl, const Request& r);
Response route_categories(Api::Impl& impl, const Request& r);
Response route_objects(Api::Impl& impl, const Request& r);
Response route_object(Api::Impl& impl, const Request& r);
Response route_object_heatmap(Api::Impl& impl, const Request& r);
Response route_object_heatmap_png(Api::Impl& impl, const Request& r);
Response route_interactions(Api::Impl& impl, const Request& r);
Response route_interaction(Api::Impl& impl, const Request& r);
Response route_handover_pairs(Api::Impl& impl, const Request& r);
Response route_generation(Api::Impl& impl, const Request& r);
Response route_object_mesh(Api::Impl& impl, const Request& r);
Response route_hand_mesh(Api::Impl& impl, const Request& r);
Response route_contact(Api::Impl& impl, const Request& r);
Response route_mapped_contact(Api::Impl& impl, const Request& r);
Response route_path(Api::Impl& impl, const Request& r);
Response route_path_mesh(Api::Impl& impl, const Request& r);
Response route_path_contact(Api::Impl& impl, const Request& r);
Response route_thumbnail(Api::Impl& impl, const Request& r);
Response route_views(Api::Impl& impl, const Request& r);
Response route_review_summary(Api::Impl& impl, const Request& r);
Response route_review_queue(Api::Impl& impl, const Request& r);
Response route_review_post(Api::Impl& impl, const Request& r);

// The JSON of a summary as the lists show it (listing.cpp).
nlohmann::json summary_json(const Summary& s);
// Summaries passing the request's filters (category, object, intent, provenance, review,
// min_<metric>, max_<metric>), in insertion order (listing.cpp).
std::vector<const Summary*> filter_summaries(Api::Impl& impl, const Index& index, const Request& r);
// {"total", "offset", "limit", "items"} of a filtered list (listing.cpp).
nlohmann::json page_json(const std::vector<const Summary*>& items, const Request& r);

}  // namespace oakink::serve
