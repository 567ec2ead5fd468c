#include "oakink/image/splits.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/geom/bvh.hpp"

namespace fs = std::filesystem;

namespace oakink::image {
namespace {

// A draw that depends on the seed and a name only (not on the order samples are listed in).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
std::uint64_t draw(std::uint64_t seed, const std::string& name) {
  std::uint64_t h = mix(seed);
  for (unsigned char c : name) h = mix(h ^ c);
  return h;
}

// The names in a seeded order (sorted, then ordered by their draw).
std::vector<std::string> shuffled(std::set<std::string> names, std::uint64_t seed) {
  std::vector<std::string> v(names.begin(), names.end());
  std::stable_sort(v.begin(), v.end(), [&](const std::string& a, const std::string& b) { return draw(seed, a) < draw(seed, b); });
  return v;
}

SampleKey key_of_stem(const std::string& stem) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = stem.find("__", start);
    parts.push_back(stem.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + 2;
  }
  if (parts.size() != 5)
    throw InvalidInputError("annotation file stem '" + stem + "' is not <seq_id>__<timestamp>__<subject>__<frame>__<camera>");
  try {
    return SampleKey::from_json(nlohmann::json::array({parts[0] + "/" + parts[1], std::stoi(parts[2]), std::stoi(parts[3]),
                                                       std::stoi(parts[4])}),
                                "annotation file " + stem);
  } catch (const std::logic_error&) {
    throw InvalidInputError("annotation file stem '" + stem + "': subject, frame and camera must be integers");
  }
}

}  // namespace

nlohmann::json Split::to_json() const {
  return {{"protocol", protocol},
          {"train", train.size()},
          {"val", val.size()},
          {"test", test.size()},
          {"dropped_outside_image", dropped_outside_image},
          {"dropped_overlap", dropped_overlap},
          {"dropped_far", dropped_far}};
}

std::vector<SampleKey> list_samples(const Dataset& data) {
  // The pickles of anno/hand_j and the twins of anno_json.
  std::set<std::string> stems;
  for (const auto& [folder, ext] : {std::pair<const char*, const char*>{"anno/hand_j", ".pkl"}, {"anno_json", ".json"}}) {
    const fs::path dir = fs::path(data.image_root()) / folder;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().extension() == ext) stems.insert(e.path().stem().string());
  }
  if (stems.empty())
    throw IOError(data.image_root() + " has no hand annotations (anno/hand_j/*.pkl or anno_json/*.json)");
  std::vector<SampleKey> out;
  for (const std::string& s : stems) out.push_back(key_of_stem(s));
  return out;
}

namespace {
// The centred object meshes' trees, built once per object.
class ObjectTrees {
 public:
  explicit ObjectTrees(const Dataset& d) : data_(d) {}
  double distance(const SampleKey& k) {
    const std::string id = SequenceId::parse(k.seq_id()).object;
    auto it = trees_.find(id);
    if (it == trees_.end()) {
      geom::Mesh centred = data_.object_mesh(id);
      const Eigen::RowVector3d centre = 0.5 * (centred.V.colwise().minCoeff() + centred.V.colwise().maxCoeff());
      centred.V.rowwise() -= centre;
      it = trees_.emplace(id, std::make_unique<geom::Bvh>(centred)).first;
    }
    const Eigen::Matrix4d T = data_.object_transform(k);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = T.topRightCorner<3, 1>();
    const Points v = data_.hand_verts(k);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < v.rows(); ++i) {
      const Eigen::Vector3d q = R.transpose() * (v.row(i).transpose() - t);  // into the centred object frame
      const auto cp = it->second->closest_point(q, best);
      if (cp.face >= 0) best = std::min(best, cp.distance);
    }
    return best;
  }

 private:
  const Dataset& data_;
  std::map<std::string, std::unique_ptr<geom::Bvh>> trees_;
};
}  // namespace

double hand_object_distance(const Dataset& data, const SampleKey& k) { return ObjectTrees(data).distance(k); }

Split make_split(const Dataset& data, const std::string& protocol, const SplitOptions& o) {
  split_folder(protocol);  // validates the name
  Split s;
  s.protocol = protocol;
  std::vector<SampleKey> all;
  for (const SampleKey& k : list_samples(data)) {
    const auto in = joints_in_image(data.hand_joints(k), data.intrinsics(k));
    if (std::count(in.begin(), in.end(), true) < o.min_joints_in_image) {
      ++s.dropped_outside_image;
      continue;
    }
    all.push_back(k);
  }
  if (all.empty()) throw InvalidInputError("the dataset has no sample with enough joints inside the image to split");
  enum Part { Train, Val, Test, Drop };
  std::vector<Part> part(all.size(), Train);
  if (protocol == "SP0" || protocol == "SP0-HO") {
    std::map<std::string, std::set<int>> cameras;
    for (const SampleKey& k : all) cameras[k.seq_ts].insert(k.camera);
    std::map<std::string, int> test_camera;
    for (const auto& [seq, cams] : cameras) {
      const std::vector<int> c(cams.begin(), cams.end());
      test_camera[seq] = c[draw(o.seed, seq) % c.size()];
    }
    for (std::size_t i = 0; i < all.size(); ++i) {
      const SampleKey& k = all[i];
      if (k.camera == test_camera[k.seq_ts])
        part[i] = Test;
      else if (draw(o.seed ^ 0x5a17ULL, k.seq_ts + "#" + std::to_string(k.camera)) % 15 == 0)
        part[i] = Val;
    }
  } else if (protocol == "SP1") {
    std::set<std::string> subjects;
    for (const SampleKey& k : all) {
      const SequenceId q = SequenceId::parse(k.seq_id());
      subjects.insert(q.subject);
      if (!q.receiver.empty()) subjects.insert(q.receiver);
    }
    const std::vector<std::string> order = shuffled(subjects, o.seed);
    const int S = int(order.size());
    const int n_test = std::max(1, int(std::lround(S * 5.0 / 12.0)));
    const int n_val = S >= 3 ? std::max(1, int(std::lround(S / 12.0))) : 0;
    if (n_test >= S) throw InvalidInputError("SP1 needs at least two subjects; the dataset has " + std::to_string(S));
    std::map<std::string, Part> of;
    for (int i = 0; i < S; ++i) of[order[std::size_t(i)]] = i < n_test ? Test : i < n_test + n_val ? Val : Train;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const SequenceId q = SequenceId::parse(all[i].seq_id());
      const Part a = of[q.subject], b = q.receiver.empty() ? a : of[q.receiver];
      part[i] = a == b ? a : Drop;
    }
  } else {  // SP2
    std::set<std::string> objects;
    for (const SampleKey& k : all) objects.insert(SequenceId::parse(k.seq_id()).object);
    const std::vector<std::string> order = shuffled(objects, o.seed);
    const int N = int(order.size());
    const int n_test = std::max(1, int(std::lround(0.25 * N)));
    const int rest = N - n_test;
    const int n_val = rest >= 2 ? std::max(1, int(std::lround(0.05 * rest))) : 0;
    if (rest < 1) throw InvalidInputError("SP2 needs at least two objects; the dataset has " + std::to_string(N));
    std::map<std::string, Part> of;
    for (int i = 0; i < N; ++i) of[order[std::size_t(i)]] = i < n_test ? Test : i < n_test + n_val ? Val : Train;
    for (std::size_t i = 0; i < all.size(); ++i) part[i] = of[SequenceId::parse(all[i].seq_id()).object];
  }
  ObjectTrees trees(data);
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (part[i] == Drop) {
      ++s.dropped_overlap;
      continue;
    }
    if (protocol == "SP0-HO" && trees.distance(all[i]) > o.hand_object_distance_m) {
      ++s.dropped_far;
      continue;
    }
    (part[i] == Test ? s.test : part[i] == Val ? s.val : s.train).push_back(all[i]);
  }
  if (s.test.empty() || s.train.empty())
    throw InvalidInputError(protocol + " leaves no " + std::string(s.test.empty() ? "test" : "train") +
                            " samples on this dataset (" + std::to_string(all.size()) + " samples, " +
                            std::to_string(s.dropped_overlap) + " dropped across subject parts, " +
                            std::to_string(s.dropped_far) + " with the hand far from the object); try another seed");
  return s;
}

void write_split(const Dataset& data, const Split& s) {
  auto list = [](const std::vector<SampleKey>& a, const std::vector<SampleKey>* b = nullptr) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& k : a) j.push_back(k.to_json());
    if (b)
      for (const auto& k : *b) j.push_back(k.to_json());
    return j.dump() + "\n";
  };
  const std::string folder = split_folder(s.protocol);
  const fs::path split = fs::path(data.image_root()) / "anno" / "split" / folder;
  const fs::path tv = fs::path(data.image_root()) / "anno" / "split_train_val" / folder;
  std::error_code ec;
  fs::create_directories(split, ec);
  fs::create_directories(tv, ec);
  if (ec) throw IOError("cannot create " + split.string() + " (" + ec.message() + ")");
  write_file_atomic((split / "seq_train.json").string(), list(s.train, &s.val));
  write_file_atomic((split / "seq_test.json").string(), list(s.test));
  write_file_atomic((tv / "example_split_train.json").string(), list(s.train));
  write_file_atomic((tv / "example_split_val.json").string(), list(s.val));
}

}  // namespace oakink::image
