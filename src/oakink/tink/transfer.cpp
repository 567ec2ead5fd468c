// The Tink pipeline: interpolation path, source contact, contact mapping, pose refinement, and
// the transferred interaction with its provenance.
#include "oakink/tink/transfer.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

#include "oakink/core/errors.hpp"

namespace oakink::tink {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string mapping_method_name(MappingMethod m) { return m == MappingMethod::IcpNearest ? "icp+nn" : "nn"; }

MappingMethod parse_mapping_method(const std::string& s) {
  if (s == "icp+nn" || s == "icp") return MappingMethod::IcpNearest;
  if (s == "nn") return MappingMethod::NearestOnly;
  throw InvalidInputError("unknown contact mapping method '" + s + "' (icp+nn or nn)");
}

nlohmann::json TransferOptions::to_json() const {
  const auto& r = refine;
  const auto& c = contact;
  return {{"path",
           {{"count", path.count},
            {"resolution", path.reconstruct.resolution},
            {"coarse_step", path.reconstruct.coarse_step}}},
          {"mapping",
           {{"method", mapping_method_name(mapping.method)},
            {"icp_iterations", mapping.icp_iterations},
            {"surface_samples", mapping.surface_samples},
            {"seed", mapping.seed}}},
          {"refine",
           {{"max_iterations", r.max_iterations},
            {"contact_weight", r.contact_weight},
            {"anatomy_weight", r.anatomy_weight},
            {"penetration_weight", r.penetration_weight},
            {"penetration_continuation", r.penetration_continuation},
            {"object_penetration_weight", r.object_penetration_weight},
            {"object_samples", r.object_samples},
            {"pose_prior_weight", r.pose_prior_weight},
            {"shape_prior_weight", r.shape_prior_weight},
            {"translation_prior_weight", r.translation_prior_weight},
            {"non_tip_anchor_weight", r.non_tip_anchor_weight},
            {"centroids_on_surface", r.centroids_on_surface},
            {"sdf_pitch_m", r.sdf_pitch_m},
            {"tolerance", r.tolerance}}},
          {"select",
           {{"squeeze_deg", select.squeeze_deg},
            {"object_penetration_weight", select.object_penetration_weight},
            {"object_term_above_cm3", select.object_term_above_cm3},
            {"object_term_deeper_cm", select.object_term_deeper_cm},
            {"object_term_penetration_scale", select.object_term_penetration_scale},
            {"filter_max_penetration_cm", select.filter.max_penetration_cm},
            {"filter_max_displacement_cm", select.filter.max_displacement_cm}}},
          {"contact",
           c.method == ink::ContactMethod::Paper
               ? nlohmann::json{{"method", "paper"},
                                {"anchor_radius_m", c.anchor_radius_m},
                                {"relative_to_closest", c.relative_to_closest}}
               : nlohmann::json{{"method", "tink"},
                                {"radius_m", c.tink_radius_m},
                                {"cone_deg", c.tink_cone_deg},
                                {"neighbours", c.tink_neighbours},
                                {"elasticity_range_m", c.tink_elasticity_range_m},
                                {"elasticity_floor", c.tink_elasticity_floor},
                                {"hand_vertices", c.tink_hand_vertices.size()}}}};
}

std::vector<geom::Mesh> nonempty_shapes(const std::vector<geom::Mesh>& path, int* empty) {
  std::vector<geom::Mesh> shapes;
  int skipped = 0;
  for (const auto& m : path) {
    if (m.num_faces() == 0) ++skipped;
    else shapes.push_back(m);
  }
  if (empty) *empty = skipped;
  return shapes;
}

ink::HandParams squeeze_fingers(const hand::Anatomy& anatomy, const ink::HandParams& hand, double degrees) {
  ink::HandParams out = hand;
  if (degrees == 0) return out;
  const double s = degrees * std::numbers::pi / 180;
  Eigen::Matrix<double, 45, 1> a = anatomy.pose_angles(hand.pose);
  for (int j = 1; j <= 15; ++j) a[(j - 1) * 3 + 2] += (j >= 13 ? 0.5 : 1.0) * s;  // joints 13-15: the thumb
  out.pose = anatomy.pose_from_angles(a, hand.pose.head<3>());
  return out;
}

Selection select_by_metrics(const hand::HandLayer& layer, const ink::HandParams& refined,
                            const metrics::GraspEvaluator& evaluator, const SelectOptions& o, const Rerefine* again) {
  require(o.object_penetration_weight >= 0 && std::isfinite(o.object_penetration_weight) &&
              !(o.object_term_above_cm3 < 0) && !(o.object_term_deeper_cm < 0) &&
              o.object_term_penetration_scale > 0 && std::isfinite(o.object_term_penetration_scale),
          "select options need object_penetration_weight >= 0, object_term_above_cm3 >= 0, "
          "object_term_deeper_cm >= 0 and object_term_penetration_scale > 0");
  const auto t0 = std::chrono::steady_clock::now();
  Selection sel;
  sel.hand = refined;
  sel.metrics = evaluator.evaluate(ink::hand_mesh(layer, refined));
  sel.candidates_measured = 1;
  double best_score = metrics::candidate_score(sel.metrics, o.filter);
  auto consider = [&](const ink::HandParams& h, double squeeze, bool object_term) {
    const metrics::GraspMetrics m = evaluator.evaluate(ink::hand_mesh(layer, h));
    ++sel.candidates_measured;
    const double score = metrics::candidate_score(m, o.filter);
    if (score < best_score) {
      best_score = score, sel.hand = h, sel.metrics = m;
      sel.squeeze_deg = squeeze, sel.object_term = object_term;
    }
    return metrics::passes_filter(m, o.filter);
  };
  const bool failed = !metrics::passes_filter(sel.metrics, o.filter);
  if (again && o.object_penetration_weight > 0 && again->refiner.options().object_samples > 0 &&
      (failed || sel.metrics.intersection_volume_cm3 > o.object_term_above_cm3 ||
       sel.metrics.penetration_depth_cm > o.object_term_deeper_cm)) {
    // A candidate farther from the mapped contact than the unrefined copy is no transfer of
    // the grasp: it is not considered, unless the refined hand is no grasp either (deeper than
    // the filter allows: a source mapped onto a much larger object, 3 cm into a box).
    RefineReport rr;
    const ink::HandParams h = again->refiner.refine_from(again->init, again->init, again->mapped,
                                                         o.object_penetration_weight, o.object_term_penetration_scale, &rr);
    double copy_mm = 0;
    again->refiner.energy(again->init, again->init, again->mapped, &copy_mm);
    sel.object_term_contact_mm = rr.contact_error_mm_after;
    const bool sunk = sel.metrics.penetration_depth_cm > o.filter.max_penetration_cm;
    if (rr.contact_error_mm_after <= copy_mm || sunk) consider(h, 0, true);
  }
  if (!metrics::passes_filter(sel.metrics, o.filter) && !o.squeeze_deg.empty()) {
    const hand::Anatomy anatomy(layer.model());
    const ink::HandParams base = sel.hand;
    const bool object_term = sel.object_term;
    for (double deg : o.squeeze_deg)
      if (consider(squeeze_fingers(anatomy, base, deg), deg, object_term)) break;
  }
  sel.seconds = seconds_since(t0);
  return sel;
}

TransferResult transfer(const ink::HandLayers& layers, const ink::Interaction& source, const geom::Mesh& source_mesh,
                        const ContactMapper& mapper, const Refiner& refiner, int empty_path_shapes,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options, const metrics::GraspEvaluator* evaluator) {
  const auto t0 = std::chrono::steady_clock::now();
  if (target_object_id.empty() || target_interaction_id.empty())
    throw InvalidInputError("transfer: the target object id and interaction id must not be empty");
  if (source_mesh.num_faces() == 0)
    throw InvalidInputError("transfer: the source mesh of interaction '" + source.id + "' is empty");
  // Source contact on the source object's vertices.
  const ink::ContactMap contact = ink::interaction_contact(layers, source, source_mesh, options.contact);
  const ContactPoints src = contact_points(source_mesh, contact);
  if (src.size() == 0)
    throw InvalidInputError("transfer: source interaction '" + source.id + "' has no contact on its object");
  TransferResult res;
  res.mapped = mapper.map(src, &res.mapping);
  ink::HandParams hand = refiner.refine(source.hand, res.mapped, &res.refine);
  if (evaluator) {
    const Rerefine again{refiner, source.hand, res.mapped};
    res.selection = select_by_metrics(layers.get(source.hand.side), hand, *evaluator, options.select, &again);
    hand = res.selection->hand;
  }
  res.total_seconds = seconds_since(t0);

  ink::Interaction& in = res.interaction;
  in.id = target_interaction_id;
  in.category = source.category;
  in.object_id = target_object_id;
  in.intent = source.intent;
  in.subject_id = source.subject_id;
  in.hand = hand;
  in.provenance.kind = ink::ProvenanceKind::Transferred;
  in.provenance.source_interaction = source.id;
  in.provenance.settings = {{"tink", kTinkVersion},
                            {"source_object", source.object_id},
                            {"options", options.to_json()},
                            {"source_contact_points", src.size()},
                            {"path_shapes", res.mapping.steps - 1},
                            {"path_shapes_empty", empty_path_shapes},
                            {"refine", res.refine.to_json()},
                            {"select",
                             res.selection
                                 ? nlohmann::json{{"squeeze_deg", res.selection->squeeze_deg},
                                                  {"object_term", res.selection->object_term},
                                                  {"object_term_contact_mm", res.selection->object_term_contact_mm},
                                                  {"candidates_measured", res.selection->candidates_measured},
                                                  {"passes_filter",
                                                   metrics::passes_filter(res.selection->metrics, options.select.filter)}}
                                 : nlohmann::json("off")},
                            {"timings",
                             {{"mapping_s", res.mapping.seconds},
                              {"refine_s", res.refine.seconds},
                              {"sdf_grid_s", refiner.build_seconds()},
                              {"select_s", res.selection ? res.selection->seconds : 0.0},
                              {"total_s", res.total_seconds}}}};
  return res;
}

TransferResult transfer(const ink::HandLayers& layers, const ink::Interaction& source, const geom::Mesh& source_mesh,
                        const std::vector<geom::Mesh>& path, const geom::Mesh& target_mesh,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options, const metrics::GraspEvaluator* evaluator) {
  const auto t0 = std::chrono::steady_clock::now();
  if (target_mesh.num_faces() == 0)
    throw InvalidInputError("transfer: the target mesh of object '" + target_object_id + "' is empty");
  if (source_mesh.num_faces() == 0)
    throw InvalidInputError("transfer: the source mesh of interaction '" + source.id + "' is empty");
  const hand::HandLayer& layer = layers.get(source.hand.side);
  int empty = 0;
  const std::vector<geom::Mesh> shapes = nonempty_shapes(path, &empty);
  const ContactMapper mapper(source_mesh, shapes, target_mesh, options.mapping);
  const Refiner refiner(layer, target_mesh, options.refine);
  TransferResult res = transfer(layers, source, source_mesh, mapper, refiner, empty, target_object_id,
                                target_interaction_id, options, evaluator);
  res.total_seconds = seconds_since(t0);
  res.interaction.provenance.settings["timings"]["total_s"] = res.total_seconds;
  return res;
}

void record_path(TransferResult& res, const learn::ShapePath& path, const learn::DeepSdf& model, double path_seconds) {
  res.path_seconds = path_seconds;
  res.path_from_cache = path.from_cache;
  res.total_seconds += path_seconds;
  auto& s = res.interaction.provenance.settings;
  s["path_key"] = path.key;
  s["path_from_cache"] = path.from_cache;
  s["model"] = model.fingerprint();
  s["timings"]["path_s"] = path_seconds;
  s["timings"]["total_s"] = res.total_seconds;
}

TransferResult transfer(const ink::HandLayers& layers, const learn::DeepSdf& model, const ink::Interaction& source,
                        const geom::Mesh& source_mesh, const std::vector<float>& source_code,
                        const geom::Mesh& target_mesh, const std::vector<float>& target_code,
                        const std::string& target_object_id, const std::string& target_interaction_id,
                        const TransferOptions& options, const metrics::GraspEvaluator* evaluator) {
  const auto t0 = std::chrono::steady_clock::now();
  const int cs = model.options().code_size;
  if (int(source_code.size()) != cs || int(target_code.size()) != cs)
    throw InvalidInputError("transfer: codes of size " + std::to_string(source_code.size()) + " and " +
                            std::to_string(target_code.size()) + " for a model with code size " + std::to_string(cs));
  layers.get(source.hand.side);  // fail before the costly path when the side is missing
  const learn::ShapePath path = learn::interpolation_path(model, source_code, target_code, options.path);
  const double path_seconds = seconds_since(t0);
  TransferResult res = transfer(layers, source, source_mesh, path.meshes, target_mesh, target_object_id,
                                target_interaction_id, options, evaluator);
  record_path(res, path, model, path_seconds);
  return res;
}

}  // namespace oakink::tink
