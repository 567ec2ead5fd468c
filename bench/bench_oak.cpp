// Oak benchmarks: procedural library build time per object (per category) and query latency
// on a repository of 10,000 objects (tiny 8-vertex meshes, real category / phrase mixes).
//   build/bench/bench_oak --benchmark_filter=Generate     (per-object generation)
//   build/bench/bench_oak --benchmark_filter=Store        (10k-object store)
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <memory>

#include "oakink/oak/library.hpp"
#include "oakink/repo/importers.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
namespace oak = oakink::oak;
namespace repo = oakink::repo;

namespace {

void BM_GenerateObject(benchmark::State& state, std::string category) {
  std::uint64_t seed = 1;
  int vertices = 0;
  for (auto _ : state) {
    oak::Object o = oak::generate_object(category, oak::instance_seed(0, category, int(seed++)));
    vertices = o.mesh.num_vertices();
    benchmark::DoNotOptimize(o.mesh.V.data());
  }
  state.counters["vertices"] = vertices;
}

oakink::geom::Mesh tiny_box() {
  oakink::geom::Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << 0.05 * (i & 1), 0.05 * ((i >> 1) & 1), 0.05 * ((i >> 2) & 1);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.F.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.F.row(i) << f[i][0], f[i][1], f[i][2];
  return m;
}

// A 10,000-object repository built once: object i has category i mod 34 (the procedural
// categories) and that category's parts and phrases, on a tiny mesh.
struct BigStore {
  std::string dir;
  std::unique_ptr<repo::Repository> r;
  double build_seconds = 0;
  static constexpr int kObjects = 10000;
  BigStore() {
    dir = (fs::temp_directory_path() / ("oakink_bench_store_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir);
    r = std::make_unique<repo::Repository>(repo::Repository::open(dir, repo::OpenMode::Create));
    auto cats = oak::procedural_categories();
    std::vector<oak::Design> designs;
    for (const auto& c : cats) designs.push_back(oak::design_object(c, 1));
    auto t0 = std::chrono::steady_clock::now();
    repo::Transaction t(*r);
    for (int i = 0; i < kObjects; ++i) {
      const oak::Design& d = designs[std::size_t(i) % designs.size()];
      oak::Object o;
      o.id = "bench-" + std::to_string(i);
      o.category = d.category;
      o.mesh = tiny_box();
      o.mesh.labels.assign(8, 0);
      for (std::size_t p = 0; p < d.parts.size() && p < 8; ++p) {
        o.parts.push_back({d.parts[p].name, {}, d.parts[p].phrases, 0});
        o.mesh.labels[p] = int(p);  // each part owns at least one vertex
      }
      t.add_object(o);
    }
    t.commit();
    build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  ~BigStore() {
    r.reset();
    fs::remove_all(dir);
  }
};

BigStore& big_store() {
  static BigStore s;
  return s;
}

void BM_StoreBuild10k(benchmark::State& state) {
  BigStore& s = big_store();
  for (auto _ : state) benchmark::DoNotOptimize(s.r->count_objects());
  state.counters["insert_us_per_object"] = s.build_seconds / BigStore::kObjects * 1e6;
  state.counters["objects"] = double(s.r->count_objects());
}

void BM_StoreByCategory(benchmark::State& state) {
  auto& r = *big_store().r;
  std::size_t n = 0;
  for (auto _ : state) n = r.find_objects({"mug", "", "", "", 0}).size();
  state.counters["results"] = double(n);
}

void BM_StoreByPhrase(benchmark::State& state) {
  auto& r = *big_store().r;
  std::size_t n = 0;
  for (auto _ : state) n = r.find_objects({"", "", "cut_sth", "", 0}).size();
  state.counters["results"] = double(n);
}

void BM_StoreByTopClassFirst100(benchmark::State& state) {
  auto& r = *big_store().r;
  for (auto _ : state) benchmark::DoNotOptimize(r.find_objects({"", "functool", "", "", 100}).size());
}

void BM_StoreFindOne(benchmark::State& state) {
  auto& r = *big_store().r;
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(r.find_object("bench-" + std::to_string((i++ * 7919) % BigStore::kObjects)));
}

void BM_StoreLoadObjectWithMesh(benchmark::State& state) {
  auto& r = *big_store().r;
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(r.load_object("bench-" + std::to_string((i++ * 7919) % BigStore::kObjects)));
}

void BM_StoreSimilarTop10(benchmark::State& state) {
  auto& r = *big_store().r;
  for (auto _ : state) benchmark::DoNotOptimize(r.similar("bench-42", 10));
}

void BM_StoreAllRecords(benchmark::State& state) {
  auto& r = *big_store().r;
  for (auto _ : state) benchmark::DoNotOptimize(r.find_objects().size());
}

void BM_KnowledgeClusters10k(benchmark::State& state) {
  oak::KnowledgeBase kb = big_store().r->knowledge();
  std::size_t n = 0;
  for (auto _ : state) n = kb.clusters(0.5).size();
  state.counters["clusters"] = double(n);
}

void BM_KnowledgeIntents(benchmark::State& state) {
  oak::KnowledgeBase kb = big_store().r->knowledge();
  for (auto _ : state) benchmark::DoNotOptimize(kb.intents("bench-7"));
}

}  // namespace

int main(int argc, char** argv) {
  for (const auto& c : oak::procedural_categories())
    benchmark::RegisterBenchmark(("Generate/" + oak::slug(c)).c_str(), BM_GenerateObject, c)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(4);
  benchmark::RegisterBenchmark("Store/build_10k", BM_StoreBuild10k)->Iterations(1)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Store/by_category", BM_StoreByCategory)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("Store/by_phrase", BM_StoreByPhrase)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("Store/by_top_class_first_100", BM_StoreByTopClassFirst100)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("Store/find_one", BM_StoreFindOne)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("Store/load_object_with_mesh", BM_StoreLoadObjectWithMesh)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("Store/similar_top10", BM_StoreSimilarTop10)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Store/all_records", BM_StoreAllRecords)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Store/clusters_10k", BM_KnowledgeClusters10k)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Store/intents", BM_KnowledgeIntents)->Unit(benchmark::kMicrosecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
