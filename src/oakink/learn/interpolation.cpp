#include "oakink/learn/interpolation.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/io.hpp"

namespace oakink::learn {
namespace fs = std::filesystem;

std::vector<double> interpolation_weights(int count) {
  require(count >= 1, "interpolation_weights: count must be >= 1 (got " + std::to_string(count) + ")");
  std::vector<double> w;
  for (int i = 1; i <= count; ++i) w.push_back(double(i) / double(count + 1));
  return w;
}

std::vector<float> lerp_code(const std::vector<float>& source, const std::vector<float>& target, double w) {
  require(source.size() == target.size(), "lerp_code: the codes differ in size (" + std::to_string(source.size()) +
                                              " and " + std::to_string(target.size()) + ")");
  std::vector<float> c(source.size());
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = float((1.0 - w) * source[i] + w * target[i]);
  return c;
}

namespace {
std::string path_key(const DeepSdf& model, const std::vector<float>& a, const std::vector<float>& b,
                     const PathOptions& o) {
  std::uint64_t h = 1469598103934665603ULL;
  auto bytes = [&](const void* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(p)[i]) * 1099511628211ULL;
  };
  const std::string fp = model.fingerprint();
  bytes(fp.data(), fp.size());
  bytes(a.data(), a.size() * sizeof(float));
  bytes(b.data(), b.size() * sizeof(float));
  const int ints[] = {o.count, o.reconstruct.resolution, o.reconstruct.coarse_step};
  bytes(ints, sizeof ints);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}
std::string shape_file(int i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "shape_%02d.ply", i);
  return buf;
}
}  // namespace

std::optional<ShapePath> read_cached_path(const std::string& cache_dir, const std::string& key) {
  const bool hex = key.size() == 16 && std::all_of(key.begin(), key.end(), [](char ch) {
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f');
  });
  if (!hex) throw InvalidInputError("a shape path key is 16 lowercase hex digits, not '" + key + "'");
  const fs::path dir = fs::path(cache_dir) / ("path-" + key);
  if (!fs::exists(dir / "path.json")) return std::nullopt;
  nlohmann::json meta;
  try {
    std::ifstream in(dir / "path.json");
    meta = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw IOError((dir / "path.json").string() + ": damaged cache entry (" + e.what() + "); delete the folder");
  }
  ShapePath path;
  path.key = key;
  path.from_cache = true;
  const int count = meta.value("count", -1);
  if (count < 1 || count > 1000)
    throw IOError((dir / "path.json").string() + ": damaged cache entry (count " + std::to_string(count) +
                  "); delete the folder");
  try {
    path.weights = meta.at("weights").get<std::vector<double>>();
  } catch (const std::exception&) {
    path.weights = interpolation_weights(count);
  }
  for (int i = 0; i < count; ++i) path.meshes.push_back(geom::read_mesh((dir / shape_file(i)).string()));
  return path;
}

ShapePath interpolation_path(const DeepSdf& model, const std::vector<float>& source,
                             const std::vector<float>& target, const PathOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int c = model.options().code_size;
  require(int(source.size()) == c && int(target.size()) == c,
          "interpolation_path: source and target codes must have the model's code size " + std::to_string(c) +
              " (got " + std::to_string(source.size()) + " and " + std::to_string(target.size()) + ")");
  require(o.reconstruct.threads >= 1, "interpolation_path: threads must be >= 1");
  ShapePath path;
  path.weights = interpolation_weights(o.count);
  for (double w : path.weights) path.codes.push_back(lerp_code(source, target, w));
  path.key = path_key(model, source, target, o);

  const fs::path dir = o.cache_dir.empty() ? fs::path() : fs::path(o.cache_dir) / ("path-" + path.key);
  std::optional<ShapePath> cached;
  if (!dir.empty()) cached = read_cached_path(o.cache_dir, path.key);
  if (cached) {
    if (int(cached->meshes.size()) != o.count)
      throw IOError((dir / "path.json").string() + ": damaged cache entry (wrong count); delete the folder");
    path.meshes = std::move(cached->meshes);
    path.from_cache = true;
  } else {
    // reconstruct.threads shapes at once, each decoded on one torch thread: the meshes do not
    // depend on the thread count.
    path.meshes.resize(path.codes.size());
    ReconstructOptions one = o.reconstruct;
    one.threads = 1;
    parallel_for(int(path.codes.size()), o.reconstruct.threads, [&](int i, int) {
      path.meshes[std::size_t(i)] = reconstruct_mesh(model, path.codes[std::size_t(i)], one);
    });
    for (const geom::Mesh& m : path.meshes)
      if (m.empty())
        throw InvalidInputError("interpolation_path: a code on the path decodes to an empty shape; "
                                "the model is not trained for these codes");
    if (!dir.empty()) {
      // Written into a temporary folder and renamed, so a killed run leaves no half entry.
      const fs::path tmp = dir.string() + ".tmp";
      std::error_code ec;
      fs::remove_all(tmp, ec);
      fs::create_directories(tmp, ec);
      if (ec) throw IOError(tmp.string() + ": cannot create the cache folder (" + ec.message() + ")");
      for (int i = 0; i < o.count; ++i)
        geom::write_mesh((tmp / shape_file(i)).string(), path.meshes[std::size_t(i)]);
      nlohmann::json meta = {{"key", path.key},
                             {"model", model.fingerprint()},
                             {"count", o.count},
                             {"resolution", o.reconstruct.resolution},
                             {"coarse_step", o.reconstruct.coarse_step},
                             {"weights", path.weights}};
      std::ofstream(tmp / "path.json") << meta.dump(2) << "\n";
      fs::rename(tmp, dir, ec);
      if (ec) throw IOError(dir.string() + ": cannot store the cache entry (" + ec.message() + ")");
    }
  }
  path.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return path;
}

}  // namespace oakink::learn
