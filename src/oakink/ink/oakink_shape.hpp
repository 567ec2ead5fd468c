#pragma once
// The released OakInk-Shape layout (FACTS.md section 6), read and written:
//   <root>/<category>/<object_id>/<grasp_id>/hand_param.pkl          a recorded grasp
//   <root>/<category>/<object_id>/<grasp_id>/source.txt              its recording
//   <root>/<category>/<object_id>/<grasp_id>/<target_id>/hand_param.pkl  transferred to target
// hand_param.pkl = {"pose": 48 axis-angle, "shape": 10, "tsl": 3} (right hand, object's
// canonical frame, flat hand mean). source.txt = "<stage>/<object>_<intent id>_<subject>/
// <timestamp>..."; handover (intent 0004) subjects are "giver_receiver", and the receiver's
// grasp carries "_alt" in its source. Pickles are read with the safe reader of
// oakink::hand::pickle (any numeric dtype) and written with its Writer (protocol 3).
#include <string>
#include <string_view>
#include <vector>

#include "oakink/core/md5.hpp"
#include "oakink/ink/interaction.hpp"

namespace oakink::ink {

// What source.txt says about a recorded grasp.
struct SourceSequence {
  std::string stage;         // e.g. "pass1"
  std::string object_id;     // the recorded (real) object
  std::string intent_id;     // "0001" .. "0004"
  std::string subject;       // "0003", or "0003_0004" (giver_receiver) for handovers
  std::string timestamp;     // e.g. "2021-10-09-15-20-32"
  bool alt = false;          // "_alt" present: the second subject's grasp (the receiver)
  // The subject who made this grasp (for handovers, giver or receiver by `alt`).
  std::string grasp_subject() const;
};
// Parses source.txt's text (as the OakInk toolkit does); throws InvalidInputError quoting it.
SourceSequence parse_source(std::string_view text);

// OakInk-Shape split of an object: md5(object id) mod 10 < 8 "train", 8 "val", 9 "test".
std::string shape_split(std::string_view object_id);

struct ImportReport {
  int recorded = 0;          // grasps read from <grasp_id>/hand_param.pkl
  int transferred = 0;       // grasps read from <grasp_id>/<target>/hand_param.pkl
  int handover_pairs = 0;    // pairs found among the imported handovers
  std::vector<std::string> skipped;  // folders with no hand_param.pkl, one line each
  std::string summary() const;
};

// Reads a folder in the OakInk-Shape layout (the oakink_shape_v2 folder itself, or a folder
// holding it) into interactions sorted by id. id = the grasp folder relative to the root
// ("mug/A16013/0ab3c5f6d1" or ".../<target_id>"); recorded grasps get provenance Imported
// (path, source sequence), transferred ones Transferred from the recorded grasp's id.
// Throws IOError naming the file for a missing root, an unreadable pickle or source.txt,
// or a pickle whose keys or sizes are wrong.
std::vector<Interaction> import_oakink_shape(const std::string& path, ImportReport* report = nullptr);

struct ExportOptions {
  bool float64 = false;  // write <f8 arrays; default <f4 as the release does (manotorch is float32)
};

// Writes interactions into `root` in the same layout (root is created). Needs category,
// object id and grasp id (derived from the id's md5 when empty) and, for transferred ones,
// the source object (from the source sequence). Interactions without a source sequence get
// "oakink/<object>_<intent id>_<subject or 0000>/0000-00-00-00-00-00" (with "_alt" for
// receivers). Only right hands exist in the layout: a left hand is an InvalidInputError.
// Two interactions mapping to the same file are a ConsistencyError naming both ids.
void export_oakink_shape(const std::string& root, const std::vector<Interaction>& interactions,
                         const ExportOptions& options = {});

}  // namespace oakink::ink
