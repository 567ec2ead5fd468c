#pragma once
// Tink's implicit shape interpolation (paper Sec. 3.3): N intermediate shapes between a source
// and a target object, decoded from linearly interpolated latent codes, cached on disk.
#include <optional>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/learn/deepsdf.hpp"
#include "oakink/learn/reconstruct.hpp"

namespace oakink::learn {

// Weights i / (count + 1), i = 1..count (FACTS.md section 4: N = 10, weights i / 11).
// \pre count >= 1
std::vector<double> interpolation_weights(int count);
// (1 - w) * source + w * target. \pre same size
std::vector<float> lerp_code(const std::vector<float>& source, const std::vector<float>& target, double w);

struct PathOptions {
  int count = 10;                   // intermediate shapes (source and target excluded)
  ReconstructOptions reconstruct;   // grid of each decoded shape; its threads: shapes decoded at once
  std::string cache_dir;            // empty: no cache
};

struct ShapePath {
  std::vector<double> weights;             // count weights in (0, 1)
  std::vector<std::vector<float>> codes;   // their codes
  std::vector<geom::Mesh> meshes;          // decoded shapes, metres, the category frame
  std::string key;                         // cache key (16 hex digits)
  bool from_cache = false;
  double seconds = 0;
};

// The path from source to target (codes of the model's latent space). With a cache dir, the
// meshes are stored under cache_dir/path-<key>/ keyed by the model's fingerprint, both codes,
// count and resolution, and a second call with the same inputs reads them back.
// Throws InvalidInputError for mismatched codes or count < 1, IOError when the cache cannot
// be written or holds a damaged entry.
// The cached path of that key under cache_dir (weights, meshes, key; no codes), without the
// model, or nullopt when there is none. Throws InvalidInputError for a key that is not 16
// hex digits, IOError for a damaged entry.
std::optional<ShapePath> read_cached_path(const std::string& cache_dir, const std::string& key);
ShapePath interpolation_path(const DeepSdf& model, const std::vector<float>& source,
                             const std::vector<float>& target, const PathOptions& options = {});

}  // namespace oakink::learn
