#pragma once
// Predictions of the image benchmarks (docs/image.md, "Evaluators"), per test sample of a
// split, in the camera frame, metres. Three forms:
//   - JSON: {"<sample stem>": {"joints": 21 x 3, "verts": V x 3, "corners": 8 x 3}, ...};
//   - .npz: "joints" (N, 21, 3), optional "verts" (N, V, 3) and "corners" (N, 8, 3), float32
//     or float64, row i = the i-th sample of the split's test list (seq_test.json), N = its
//     length (77,000 samples with vertices are 180 M numbers: too many for JSON);
//   - a folder in the annotation layout (anno/hand_j, anno/hand_v of the same stems, or
//     their JSON twins), e.g. `oakink annotate fit`'s oakink_image/ folder, or the root of a
//     fit of many sequences (<sequence>/oakink_image/anno): a multi-view fit scored as a
//     prediction.
// Every value is checked when it is read: a missing sample, a wrong shape or a value that
// is not finite is one sentence naming the sample and the field.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "oakink/core/npy.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/image/metrics.hpp"

namespace oakink::image {

struct Prediction {
  Joints21 joints = Joints21::Zero();
  std::optional<Points> verts;
  std::optional<Corners8> corners;
};

class Predictions {
 public:
  // `samples`: the split's test list (the row order of an .npz). \throws IOError for a file
  // that cannot be read, InvalidInputError for one of the wrong form
  Predictions(const std::string& path, const std::vector<SampleKey>& samples);
  ~Predictions();
  Predictions(Predictions&&) noexcept;
  Predictions& operator=(Predictions&&) noexcept;

  const std::string& path() const { return path_; }
  std::string form() const;  // "json", "npz" or "annotation folder"
  // The prediction of samples[index]; verts / corners only where the source has them (an
  // annotation folder has no corners). \throws InvalidInputError naming the sample
  Prediction get(std::size_t index, const SampleKey& key) const;

 private:
  struct Source;
  std::string path_;
  std::unique_ptr<Source> source_;
};

}  // namespace oakink::image
