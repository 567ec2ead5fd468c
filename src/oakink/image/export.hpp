#pragma once
// An OakInk-Image style dataset rendered from a repository's grasps (issue 14, section 1):
// the capture simulator's sequences (annotate/simulate.hpp: the hand approaching, closing
// on and lifting the object, seen by the four cameras of the rig (pinhole here, so that K
// describes the projection exactly, and at 0.55 of its distance) rendered as 848 x 480 colour pictures, with masks,
// depth and the annotation layout of layout.hpp:
//   image/stream_release_v2/<seq_id>/<timestamp>/<camera>_<frame>.png   colour (RGB)
//   image/stream_mask/<seq_id>/<timestamp>/<camera>_<frame>.png        0 background / desk,
//                                                                      128 object, 255 hand
//                                                                      (sbj_flag 0), 192 a
//                                                                      handover's receiver
//   image/stream_depth/<seq_id>/<timestamp>/<camera>_<frame>.png       uint16 depth, mm (0 empty)
//   image/anno/..., image/anno_json/<stem>.json                        annotate::write_image_anno
//   image/obj/<object>.obj + obj/meta.json                             {"<object>": {"category", "repo_object_id"}}
//   export.json                                                        what was exported, from which grasps
//   capture/                                                           with `capture`: the simulator's lab
//                                                                      inputs of the same sequences
//                                                                      (`oakink annotate fit --capture`)
// seq_id = <object>_<intent code>_<subject>, and <object>_0004_<giver>_<receiver> for a
// handover (annotate::animate_handover: two hands in every picture, an annotation per hand
// with sbj_flag 0 for the giver and 1 for the receiver); <object> is the repository's object id with
// every character outside [A-Za-z0-9-] replaced by '-' (an underscore would split the id).
// Appearance varies per sequence, seeded: the wall and desk colours, a vertical gradient of
// the wall, the skin tone, ambient and diffuse light and a light tint, and camera noise.
// Resumable: a sample whose JSON twin is whole is kept; the twin is written last, so a
// killed export redoes only the samples it had not finished.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "oakink/annotate/simulate.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::image {

struct ExportOptions {
  int views = 4;                                // cameras 0 .. views - 1 of the rig (1-4)
  int frames = 30;                              // per sequence (at least 3)
  int subjects = 12;                            // subject ids cycle through 0001 .. this
  std::uint64_t seed = 1;
  int threads = 0;                              // 0: all cores
  bool capture = false;                         // also the lab inputs under capture/
  std::string timestamp = "2026-12-24-00-00-00";  // of every sequence
};

struct ExportReport {
  int sequences = 0;        // seq ids (a handover is one, with two hands)
  int handovers = 0;        // of them handovers
  int samples = 0;          // images (sequence x frame x view)
  int annotations = 0;      // hand annotations (two per image of a handover)
  int written = 0;          // samples rendered by this run
  int kept = 0;             // samples found whole and kept (resume)
  double seconds = 0;       // wall time of the rendering
  std::uint64_t bytes = 0;  // size of image/ after the export
  std::vector<std::string> sequence_ids;
};

// The exported object id of a repository object id (see above).
std::string export_object_id(const std::string& repo_object_id);

// Renders `grasps` (annotate::grasps_for_simulation) and `handovers`
// (annotate::handovers_for_simulation) into `root`; subjects are given as above (a handover's
// giver and receiver are two different subjects). `progress(done, total)` is called from
// worker threads after each frame with the images done. \pre layer is a right hand
// \throws InvalidInputError for bad options or a left hand, IOError when a file cannot be written
ExportReport export_dataset(const hand::HandLayer& layer, std::vector<annotate::SimGrasp> grasps,
                            std::vector<annotate::SimHandover> handovers, const std::string& root,
                            const ExportOptions& options, const std::function<void(int, int)>& progress = {});

}  // namespace oakink::image
