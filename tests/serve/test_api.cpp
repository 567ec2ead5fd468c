// The viewer's API on a quick repository: the catalog, filtered pages, binary meshes with
// ETags, contact and Tink's path, refusals (read-only writes, malformed and unknown ids,
// traversal), the review's writes and their consensus, readers during a batch's writes, and
// the HTTP server's limits and static files.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "oakink/repo/review.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/serve/api.hpp"
#include "oakink/serve/server.hpp"
#include "oakink/serve/web_root.hpp"
#include "oakink/tink/transfer.hpp"
#include "oakink/core/errors.hpp"
#include "testing/testing.hpp"
// Last: <resolv.h>, which it includes, defines _res, a name Eigen uses.
#include <httplib.h>

namespace fs = std::filesystem;
namespace serve = oakink::serve;
namespace repo = oakink::repo;
using nlohmann::json;

namespace {

// A quick repository (2 categories, synthesised and transferred grasps, handover pairs,
// contacts, path shapes), built once per process.
const std::string& quick_repo() {
  static const std::string dir = [] {
    const std::string d = oakink::testing::process_temp_dir("serve-quick") + "/repo";
    const auto run = oakink::testing::run_oakink("build-repo --quick --no-progress --repo " + d);
    EXPECT_EQ(run.code, 0) << run.err;
    return d;
  }();
  return dir;
}

// A copy of it that a test may write to.
std::string writable_copy() {
  const std::string d = oakink::testing::temp_dir() + "/repo";
  fs::copy(quick_repo(), d, fs::copy_options::recursive);
  return d;
}

serve::Response call(serve::Api& api, const std::string& path, std::multimap<std::string, std::string> params = {},
                     const std::string& method = "GET", const std::string& body = "",
                     const std::string& content_type = "application/json") {
  serve::Request r;
  r.method = method;
  r.path = path;
  r.params = std::move(params);
  r.body = body;
  r.content_type = content_type;
  return api.handle(r);
}

json ok_json(const serve::Response& r) {
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "application/json");
  return json::parse(r.body);
}

std::string error_of(const serve::Response& r) { return json::parse(r.body).value("error", ""); }

struct Decoded {
  std::uint32_t nv = 0, nf = 0, flags = 0;
  std::vector<float> xyz;
  std::vector<std::uint32_t> faces;
  std::vector<std::int32_t> labels;
};

Decoded decode(const std::string& b) {
  Decoded d;
  EXPECT_GE(b.size(), 16u);
  EXPECT_EQ(b.substr(0, 4), "OAKM");
  std::memcpy(&d.nv, b.data() + 4, 4);
  std::memcpy(&d.nf, b.data() + 8, 4);
  std::memcpy(&d.flags, b.data() + 12, 4);
  const std::size_t want = 16 + 12 * std::size_t(d.nv) + 12 * std::size_t(d.nf) + ((d.flags & 1) ? 4 * std::size_t(d.nv) : 0);
  EXPECT_EQ(b.size(), want);
  if (b.size() != want) return d;
  d.xyz.resize(3 * d.nv);
  std::memcpy(d.xyz.data(), b.data() + 16, 12 * d.nv);
  d.faces.resize(3 * d.nf);
  std::memcpy(d.faces.data(), b.data() + 16 + 12 * d.nv, 12 * d.nf);
  if (d.flags & 1) {
    d.labels.resize(d.nv);
    std::memcpy(d.labels.data(), b.data() + 16 + 12 * d.nv + 12 * d.nf, 4 * d.nv);
  }
  return d;
}

serve::ApiOptions read_only(const std::string& dir) {
  serve::ApiOptions o;
  o.repo_dir = dir;
  return o;
}

}  // namespace

TEST(ServeApi, InfoCategoriesAndObjectsAnswerFromTheStore) {
  serve::Api api(read_only(quick_repo()));
  const auto r = repo::Repository::open(quick_repo());
  const json info = ok_json(call(api, "/api/info"));
  EXPECT_EQ(info["objects"], r.count_objects());
  EXPECT_EQ(info["interactions"], r.count_interactions());
  EXPECT_EQ(info["handover_pairs"], r.handover_pairs().size());
  EXPECT_EQ(info["read_only"], true);
  EXPECT_TRUE(info["reviewer"].is_null());
  EXPECT_EQ(info["model"], "open");
  EXPECT_EQ(info["metric_units"]["penetration_depth"], "cm");
  EXPECT_EQ(info["colours"]["parts"].size(), 24u);

  const json cats = ok_json(call(api, "/api/categories"));
  ASSERT_EQ(cats.size(), 2u);
  std::size_t objects = 0, interactions = 0;
  for (const json& c : cats) {
    objects += c["objects"].get<std::size_t>();
    interactions += c["interactions"].get<std::size_t>();
  }
  EXPECT_EQ(objects, r.count_objects());
  EXPECT_EQ(interactions, r.count_interactions());

  const json mugs = ok_json(call(api, "/api/objects", {{"category", "mug"}}));
  ASSERT_FALSE(mugs.empty());
  for (const json& o : mugs) EXPECT_EQ(o["category"], "mug");
  const std::string phrase = mugs[0]["parts"][0]["phrases"][0];
  const json with_phrase = ok_json(call(api, "/api/objects", {{"phrase", phrase}}));  // an Oak query
  ASSERT_FALSE(with_phrase.empty());
  for (const json& o : with_phrase) {
    bool has = false;
    for (const json& p : o["parts"])
      for (const json& ph : p["phrases"]) has = has || ph == phrase;
    EXPECT_TRUE(has) << o["id"];
  }
  EXPECT_EQ(call(api, "/api/objects", {{"phrase", "no such phrase"}}).status, 400);
  const std::string id = mugs[0]["id"];
  const json o = ok_json(call(api, "/api/object", {{"id", id}}));
  EXPECT_EQ(o["parts"].size(), r.find_object(id)->parts.size());
  EXPECT_FALSE(o["similar"].empty());
  EXPECT_GT(o["interactions"].get<int>(), 0);
  EXPECT_EQ(call(api, "/api/object", {{"id", "no-such-object"}}).status, 404);
}

TEST(ServeApi, InteractionsAreFilteredPagedAndSorted) {
  serve::Api api(read_only(quick_repo()));
  const auto r = repo::Repository::open(quick_repo());
  const json all = ok_json(call(api, "/api/interactions", {{"limit", "500"}}));
  EXPECT_EQ(all["total"], r.count_interactions());
  EXPECT_EQ(all["items"].size(), r.count_interactions());

  repo::InteractionQuery q;
  q.intent = "use";
  q.provenance = "transferred";
  const json use = ok_json(call(api, "/api/interactions", {{"intent", "use"}, {"provenance", "transferred"}}));
  EXPECT_EQ(use["total"], r.find_interactions(q).size());
  for (const json& x : use["items"]) {
    EXPECT_EQ(x["intent"], "use");
    EXPECT_EQ(x["provenance"], "transferred");
  }
  const json mug = ok_json(call(api, "/api/interactions", {{"category", "mug"}, {"limit", "500"}}));
  for (const json& x : mug["items"]) EXPECT_EQ(x["category"], "mug");

  const json low = ok_json(call(api, "/api/interactions", {{"max_penetration_depth", "0.1"}, {"limit", "500"}}));
  std::size_t expected = 0;
  for (const auto& x : r.find_interactions())
    if (x.quality && x.quality->find("penetration_depth") && x.quality->find("penetration_depth")->value <= 0.1) ++expected;
  EXPECT_EQ(low["total"], expected);
  for (const json& x : low["items"]) EXPECT_LE(x["metrics"]["penetration_depth"].get<double>(), 0.1);

  const json page = ok_json(call(api, "/api/interactions", {{"offset", "3"}, {"limit", "4"}}));
  ASSERT_EQ(page["items"].size(), 4u);
  EXPECT_EQ(page["items"][0]["id"], all["items"][3]["id"]);
  const json sorted = ok_json(call(api, "/api/interactions", {{"sort", "sim_displacement"}, {"order", "desc"}, {"limit", "500"}}));
  for (std::size_t i = 1; i < sorted["items"].size(); ++i)
    EXPECT_GE(sorted["items"][i - 1]["metrics"]["sim_displacement"].get<double>(),
              sorted["items"][i]["metrics"]["sim_displacement"].get<double>());

  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"limit", "0"}, {"limit", "501"}, {"limit", "ten"}, {"offset", "-1"}, {"intent", "fly"},
           {"provenance", "stolen"}, {"min_nope", "1"}, {"max_penetration_depth", "nan"}, {"category", "spaceship"},
           {"sort", "beauty"}}) {
    const auto res = call(api, "/api/interactions", {{k, v}});
    EXPECT_EQ(res.status, 400) << k << "=" << v;
    EXPECT_FALSE(error_of(res).empty());
  }
}

TEST(ServeApi, MeshesAreCompactBinaryWithETags) {
  serve::Api api(read_only(quick_repo()));
  const auto r = repo::Repository::open(quick_repo());
  const oakink::oak::Object o = r.load_object(r.find_objects().front().id);
  const auto res = call(api, "/api/object/mesh", {{"id", o.id}});
  ASSERT_EQ(res.status, 200);
  EXPECT_EQ(res.content_type, "application/octet-stream");
  const Decoded d = decode(res.body);
  EXPECT_EQ(d.nv, std::uint32_t(o.mesh.num_vertices()));
  EXPECT_EQ(d.nf, std::uint32_t(o.mesh.num_faces()));
  ASSERT_EQ(d.labels.size(), o.mesh.labels.size());
  EXPECT_EQ(std::vector<int>(d.labels.begin(), d.labels.end()), o.mesh.labels);
  EXPECT_FLOAT_EQ(d.xyz[4], float(o.mesh.V(1, 1)));
  EXPECT_EQ(d.faces[5], std::uint32_t(o.mesh.F(1, 2)));
  ASSERT_FALSE(res.etag.empty());
  serve::Request again;
  again.path = "/api/object/mesh";
  again.params = {{"id", o.id}};
  again.if_none_match = res.etag;
  const auto not_modified = api.handle(again);
  EXPECT_EQ(not_modified.status, 304);
  EXPECT_TRUE(not_modified.body.empty());

  const auto x = r.find_interactions().front();
  const auto hand = call(api, "/api/interaction/hand", {{"id", x.id}});
  ASSERT_EQ(hand.status, 200);
  const Decoded hd = decode(hand.body);
  const auto layers = oakink::ink::hand_layers_from_spec("open");
  const oakink::geom::Mesh expected = oakink::ink::hand_mesh(layers.get().get(x.hand.side), x.hand);
  ASSERT_EQ(hd.nv, std::uint32_t(expected.num_vertices()));
  EXPECT_EQ(hd.flags, 0u);
  for (int i = 0; i < expected.num_vertices(); i += 97)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(hd.xyz[3 * i + k], expected.V(i, k), 1e-6);

  const auto thumb = call(api, "/api/interaction/thumb.png", {{"id", x.id}, {"size", "64"}});
  ASSERT_EQ(thumb.status, 200);
  EXPECT_EQ(thumb.content_type, "image/png");
  EXPECT_EQ(thumb.body.substr(1, 3), "PNG");
  const auto views = call(api, "/api/interaction/views.png", {{"id", x.id}, {"size", "64"}});
  EXPECT_EQ(views.status, 200);
  EXPECT_GT(views.body.size(), thumb.body.size());
}

TEST(ServeApi, ContactHeatMapsAndTheTransferPath) {
  serve::Api api(read_only(quick_repo()));
  const auto r = repo::Repository::open(quick_repo());
  repo::InteractionQuery q;
  q.provenance = "transferred";
  const auto transfers = r.find_interactions(q);
  ASSERT_FALSE(transfers.empty());
  const auto& t = transfers.front();
  const json c = ok_json(call(api, "/api/interaction/contact", {{"id", t.id}}));
  EXPECT_EQ(c["contactness"].size(), std::size_t(r.find_object(t.object_id)->num_vertices));
  const json heat = ok_json(call(api, "/api/object/heatmap", {{"id", t.object_id}}));
  EXPECT_EQ(heat["frequency"].size(), std::size_t(r.find_object(t.object_id)->num_vertices));
  EXPECT_GT(heat["interactions"].get<int>(), 0);
  for (const json& f : heat["frequency"]) EXPECT_TRUE(f.get<double>() >= 0 && f.get<double>() <= 1);
  EXPECT_EQ(call(api, "/api/object/heatmap.png", {{"id", t.object_id}, {"intent", "use"}}).status, 200);

  const json path = ok_json(call(api, "/api/interaction/path", {{"id", t.id}}));
  const std::size_t steps = path["steps"].size();
  ASSERT_GE(steps, 3u);
  EXPECT_EQ(path["steps"][0]["shape"], "source");
  EXPECT_EQ(path["steps"][steps - 1]["shape"], "target");
  const Decoded middle = decode(call(api, "/api/interaction/path/mesh", {{"id", t.id}, {"step", "1"}}).body);
  EXPECT_GT(middle.nv, 100u);
  // Step 0 is the source contact; the last the stored mapped contact; between them the
  // points carried along the path, one per source contact point.
  const auto src_contact = r.find_contact(t.provenance.source_interaction);
  ASSERT_TRUE(src_contact.has_value());
  const auto src_obj = r.load_object(r.find_interaction(t.provenance.source_interaction)->object_id);
  const int source_points = oakink::tink::contact_points(src_obj.mesh, src_contact->map).size();
  const json p0 = ok_json(call(api, "/api/interaction/path/contact", {{"id", t.id}, {"step", "0"}}));
  EXPECT_EQ(p0["count"], source_points);
  const json p1 = ok_json(call(api, "/api/interaction/path/contact", {{"id", t.id}, {"step", "1"}}));
  EXPECT_EQ(p1["count"], source_points);
  const json last = ok_json(call(api, "/api/interaction/path/contact", {{"id", t.id}, {"step", std::to_string(steps - 1)}}));
  EXPECT_EQ(last["count"], std::size_t(r.find_mapped_contact(t.id)->points.rows()));
  EXPECT_EQ(call(api, "/api/interaction/path/contact", {{"id", t.id}, {"step", std::to_string(steps)}}).status, 400);
  // A synthesised grasp has no path.
  EXPECT_EQ(call(api, "/api/interaction/path", {{"id", t.provenance.source_interaction}}).status, 404);
  const json detail = ok_json(call(api, "/api/interaction", {{"id", t.id}}));
  EXPECT_EQ(detail["source"]["id"], t.provenance.source_interaction);
  EXPECT_EQ(detail["record"]["id"], t.id);
  EXPECT_EQ(detail["has_mapped_contact"], true);
}

TEST(ServeApi, RefusesWritesWhenReadOnlyAndWhatIsNotAnId) {
  serve::Api api(read_only(quick_repo()));
  const std::string any = repo::Repository::open(quick_repo()).find_interactions().front().id;
  auto res = call(api, "/api/interaction/review", {{"id", any}}, "POST", R"({"score": 4})");
  EXPECT_EQ(res.status, 403);
  EXPECT_NE(error_of(res).find("--review NAME"), std::string::npos);
  EXPECT_EQ(call(api, "/api/interaction/review", {{"id", any}}).status, 405);  // GET of a POST route
  EXPECT_EQ(call(api, "/api/info", {}, "POST", "{}").status, 405);
  EXPECT_EQ(call(api, "/api/info", {}, "DELETE").status, 405);
  EXPECT_EQ(call(api, "/api/nothing").status, 404);
  EXPECT_EQ(call(api, "/api/object/mesh").status, 400);                                   // no id
  EXPECT_EQ(call(api, "/api/object/mesh", {{"id", ""}}).status, 400);                     // empty
  EXPECT_EQ(call(api, "/api/object/mesh", {{"id", std::string(600, 'a')}}).status, 400);  // too long
  EXPECT_EQ(call(api, "/api/object/mesh", {{"id", "a\nb"}}).status, 400);                 // control character
  // Ids reach the file system only through the store: a path is just an unknown id.
  for (const std::string id : {"../../../../etc/passwd", "/etc/passwd", "..", "meshes/../oakink.sqlite"}) {
    EXPECT_EQ(call(api, "/api/object/mesh", {{"id", id}}).status, 404) << id;
    EXPECT_EQ(call(api, "/api/interaction/hand", {{"id", id}}).status, 404) << id;
    EXPECT_EQ(call(api, "/api/interaction/path/mesh", {{"id", id}}).status, 404) << id;
  }
  EXPECT_EQ(call(api, "/api/interaction/thumb.png", {{"id", any}, {"size", "99999"}}).status, 400);
}

TEST(ServeApi, ReviewModeStoresRatingsAndVotesWithTheConsensusRule) {
  const std::string dir = writable_copy();
  {
    auto w = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    w.set_info("review.required", "2");
  }
  serve::ApiOptions ann_opts = read_only(dir);
  ann_opts.reviewer = "ann";
  serve::Api ann(ann_opts);
  serve::ApiOptions bob_opts = ann_opts;
  bob_opts.reviewer = "bob";
  serve::Api bob(bob_opts);
  serve::Api viewer(read_only(dir));  // a second reader ("tab") without review mode

  const json queue0 = ok_json(call(ann, "/api/review/queue", {{"provenance", "transferred"}, {"limit", "1"}}));
  const std::string id = queue0["items"][0]["id"];
  const std::size_t unrated = queue0["total"];
  json out = ok_json(call(ann, "/api/interaction/review", {{"id", id}}, "POST", R"({"score": 4, "verdict": "accept"})"));
  EXPECT_EQ(out["score"], 4);
  EXPECT_EQ(out["vote"]["status"], "pending");  // 1 of 2 required
  EXPECT_EQ(out["vote"]["accepts"], 1);
  out = ok_json(call(bob, "/api/interaction/review", {{"id", id}}, "POST", R"({"score": 2, "verdict": "accept", "comment": "thumb"})"));
  EXPECT_EQ(out["vote"]["status"], "accepted");

  const auto r = repo::Repository::open(dir);
  EXPECT_EQ(r.survey_ratings(id).size(), 2u);
  EXPECT_EQ(r.review_votes(id).size(), 2u);
  EXPECT_EQ(r.load_interaction(id).review.status, oakink::ink::ReviewStatus::Accepted);
  // The other reader sees both at once, and the queue of ann no longer has it.
  const json seen = ok_json(call(viewer, "/api/interaction", {{"id", id}}));
  EXPECT_EQ(seen["survey_ratings"].size(), 2u);
  EXPECT_EQ(seen["review"], "accepted");
  EXPECT_EQ(seen["rating"]["mean"], 3.0);
  const json queue1 = ok_json(call(ann, "/api/review/queue", {{"provenance", "transferred"}, {"limit", "1"}}));
  EXPECT_EQ(queue1["total"], unrated - 1);
  const json summary = ok_json(call(viewer, "/api/review"));
  ASSERT_EQ(summary["mean_score_by_provenance"].size(), 1u);
  EXPECT_EQ(summary["mean_score_by_provenance"][0]["provenance"], "transferred");
  EXPECT_DOUBLE_EQ(summary["mean_score_by_provenance"][0]["mean_score"].get<double>(), 3.0);

  // A rejection decides at once.
  out = ok_json(call(ann, "/api/interaction/review", {{"id", id}}, "POST", R"({"verdict": "reject"})"));
  EXPECT_EQ(out["vote"]["status"], "rejected");

  for (const std::string body : {"", "not json", "[]", R"({"score": 0})", R"({"score": 6})", R"({"score": 3.5})",
                                 R"({"score": "4"})", R"({"verdict": "maybe"})", R"({})", R"({"comment": 5, "score": 3})"}) {
    const auto res = call(ann, "/api/interaction/review", {{"id", id}}, "POST", body);
    EXPECT_EQ(res.status, 400) << body;
  }
  EXPECT_EQ(call(ann, "/api/interaction/review", {{"id", id}}, "POST", R"({"score": 3})", "text/plain").status, 415);
  EXPECT_EQ(call(ann, "/api/interaction/review", {{"id", "nope"}}, "POST", R"({"score": 3})").status, 404);
  EXPECT_EQ(repo::Repository::open(dir).survey_ratings(id).size(), 2u);  // the refusals wrote nothing
}

TEST(ServeApi, ReadersKeepWorkingWhileABatchWrites) {
  const std::string dir = writable_copy();
  serve::Api api(read_only(dir));
  const std::string id = repo::Repository::open(dir).find_interactions().front().id;
  std::atomic<bool> stop{false};
  std::atomic<int> writes{0};
  std::thread writer([&] {
    auto w = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    for (int i = 0; !stop && i < 400; ++i) {
      w.set_info("batch.progress", std::to_string(i));
      repo::cast_vote(w, id, "batch-" + std::to_string(i % 7), true);
      ++writes;
    }
  });
  std::atomic<int> bad{0}, answered{0};
  auto read = [&] {
    for (int i = 0; i < 60; ++i) {
      for (const char* path : {"/api/interactions", "/api/info", "/api/interaction"}) {
        const auto res = call(api, path, {{"id", id}, {"limit", "50"}});
        if (res.status != 200) ++bad;
        ++answered;
      }
    }
  };
  std::thread a(read), b(read);
  a.join();
  b.join();
  stop = true;
  writer.join();
  EXPECT_EQ(bad, 0);
  EXPECT_GT(writes, 0);
  // What the readers list follows the writes (the index is rebuilt on the new data version).
  const json x = ok_json(call(api, "/api/interaction", {{"id", id}}));
  EXPECT_EQ(x["votes"]["accept"], std::min(writes.load(), 7));
}

TEST(ServeServer, SpeaksHttpWithLimitsAndServesOnlyTheWebAppsFiles) {
  const std::string t = oakink::testing::temp_dir();
  const std::string web = t + "/web";
  fs::create_directories(web + "/app");
  std::ofstream(web + "/index.html") << "<!doctype html><title>t</title>";
  std::ofstream(web + "/app/main.js") << "console.log(1);";
  std::ofstream(t + "/secret.txt") << "TOP-SECRET-CONTENT";
  const serve::WebRoot root(web);
  EXPECT_EQ(root.files(), 2u);
  serve::Api api(read_only(quick_repo()));
  serve::ServerOptions so;
  so.port = 0;
  so.max_body_bytes = 4096;
  serve::Server server(api, &root, so);
  const int port = server.bind();
  std::thread run([&] { server.run(); });
  httplib::Client client("127.0.0.1", port);
  auto res = client.Get("/api/info");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  res = client.Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("<title>t</title>"), std::string::npos);
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/html; charset=utf-8");
  const std::string etag = res->get_header_value("ETag");
  res = client.Get("/", {{"If-None-Match", etag}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 304);
  res = client.Get("/app/main.js");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  for (const std::string p : {"/../secret.txt", "/%2e%2e/secret.txt", "/app/../../secret.txt", "/secret.txt", "/etc/passwd"}) {
    res = client.Get(p);
    ASSERT_TRUE(res) << p;
    EXPECT_TRUE(res->status == 404 || res->status == 400) << p << " " << res->status;
    EXPECT_EQ(res->body.find("TOP-SECRET-CONTENT"), std::string::npos) << p;
  }
  res = client.Post("/api/interaction/review?id=x", std::string(10000, 'x'), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  res = client.Get("/api/info?" + std::string(20000, 'a'));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 414);
  res = client.Get("/api/object/mesh?id=..%2F..%2Fetc%2Fpasswd");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  res = client.Post("/api/interaction/review?id=x", "{}", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 403);
  server.stop();
  run.join();
  EXPECT_GE(server.requests(), 10u);
}

TEST(ServeServer, WebRootNeedsAFolderWithIndexHtml) {
  const std::string t = oakink::testing::temp_dir();
  EXPECT_THROW(serve::WebRoot(t + "/absent"), oakink::IOError);
  fs::create_directories(t + "/empty");
  EXPECT_THROW(serve::WebRoot(t + "/empty"), oakink::IOError);
  std::ofstream(t + "/file") << "x";
  EXPECT_THROW(serve::WebRoot(t + "/file"), oakink::IOError);
}

TEST(ServeServer, ABusyPortIsOneSentence) {
  serve::Api api(read_only(quick_repo()));
  serve::ServerOptions so;
  so.port = 0;
  serve::Server first(api, nullptr, so);
  so.port = first.bind();
  serve::Server second(api, nullptr, so);
  try {
    second.bind();
    FAIL() << "bound a port in use";
  } catch (const oakink::IOError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(so.port)), std::string::npos);
  }
}
