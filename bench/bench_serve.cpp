// The viewer's API over HTTP on a repository of 10,000 interactions: how long a page of 100
// takes (plain, filtered and sorted), one interaction's record, and the meshes (first time,
// cached, revalidated). The goal: a page of 100 in under 50 ms.
//   bench_serve --repo R [--interactions 10000] [--rounds 200]
// R is any built repository (the default `oakink build-repo` one is 360 interactions); its
// interactions are copied under new ids into a temporary copy until there are --interactions.
#include <algorithm>
#include <cctype>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <random>
#include <thread>

#include "bench_args.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/serve/api.hpp"
#include "oakink/serve/server.hpp"
// Last: <resolv.h>, which it includes, defines _res, a name Eigen uses.
#include <httplib.h>

namespace fs = std::filesystem;
using namespace oakink;
using bench::Clock;
using bench::since;

namespace {

struct Timing {
  std::vector<double> ms;
  double median() {
    std::sort(ms.begin(), ms.end());
    return ms.empty() ? 0 : ms[ms.size() / 2];
  }
  double p95() {
    std::sort(ms.begin(), ms.end());
    return ms.empty() ? 0 : ms[std::min(ms.size() - 1, std::size_t(0.95 * double(ms.size())))];
  }
};

double get_ms(httplib::Client& c, const std::string& path, std::size_t* bytes = nullptr, int expect = 200,
              const httplib::Headers& headers = {}) {
  const auto t0 = Clock::now();
  auto res = c.Get(path, headers);
  const double ms = 1000 * since(t0);
  if (!res || res->status != expect)
    throw Error("GET " + path + ": " + (res ? std::to_string(res->status) + " " + res->body.substr(0, 200) : "no answer"));
  if (bytes) *bytes = res->body.size();
  return ms;
}

// Percent-encoding of a query value.
std::string encode(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char ch : s) {
    if (std::isalnum(ch) || ch == '-' || ch == '_' || ch == '.' || ch == '~') out += char(ch);
    else out += {'%', hex[ch >> 4], hex[ch & 15]};
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string source;
  std::size_t target = 10000;
  int rounds = 200;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--repo") source = v;
    else if (k == "--interactions") target = std::stoul(v);
    else if (k == "--rounds") rounds = std::stoi(v);
  }
  if (source.empty()) {
    std::fprintf(stderr, "usage: bench_serve --repo R [--interactions 10000] [--rounds 200]\n");
    return 2;
  }
  const fs::path dir = fs::temp_directory_path() / ("oakink-bench-serve-" + std::to_string(::getpid()));
  fs::copy(source, dir, fs::copy_options::recursive);
  std::size_t total = 0;
  {
    auto w = repo::Repository::open(dir.string(), repo::OpenMode::ReadWrite);
    const std::vector<ink::Interaction> base = w.find_interactions();
    repo::Transaction tx(w);
    const auto t0 = Clock::now();
    for (int k = 1; base.size() * std::size_t(k) < target; ++k)
      for (const ink::Interaction& x : base) {
        if (base.size() * std::size_t(k) + (&x - base.data()) >= target) break;
        ink::Interaction c = x;
        c.id = x.id + "#copy-" + std::to_string(k);
        tx.add_interaction(c);
        if (c.quality) tx.set_quality(c.id, *c.quality);
      }
    tx.commit();
    total = w.count_interactions();
    std::printf("repository: %zu interactions (%zu copied in %.1f s) in %s\n", total, total - base.size(), since(t0),
                dir.c_str());
  }

  serve::ApiOptions ao;
  ao.repo_dir = dir.string();
  serve::Api api(ao);
  serve::ServerOptions so;
  so.port = 0;
  serve::Server server(api, nullptr, so);
  const int port = server.bind();
  std::thread run([&] { server.run(); });
  httplib::Client c("127.0.0.1", port);
  c.set_keep_alive(true);

  const double cold = get_ms(c, "/api/interactions?limit=100");
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::size_t> off(0, total > 100 ? total - 100 : 0);
  Timing plain, filtered, sorted, detail;
  std::size_t page_bytes = 0;
  for (int i = 0; i < rounds; ++i) {
    plain.ms.push_back(get_ms(c, "/api/interactions?limit=100&offset=" + std::to_string(off(rng)), &page_bytes));
    filtered.ms.push_back(get_ms(c, "/api/interactions?limit=100&intent=use&provenance=transferred&max_penetration_depth=0.5"));
    sorted.ms.push_back(get_ms(c, "/api/interactions?limit=100&sort=sim_displacement&order=desc&category=mug"));
  }
  auto r = repo::Repository::open(dir.string());
  const auto xs = r.find_interactions();
  for (int i = 0; i < std::min(rounds, 100); ++i) {
    const std::string id = encode(xs[std::size_t(i) * 37 % xs.size()].id);
    detail.ms.push_back(get_ms(c, "/api/interaction?id=" + id));
  }
  const std::string obj = encode(xs.front().object_id);
  const std::string hid = encode(xs.front().id);
  std::size_t mesh_bytes = 0, hand_bytes = 0;
  const double mesh_first = get_ms(c, "/api/object/mesh?id=" + obj, &mesh_bytes);
  const double mesh_cached = get_ms(c, "/api/object/mesh?id=" + obj);
  auto etag = c.Get("/api/object/mesh?id=" + obj)->get_header_value("ETag");
  const double mesh_304 = get_ms(c, "/api/object/mesh?id=" + obj, nullptr, 304, {{"If-None-Match", etag}});
  const double hand_first = get_ms(c, "/api/interaction/hand?id=" + hid, &hand_bytes);
  const double hand_cached = get_ms(c, "/api/interaction/hand?id=" + hid);
  const double thumb_first = get_ms(c, "/api/interaction/thumb.png?id=" + hid);

  std::printf("\n| request (%zu interactions, %d rounds) | median (ms) | p95 (ms) |\n|---|---:|---:|\n", total, rounds);
  std::printf("| first page after start (index built: %zu summaries) | %.1f | |\n", total, cold);
  std::printf("| page of 100, random offset (%zu bytes) | %.2f | %.2f |\n", page_bytes, plain.median(), plain.p95());
  std::printf("| page of 100, intent + provenance + metric bound | %.2f | %.2f |\n", filtered.median(), filtered.p95());
  std::printf("| page of 100, one category sorted by a metric | %.2f | %.2f |\n", sorted.median(), sorted.p95());
  std::printf("| one interaction's record | %.2f | %.2f |\n", detail.median(), detail.p95());
  std::printf("| object mesh (%zu bytes): first / cached / 304 | %.1f / %.2f / %.2f | |\n", mesh_bytes, mesh_first,
              mesh_cached, mesh_304);
  std::printf("| hand mesh (%zu bytes): first / cached | %.1f / %.2f | |\n", hand_bytes, hand_first, hand_cached);
  std::printf("| thumbnail 160 px, first | %.1f | |\n", thumb_first);
  server.stop();
  run.join();
  fs::remove_all(dir);
  return 0;
}
