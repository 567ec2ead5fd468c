#pragma once
// Part labels for a new mesh of a category by label transfer (issue 18, part 3): a user's scan
// arrives without parts, so intents cannot target a handle. The category's labelled objects
// (e.g. the procedural library's, each with per-vertex part labels) carry their labels to the
// new mesh along the learned shape path, exactly as Tink carries contact (paper Sec. 3.3):
//   1. the target's latent code by fitting it to SDF samples of the target (category
//      normalisation of the model), unless given;
//   2. per source: learn::interpolation_path source -> target, then ContactMapper carries
//      area-uniform labelled surface samples of the source onto the target surface;
//   3. per source and target vertex: distance-weighted k-NN vote of the mapped samples,
//      normalised to a distribution, scaled by how well the mapped samples cover the vertex;
//   4. votes summed over sources (weighted by latent distance to the target), arg max;
//   5. smoothing on the target mesh: a few rounds of majority vote over vertex neighbours,
//      then islands (connected pieces of one label other than its largest) smaller than a
//      fraction of the mesh are merged into their surroundings.
// Parts are matched across sources by name; the result carries the names and phrases of the
// parts that received vertices. Everything is in metres in the category's canonical frame.
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/learn/deepsdf.hpp"
#include "oakink/learn/interpolation.hpp"
#include "oakink/oak/object.hpp"
#include "oakink/tink/transfer.hpp"

namespace oakink::tink {

// A part as label transfer sees it: name (the key that matches parts across sources) and its
// canonical phrases.
struct PartLabel {
  std::string name;
  std::vector<std::string> phrases;
};

// One labelled object of the category.
struct LabelledSource {
  std::string id;                  // for the report
  geom::Mesh mesh;                 // metres, category frame; non-empty
  std::vector<int> labels;         // #V: index into `parts`, or -1 (vertex of no part)
  std::vector<PartLabel> parts;    // >= 1; names unique within the source
  std::vector<float> code;         // its latent code in the model (trained or fitted)
};

// A source from an Oak object (mesh.labels, or the parts' vertex sets when labels are absent).
LabelledSource labelled_source(const oak::Object& object, std::vector<float> code);

struct LabelTransferOptions {
  // Target code: fit_code on `fit_samples` SDF samples of the target (unless a code is given
  // to transfer_labels).
  learn::FitOptions fit;                 // iterations 400, 8000 samples per iteration
  int fit_samples = 30000;               // SDF samples of the target (>= 1)
  std::uint64_t fit_seed = 1;            // seed of those samples
  learn::PathOptions path;               // 10 intermediate shapes, resolution 64, no cache
  MappingOptions mapping;                // ICP + nearest neighbour (the paper's mapping)
  int source_samples = 6000;             // labelled surface samples per source (>= 1)
  std::uint64_t sample_seed = 0;
  int vote_neighbours = 8;               // k of the k-NN vote (>= 1)
  // Vote weight of a mapped sample at distance d: 1 / (d^2 + h^2); h = vote_softening_m, or
  // when 0 the mean spacing of the mapped samples sqrt(area / source_samples).
  double vote_softening_m = 0;
  // Coverage of a target vertex by one source: exp(-(d_nearest / r)^2) with r this many
  // times the sample spacing (a region no mapped sample reached gets little say from it).
  double coverage_radius_spacings = 4.0;
  // Source weights: exp(-|z_s - z_t|^2 / (2 m^2)), m the median of those latent distances
  // over the sources (nearer shapes vote more); false: every source weighs 1.
  bool weight_by_latent_distance = true;
  int smoothing_iterations = 3;          // rounds of neighbourhood majority vote (>= 0)
  // A connected piece of one label that is not the label's largest piece and has fewer
  // vertices than this fraction of the mesh is merged into its neighbours; 0: keep all.
  double min_island_fraction = 0.01;
};

struct SourceLabelReport {
  std::string id;
  double weight = 0;           // its weight in the vote
  double latent_distance = 0;  // |z_s - z_t|
  int path_shapes = 0;         // non-empty intermediate shapes used
  int empty_path_shapes = 0;   // intermediate shapes that decoded to nothing (skipped)
  bool path_from_cache = false;
  double icp_rms_mm_max = 0;   // worst ICP residual along its path (0 for nearest-only)
  // Fraction of the target's vertices where this source's own vote (arg max) equals the final
  // label (vertices it did not reach count as disagreement).
  double agreement = 0;
  double seconds = 0;          // path + mapping + vote
};

struct LabelTransferReport {
  bool code_fitted = false;    // false when the code was given
  double fit_loss = 0;         // final clamped L1 of the fit (normalised units)
  double fit_seconds = 0;
  std::vector<SourceLabelReport> sources;
  int unvoted_vertices = 0;    // vertices no source reached before smoothing
  int smoothing_changes = 0;   // vertices relabelled by the majority rounds
  int islands_removed = 0;
  int island_vertices = 0;     // vertices relabelled by island removal
  double seconds = 0;          // everything
  std::string summary() const; // several lines, readable
};

struct LabelTransferResult {
  std::vector<int> labels;        // #V of the target: index into `parts` (never -1 unless no vote at all)
  std::vector<PartLabel> parts;   // the parts that received vertices, in the sources' order
  std::vector<float> target_code; // the code used for the target
  LabelTransferReport report;
};

// Labels `target` (metres, category frame, closed when its code must be fitted) from
// `sources`. target_code: the target's code in `model`, or empty to fit it.
// Throws InvalidInputError for no source, an empty or non-closed target (when fitting), a
// source with an empty mesh, labels not one per vertex or outside its parts, no parts, a
// part without a name, duplicate part names, a code of the wrong size, or options out of range.
LabelTransferResult transfer_labels(const learn::DeepSdf& model, const std::vector<LabelledSource>& sources,
                                    const geom::Mesh& target, const LabelTransferOptions& options = {},
                                    const std::vector<float>& target_code = {});

// The smoothing step alone (step 5 above) on labels over `mesh`'s vertices (-1: unlabelled,
// filled from neighbours). Returns the number of vertices changed; islands_removed counts the
// pieces merged. \pre labels.size() == #V
int smooth_labels(const geom::Mesh& mesh, std::vector<int>& labels, int iterations, double min_island_fraction,
                  int* islands_removed = nullptr, int* island_vertices = nullptr);

// Per-part intersection over union of two labellings of the same vertices, parts matched by
// name (a part missing from one side has IoU 0). Result: one entry per reference part, in its
// order, then the predicted parts the reference lacks.
struct PartIou {
  std::string name;
  int reference_vertices = 0, predicted_vertices = 0, intersection = 0;
  double iou = 0;
};
std::vector<PartIou> part_iou(const std::vector<int>& predicted, const std::vector<PartLabel>& predicted_parts,
                              const std::vector<int>& reference, const std::vector<PartLabel>& reference_parts);
// Mean IoU over the reference parts (those with at least one reference vertex).
double mean_iou(const std::vector<PartIou>& ious);

// The parts as Oak parts (names, phrases, vertex sets from the labels) for an oak::Object.
std::vector<oak::Part> to_oak_parts(const LabelTransferResult& result);

}  // namespace oakink::tink
