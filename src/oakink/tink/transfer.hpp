#pragma once
// Tink (paper Sec. 3.3): transfer of a source grasp to a target object of the same category.
//   1. implicit shape interpolation: learn::interpolation_path between the two latent codes;
//   2. explicit contact mapping: the source contact (points on the source surface with a hand
//      region and a contactness) carried shape to shape along the path to the target, by
//      rigid ICP then nearest neighbour between consecutive shapes (the paper) or nearest
//      neighbour only (the released code);
//   3. iterative pose refinement of the hand (pose 48, shape 10, translation 3), initialised
//      from the source grasp, for contact consistency (eq. 4), anatomy (eq. 5) and
//      interpenetration (eq. 6) against the target's signed distance, plus weak regularisers
//      to the source pose, solved by Levenberg-Marquardt with the hand layer's Jacobians.
// Everything is in metres in the category's canonical frame (the frame of the objects and of
// the hand parameters).
#include <cstdint>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/learn/interpolation.hpp"
#include "oakink/metrics/evaluator.hpp"

namespace oakink::tink {

// Version tag recorded in the provenance of every transferred interaction.
inline constexpr const char* kTinkVersion = "oakink.tink/1";

// ------------------------------------------------------------------ contact mapping

enum class MappingMethod {
  IcpNearest,   // rigid ICP of shape k onto shape k+1, then nearest neighbour (paper, default)
  NearestOnly,  // nearest neighbour between consecutive shapes (released code)
};
std::string mapping_method_name(MappingMethod m);         // "icp+nn", "nn"
MappingMethod parse_mapping_method(const std::string& s);  // throws InvalidInputError

struct MappingOptions {
  MappingMethod method = MappingMethod::IcpNearest;
  int icp_iterations = 30;
  int surface_samples = 4000;  // points sampled on each path shape for ICP / NN
  std::uint64_t seed = 0;
  int threads = 1;  // path steps prepared at once (the same mapping for any count)
};

// Contact points: on a surface (m), each with its hand region (0..16) and contactness (0, 1].
struct ContactPoints {
  geom::MatX3d points;
  std::vector<int> region;
  std::vector<double> contactness;
  // The hand anchor (0..31, of `region`) that each point pulls in the refinement: the anchor
  // that decided the point's contact on the source (ink::ContactMap::anchor). Empty, or -1 for
  // a point, means "the anchor of the region nearest the point at the initial hand".
  std::vector<int> anchor;
  int size() const { return int(region.size()); }
};

// The points of `map` (over `object`'s vertices) that are in contact.
ContactPoints contact_points(const geom::Mesh& object, const ink::ContactMap& map);

struct MappingReport {
  std::vector<double> icp_rms_mm;  // per step of the path (shape k -> k+1); empty for NearestOnly
  double seconds = 0;              // preparation (samples, ICP, BVHs) plus the mapping
  double prepare_seconds = 0;      // the shape-pair part alone (shared by every grasp of a pair)
  int steps = 0;                   // path.size() + 1
};

// The mapping along one fixed path, prepared once (surface samples, the rigid ICP transform
// of every step, closest-point trees of every shape) and applied to many contact sets: the
// grasps that share a source and a target object share all of it.
class ContactMapper {
 public:
  // \pre every mesh non-empty (InvalidInputError naming the one that is not)
  ContactMapper(const geom::Mesh& source_mesh, const std::vector<geom::Mesh>& path, const geom::Mesh& target_mesh,
                const MappingOptions& options = {});
  ~ContactMapper();
  ContactMapper(ContactMapper&&) noexcept;
  ContactMapper& operator=(ContactMapper&&) noexcept;
  // The mapped points on the target surface (order and size of `source`); adds the mapping
  // time to report->seconds when given (report is filled with the preparation's data).
  ContactPoints map(const ContactPoints& source, MappingReport* report = nullptr) const;
  const MappingReport& preparation() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Carries the source contact along source -> path[0] -> ... -> path[n-1] -> target.
// Result: the mapped contact points on the target surface (same order and size as `source`).
// \pre every mesh non-empty
ContactPoints map_contact(const ContactPoints& source, const geom::Mesh& source_mesh,
                          const std::vector<geom::Mesh>& path, const geom::Mesh& target_mesh,
                          const MappingOptions& options = {}, MappingReport* report = nullptr);

// ------------------------------------------------------------------ pose refinement

struct RefineOptions {
  int max_iterations = 150;
  double contact_weight = 1.0;       // eq. 4: anchors to mapped points, weighted by contactness
  double anatomy_weight = 0.3;       // eq. 5: joint-limit hinges (rad)
  double penetration_weight = 4.0;   // eq. 6: hand vertices inside the target (SDF, m)
  // Eq. 6 the other way: target surface samples inside the hand (depth along the nearest hand
  // vertex's normal, m), `object_samples` uniform samples of the target; 0: off (the paper).
  double object_penetration_weight = 0.0;
  int object_samples = 4000;
  double pose_prior_weight = 0.01;   // finger pose towards the source pose (rad)
  double shape_prior_weight = 0.05;  // betas towards the source betas
  double sdf_pitch_m = 0.002;        // dense SDF grid of the target
  double tolerance = 1e-7;           // relative energy decrease that stops the solver
  // Relative weight of the anchors outside the finger tips (Tink's code: tips 1, others 0.1).
  double non_tip_anchor_weight = 1.0;
  double translation_prior_weight = 0.0;  // translation towards the source (m)
  // Eq. 4 per anchor is |A - c|^2 with c the contactness-weighted centroid of its mapped
  // points; on a curved surface c lies under it. true: c is replaced by its closest point on
  // the target surface, so contact and penetration do not pull against each other
  // (docs/tink.md); false: the centroid itself (eq. 4 as written).
  bool centroids_on_surface = true;
  // Penalty continuation of eq. 6: the LM solve runs once per entry, the penetration weight
  // multiplied by it, each stage from where the last ended (up to max_iterations each; a
  // stage is skipped when nothing penetrates any more). {1}: one plain solve. The energies of
  // the report are at the weights above (multiplier 1).
  std::vector<double> penetration_continuation = {1.0};
  // The Adam baseline (refine_adam): Tink's solver (FACTS.md section 4).
  int adam_iterations = 1500;
  double adam_lr = 5e-4;
  int adam_patience = 50;      // ReduceLROnPlateau: halve the rate after this many steps ...
  double adam_factor = 0.5;    // ... without a relative improvement of 1e-4
};

struct RefineEnergy {
  double contact = 0, anatomy = 0, penetration = 0, regulariser = 0;
  double total() const { return contact + anatomy + penetration + regulariser; }
};

struct RefineReport {
  int iterations = 0;
  double seconds = 0;
  RefineEnergy before, after;
  double contact_error_mm_before = 0, contact_error_mm_after = 0;  // mean anchor-to-target distance
  double penetration_mm_before = 0, penetration_mm_after = 0;      // deepest hand vertex (SDF grid)
  std::string termination;  // why it stopped, one sentence
  std::string solver;       // "lm" or "adam"
  nlohmann::json to_json() const;
};

// The refinement against one target object: holds its SDF grid (nodes filled on first use and
// kept, so every grasp transferred onto the target shares them). Thread-safe queries.
class Refiner {
 public:
  // \pre target non-empty and closed, options valid (InvalidInputError otherwise); the layer
  // must outlive the refiner.
  Refiner(const hand::HandLayer& layer, const geom::Mesh& target, const RefineOptions& options = {});
  ~Refiner();
  Refiner(Refiner&&) noexcept;
  Refiner& operator=(Refiner&&) noexcept;

  // Levenberg-Marquardt from `init` (also the prior) towards the mapped contact.
  // \pre init.side == the layer's side; mapped non-empty with valid regions
  ink::HandParams refine(const ink::HandParams& init, const ContactPoints& mapped,
                         RefineReport* report = nullptr) const;
  // Levenberg-Marquardt from `start` with the object-in-hand term at `object_penetration_weight`
  // (whatever options.object_penetration_weight says) and eq. 6's weight times
  // `penetration_scale`, the regulariser's centre and the contact pairing at `init` as
  // refine(init, ...) has them: the selection's candidate for a transfer that sinks a thin
  // rim or handle into the hand. The report's energies are at the plain weights.
  // \pre as refine; start on init's side; weight >= 0, scale > 0; options.object_samples > 0
  // when the weight is
  ink::HandParams refine_from(const ink::HandParams& init, const ink::HandParams& start, const ContactPoints& mapped,
                              double object_penetration_weight, double penetration_scale = 1.0,
                              RefineReport* report = nullptr) const;
  // The same objective solved by Adam (gradient 2 J^T r), options.adam_* (the baseline).
  ink::HandParams refine_adam(const ink::HandParams& init, const ContactPoints& mapped,
                              RefineReport* report = nullptr) const;
  // The objective at `params` with `prior` as the regulariser's centre; contact error (mm)
  // and deepest penetration (mm) when asked.
  RefineEnergy energy(const ink::HandParams& params, const ink::HandParams& prior, const ContactPoints& mapped,
                      double* contact_error_mm = nullptr, double* penetration_mm = nullptr) const;
  // The target's signed distance (m, negative inside) as the refinement sees it: trilinear in
  // a grid of pitch options.sdf_pitch_m whose nodes are computed on first use (the hand only
  // ever visits a small part of the target's box).
  double signed_distance(const geom::Vec3& p) const;
  int sdf_nodes_computed() const;
  double build_seconds() const;  // time the refiner's construction took
  const RefineOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ------------------------------------------------------------------ transfer

// ------------------------------------------------------------------ selection

// Candidates ranked by the grasp metrics (issue 18), as the synthesis ranks its starts. With
// an evaluator of the target (the repository's metrics), the refined hand is measured; while
// it fails the filter, its fingers are closed by each of `squeeze_deg` in turn (the MCP, PIP
// and DIP bends of the four fingers by that angle, the thumb's three joints by half of it:
// the pose the LM ends at touches the surface, and the simulation's grip comes from the
// contact it resolves), each measured, and the best kept by metrics::candidate_score. A grasp
// that passes as refined is kept as it is, unless it is deeper than `object_term_deeper_cm`
// or has more intersection volume than `object_term_above_cm3`: a thin rim or handle passes
// between the hand's vertices, which eq. 6 does not see, or a wall a few mm thick holds the
// hand where its signed distance stops growing. Then (and when it fails the filter) the
// source hand is refined again with the object-in-hand term at `object_penetration_weight`
// and eq. 6's weight times `object_term_penetration_scale` (Refiner::refine_from; it needs the
// refiner and the mapped contact), measured, and kept if it scores better, unless it ends
// farther from the mapped contact (mean anchor distance) than the unrefined copy of the
// source hand: then it is no transfer of the grasp and not considered - except when the
// refined hand is deeper than the filter's limit, no grasp either. The squeezes start
// from the better of the two. Measured in docs/tink.md.
struct SelectOptions {
  std::vector<double> squeeze_deg = {1.0, 2.0};  // empty: the refined hand as it is
  double object_penetration_weight = 2.0;         // 0: no such candidate
  double object_term_above_cm3 = 0.62;            // OakInk-Shape's means (paper Tab. 3) ...
  double object_term_deeper_cm = 0.11;            // ... of volume and penetration
  double object_term_penetration_scale = 16.0;    // eq. 6's weight times this in that candidate
  metrics::FilterLimits filter;
};

// The fingers of `hand` closed by `degrees` (thumb by half), through the anatomy angles.
ink::HandParams squeeze_fingers(const hand::Anatomy& anatomy, const ink::HandParams& hand, double degrees);

struct Selection {
  ink::HandParams hand;            // the kept candidate
  metrics::GraspMetrics metrics;   // its metrics (evaluator's options)
  double squeeze_deg = 0;          // 0: the refined hand as it is
  bool object_term = false;        // the candidate refined again (object-in-hand term, eq. 6 weighted up)
  double object_term_contact_mm = -1;  // that candidate's contact error (mm); -1: not tried
  int candidates_measured = 0;
  double seconds = 0;              // metrics included
};
// What the object-in-hand candidate is refined with: the transfer's refiner, the hand it was
// refined from (the source grasp) and the mapped contact.
struct Rerefine {
  const Refiner& refiner;
  const ink::HandParams& init;
  const ContactPoints& mapped;
};
// The selection of SelectOptions on a refined hand, with the target's evaluator; without
// `again`, no object-in-hand candidate.
Selection select_by_metrics(const hand::HandLayer& layer, const ink::HandParams& refined,
                            const metrics::GraspEvaluator& evaluator, const SelectOptions& options = {},
                            const Rerefine* again = nullptr);

struct TransferOptions {
  learn::PathOptions path;   // count 10, resolution, cache dir
  MappingOptions mapping;
  RefineOptions refine;
  ink::ContactOptions contact;  // how the source contact is computed (paper by default)
  SelectOptions select;         // used when transfer() is given an evaluator
  nlohmann::json to_json() const;  // recorded in the provenance settings
};

struct TransferResult {
  ink::Interaction interaction;  // provenance Transferred (source id, kTinkVersion, settings)
  ContactPoints mapped;          // the contact mapped onto the target
  MappingReport mapping;
  RefineReport refine;
  double path_seconds = 0, total_seconds = 0;
  bool path_from_cache = false;
  std::optional<Selection> selection;  // with an evaluator: the kept candidate and its metrics
};

// Transfers `source` (a grasp on source_mesh) to target_mesh. Codes are the two objects'
// latent codes in `model` (trained code or learn::DeepSdf::fit_code). The new interaction's
// id is `target_interaction_id`, its object `target_object_id`, its intent and side those
// of the source. Throws InvalidInputError for mismatched inputs or a source with no contact.
// `evaluator`: the target's (the repository's metrics), for the selection of options.select.
TransferResult transfer(const ink::HandLayers& layers, const learn::DeepSdf& model, const ink::Interaction& source,
                        const geom::Mesh& source_mesh, const std::vector<float>& source_code,
                        const geom::Mesh& target_mesh, const std::vector<float>& target_code,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options = {}, const metrics::GraspEvaluator* evaluator = nullptr);

// The same with the intermediate shapes given (e.g. analytic shapes, or a path decoded and
// cached elsewhere): no DeepSdf is needed. path_seconds stays 0. Empty path meshes (a code that
// decodes to nothing) are skipped and counted in the provenance settings.
TransferResult transfer(const ink::HandLayers& layers, const ink::Interaction& source, const geom::Mesh& source_mesh,
                        const std::vector<geom::Mesh>& path, const geom::Mesh& target_mesh,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options = {}, const metrics::GraspEvaluator* evaluator = nullptr);

// The pair prepared once for every grasp that shares it (the batch): `mapper` built on the
// source mesh, the path's non-empty shapes and the target mesh; `refiner` on the target for
// the source's hand side; `empty_path_shapes` the decoded shapes that were dropped.
// `evaluator` (the target's, optional): the selection of options.select.
TransferResult transfer(const ink::HandLayers& layers, const ink::Interaction& source, const geom::Mesh& source_mesh,
                        const ContactMapper& mapper, const Refiner& refiner, int empty_path_shapes,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options = {}, const metrics::GraspEvaluator* evaluator = nullptr);

// The path's non-empty shapes (a code may decode to nothing); `empty` counts the others.
std::vector<geom::Mesh> nonempty_shapes(const std::vector<geom::Mesh>& path, int* empty = nullptr);

// Records the path a transfer used (key, cache hit, model fingerprint, time) in its provenance.
void record_path(TransferResult& result, const learn::ShapePath& path, const learn::DeepSdf& model,
                 double path_seconds);

}  // namespace oakink::tink
