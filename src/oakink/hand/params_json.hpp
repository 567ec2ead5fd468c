#pragma once
// Hand parameter sets as JSON (the `--params P.json` files of the command line) and hand
// model specifications (`--model`), shared by every command that poses a hand.
//
// A file holds one object or a list of objects:
//   {"pose": 48} (axis-angle, root first) | {"quat": 64} (w, x, y, z per joint)
//   | {"pca": N, "root": 3};
//   "flat_hand_mean" (default true) applies to pose and pca; "shape": #S (default zeros),
//   "tsl": 3 (m, default zeros). Nested arrays (16 x 3) are flattened.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "oakink/hand/layer.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::hand {

struct LoadOptions;  // model_io.hpp

struct HandParams {
  Pose48 pose = Pose48::Zero();  // full axis-angle, the mean already added
  Eigen::VectorXd shape;         // #S
  Eigen::Vector3d tsl = Eigen::Vector3d::Zero();
};

// One parameter set; `index` names it in errors ("params[3]: pose has 47 values, expected 48.").
// Throws InvalidInputError.
HandParams parse_hand_params(const HandModel& model, const nlohmann::json& entry, std::size_t index = 0);
// All sets of a JSON file (a list, or a single object). Throws IOError (unreadable, not JSON)
// and InvalidInputError (bad entry, empty list).
std::vector<HandParams> read_hand_params(const HandModel& model, const std::string& path);
// Sets [begin, begin + n) as the row-major arrays HandLayer::forward_many takes: poses n x 48,
// shapes n x S, tsls n x 3 (resized). \pre every set's shape has S values.
void pack_hand_params(const std::vector<HandParams>& sets, std::size_t begin, std::size_t n, int S,
                      std::vector<double>& poses, std::vector<double>& shapes, std::vector<double>& tsls);

// "open" / "open-right" / "open-left": the embedded open hand; anything else is a model file
// (MANO pickle or .oakhand) read with load_model. Throws IOError when the file is missing.
// `options` apply to a model file (e.g. LoadOptions::left_shapedirs).
HandModel model_from_spec(const std::string& spec);
HandModel model_from_spec(const std::string& spec, const LoadOptions& options);

}  // namespace oakink::hand
