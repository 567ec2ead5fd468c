#pragma once
// The benchmark splits of OakInk-Image by the paper's rules (docs/datasets.md of the release,
// ../shared/reference/ANNOTATION.md section 4), deterministic from a seed:
// - SP0: per sequence (seq_id/timestamp) one camera drawn at random goes to test (the paper's
//   70 / 5 / 25: of the other cameras' samples, a fifteenth of the (sequence, camera) groups
//   goes to val);
// - SP1: by subject: 5 / 12 of the subjects (at least one) to test, 1 / 12 (at least one when
//   there are three or more) to val; a sequence whose two subjects (a handover's giver and
//   receiver) fall into different parts is dropped;
// - SP2: by object: 25 % of the objects (at least one) to test, 5 % of the rest (at least one
//   when two or more remain) to val;
// - SP0-HO: SP0 without the samples whose hand is farther than 5 mm from the object (the
//   smallest distance of a hand vertex to the object's surface under T_c_o).
// Single-view splits leave out samples with fewer than half the joints (11 of 21) inside the
// image. Files as the release has them: anno/split/<folder>/seq_{train,test}.json (train =
// train + val) and anno/split_train_val/<folder>/example_split_{train,val}.json.
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/image/layout.hpp"

namespace oakink::image {

struct SplitOptions {
  std::uint64_t seed = 0;
  double hand_object_distance_m = 0.005;  // SP0-HO
  int min_joints_in_image = 11;           // of 21
};

struct Split {
  std::string protocol;
  std::vector<SampleKey> train, val, test;
  long dropped_outside_image = 0;  // fewer joints inside the image than the options ask
  long dropped_overlap = 0;        // SP1: a sequence's subjects in two parts
  long dropped_far = 0;            // SP0-HO: hand farther than the distance from the object
  nlohmann::json to_json() const;  // the counts, per part and dropped
};

// Every annotated sample of the dataset (the stems of anno/hand_j), sorted.
std::vector<SampleKey> list_samples(const Dataset& data);
// \throws InvalidInputError for an unknown protocol or a dataset without samples
Split make_split(const Dataset& data, const std::string& protocol, const SplitOptions& options = {});
// Writes the split's files into the dataset (atomically each).
void write_split(const Dataset& data, const Split& split);
// The smallest distance (m) of the hand's vertices to the object's surface, both in the camera
// frame (the object centred on its box, then T_c_o, as the toolkit's loader does).
double hand_object_distance(const Dataset& data, const SampleKey& k);

}  // namespace oakink::image
