#include "oakink/ink/synthesis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numbers>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/oak/aperture.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/oak/phrases.hpp"

namespace oakink::ink {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Deterministic doubles in [0, 1) from a seed (splitmix64; portable, unlike <random>'s distributions).
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
};

bool has_phrase(const oak::Part& p, const char* phrase) {
  return std::find(p.phrases.begin(), p.phrases.end(), phrase) != p.phrases.end();
}

const oak::IntentSupport& support_for(const std::vector<oak::IntentSupport>& all, oak::Intent intent) {
  for (const auto& s : all)
    if (s.intent == intent) return s;
  throw InvalidInputError("intent '" + oak::to_string(intent) + "' is not known to the Oak rules");
}

int usable_part(const oak::Object& object, const std::string& name, Intent intent) {
  const int p = oak::find_part(object, name);
  if (p < 0 || object.parts[std::size_t(p)].vertices.empty())
    throw InvalidInputError("object '" + object.id + "' has no vertices in part '" + name + "' needed for intent '" +
                            intent_name(intent) + "'");
  return p;
}

// Centre and principal directions of a set of points: eigenvectors of their scatter, by
// ascending spread (column 2 is the axis of largest spread).
void principal_frame(const geom::MatX3d& V, const std::vector<int>& ids, Eigen::Vector3d& centre,
                     Eigen::Matrix3d& directions) {
  centre.setZero();
  for (int i : ids) centre += V.row(i).transpose();
  centre /= double(ids.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i : ids) {
    const Eigen::Vector3d d = V.row(i).transpose() - centre;
    C += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  directions = es.eigenvectors();
}

// The mesh's vertices with the given faces only (for per-part closest points).
geom::Mesh submesh(const geom::Mesh& mesh, const std::vector<int>& faces) {
  geom::Mesh sub;
  sub.V = mesh.V;
  sub.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) sub.F.row(Eigen::Index(i)) = mesh.F.row(faces[i]);
  return sub;
}

// Principal axis (largest spread) and centre of a set of points.
void principal_axis(const geom::MatX3d& V, const std::vector<int>& ids, Eigen::Vector3d& centre, Eigen::Vector3d& axis) {
  Eigen::Matrix3d directions;
  principal_frame(V, ids, centre, directions);
  axis = directions.col(2).normalized();
  // A sign convention, so the axis does not depend on the solver: the largest component positive.
  int k = 0;
  axis.cwiseAbs().maxCoeff(&k);
  if (axis[k] < 0) axis = -axis;
}

// The regions that go through a loop handle's opening: the middle and distal segments of the
// index and middle fingers (the proximal ones lie beside the loop as the fingers wrap it).
constexpr int kThroughRegions[] = {4, 5, 7, 8};
constexpr double kThroughFingerSpacingM = 0.018;  // index to middle bone, side by side

// The widest a power grasp closes around (m): thumb to finger tips of an adult hand.
constexpr double kMaxGripWidthM = 0.11;

// Width of a part across its principal axis (m): the larger of its two extents perpendicular
// to the axis of largest spread (what the hand must close around).
double grip_width(const oak::Object& object, int part) {
  const auto& ids = object.parts[std::size_t(part)].vertices;
  if (ids.empty() || object.mesh.num_vertices() == 0) return 0;  // no geometry: nothing to measure
  Eigen::Vector3d centre;
  Eigen::Matrix3d directions;
  principal_frame(object.mesh.V, ids, centre, directions);
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  for (int i : ids)
    for (int k = 0; k < 2; ++k) {
      const double t = (object.mesh.V.row(i).transpose() - centre).dot(directions.col(k));
      lo[k] = std::min(lo[k], t), hi[k] = std::max(hi[k], t);
    }
  return std::max(hi[0] - lo[0], hi[1] - lo[1]);
}

Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& a) {
  const Eigen::Vector3d t = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return a.cross(t).normalized();
}

}  // namespace

GraspTargets grasp_targets(const oak::Object& object, Intent intent, bool fingers_through) {
  if (object.parts.empty())
    throw InvalidInputError("object '" + object.id + "' has no parts, so no grasp targets for intent '" +
                            intent_name(intent) + "'");
  static const oak::Vocabulary vocabulary = oak::Vocabulary::builtin();
  const auto supports = oak::intents_of(object, vocabulary);
  const oak::Intent oi = oak::parse_intent(intent_name(intent));
  const auto& s = support_for(supports, oi);
  if (!s.supported)
    throw InvalidInputError("object '" + object.id + "' does not support intent '" + intent_name(intent) +
                            "': " + s.reason);
  GraspTargets t;
  t.primary_part = s.part;
  int primary = usable_part(object, s.part, intent);
  // A hand cannot close around a part wider than it spans (a teapot's 15 cm body): hold and
  // lift-up then take the object by its handle, as people do, when it has one.
  if ((intent == Intent::Hold || intent == Intent::LiftUp) && grip_width(object, primary) > kMaxGripWidthM)
    for (std::size_t p = 0; p < object.parts.size(); ++p)
      if (int(p) != primary && has_phrase(object.parts[p], "handled by sth") && !object.parts[p].vertices.empty() &&
          grip_width(object, int(p)) <= kMaxGripWidthM) {
        primary = int(p);
        t.primary_part = object.parts[p].name;
        break;
      }
  t.region_part.fill(primary);
  const oak::Part& part = object.parts[std::size_t(primary)];
  const bool trigger = has_phrase(part, "trigger sth");
  const bool actuated = trigger || has_phrase(part, "pressed by sth") || has_phrase(part, "squeeze by sth") ||
                        has_phrase(part, "pulled by sth");
  // Use, and receive (taking the object to use it): the actuating finger on the part.
  if ((intent == Intent::Use || intent == Intent::Receive) && actuated) {
    // The finger that actuates goes on the part, the rest of the hand on the held part.
    const auto& hold = support_for(supports, oak::Intent::Hold);
    const int held = hold.supported ? usable_part(object, hold.part, intent) : primary;
    t.region_part.fill(held);
    if (trigger) {
      for (int r : {3, 4, 5}) t.region_part[std::size_t(r)] = primary;  // index finger
    } else {
      t.region_part[2] = primary;  // thumb tip presses
    }
  }
  // Use of a loop handle (a mug's): the index and middle fingers through its opening. Only
  // for an object with one handle: scissors' and pliers' two handles take a finger each.
  int handles = 0;
  for (const auto& p : object.parts) handles += has_phrase(p, "handled by sth");
  if (fingers_through && intent == Intent::Use && !actuated && handles == 1 && has_phrase(part, "handled by sth") &&
      oak::part_aperture(object, primary).found) {
    for (int r : kThroughRegions) t.region_through[std::size_t(r)] = true;
    t.through_fingers = {1, 2};
  }
  return t;
}

struct GraspSynthesizer::Impl {
  geom::SdfGrid grid;
  // The object as the ranking metrics see it, prepared on first use.
  mutable std::once_flag evaluator_once;
  mutable std::unique_ptr<metrics::GraspEvaluator> evaluator;
  std::vector<std::unique_ptr<geom::Bvh>> part_bvh;  // per part (null when it has no faces)
  // Per part: its opening (handles only) and the closest-point structure of its inner face.
  std::vector<oak::Aperture> aperture;
  std::vector<std::unique_ptr<geom::Bvh>> inner_bvh;
  std::unique_ptr<hand::Anatomy> anatomy;
  hand::Pose48 flex = hand::Pose48::Zero();  // initial finger flex (root 0)
};

GraspSynthesizer::GraspSynthesizer(const hand::HandLayer& layer, const oak::Object& object,
                                   const SynthesisOptions& options)
    : layer_(layer), object_(object), options_(options), impl_(std::make_unique<Impl>()) {
  const auto& m = layer.model();
  if (object.mesh.empty()) throw InvalidInputError("object '" + object.id + "' has no mesh to synthesise grasps on");
  if (int(m.anchor_vertices.size()) != hand::kNumAnchors)
    throw InvalidInputError("hand model has " + std::to_string(m.anchor_vertices.size()) +
                            " anchors; grasp synthesis needs 32");
  if (options.num_grasps < 1 || options.iterations < 0 || !(options.sdf_pitch_m > 0))
    throw InvalidInputError("synthesis options need num_grasps >= 1, iterations >= 0 and sdf_pitch_m > 0");
  if (!(options.second_pass_penetration_weight >= 0) || !(options.second_pass_above_cm3 >= 0))
    throw InvalidInputError("synthesis options need second_pass_penetration_weight >= 0 and second_pass_above_cm3 >= 0");
  const geom::Mesh& mesh = object.mesh;
  geom::AABB box;
  for (int i = 0; i < mesh.num_vertices(); ++i) box.extend(mesh.vertex(i));
  const geom::SignedDistance sd(mesh);
  impl_->grid = geom::SdfGrid(sd, box, options.sdf_pitch_m, 0.02);
  // Closest-point structures per part: the faces whose three corners are in the part (or,
  // failing that, any corner).
  std::vector<int> labels = mesh.labels.size() == std::size_t(mesh.num_vertices())
                                ? mesh.labels
                                : oak::labels_from_parts(object.parts, mesh.num_vertices());
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    std::vector<int> faces;
    for (int pass = 0; pass < 2 && faces.empty(); ++pass)
      for (int f = 0; f < mesh.num_faces(); ++f) {
        int in = 0;
        for (int c = 0; c < 3; ++c) in += labels[std::size_t(mesh.F(f, c))] == int(p);
        if (pass == 0 ? in == 3 : in > 0) faces.push_back(f);
      }
    if (faces.empty()) {
      impl_->part_bvh.push_back(nullptr);
      continue;
    }
    impl_->part_bvh.push_back(std::make_unique<geom::Bvh>(submesh(mesh, faces)));
  }
  // The openings of handles, and their inner faces (the faces with a corner on it).
  impl_->aperture.resize(object.parts.size());
  impl_->inner_bvh.resize(object.parts.size());
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    if (!has_phrase(object.parts[p], "handled by sth")) continue;
    impl_->aperture[p] = oak::part_aperture(object, int(p));
    if (!impl_->aperture[p].found) continue;
    std::vector<char> inner(std::size_t(mesh.num_vertices()), 0);
    for (int i : impl_->aperture[p].inner_vertices) inner[std::size_t(i)] = 1;
    std::vector<int> faces;
    for (int f = 0; f < mesh.num_faces(); ++f)
      if (inner[std::size_t(mesh.F(f, 0))] || inner[std::size_t(mesh.F(f, 1))] || inner[std::size_t(mesh.F(f, 2))])
        faces.push_back(f);
    if (!faces.empty()) impl_->inner_bvh[p] = std::make_unique<geom::Bvh>(submesh(mesh, faces));
  }
  impl_->anatomy = std::make_unique<hand::Anatomy>(m);
  Eigen::Matrix<double, 45, 1> angles = Eigen::Matrix<double, 45, 1>::Zero();
  auto set_bend = [&](int joint, double deg) { angles[3 * (joint - 1) + 2] = deg * kDeg; };
  for (int f = 0; f < 4; ++f) {  // index, middle, little, ring: MCP, PIP, DIP
    set_bend(1 + 3 * f, 20);
    set_bend(2 + 3 * f, 25);
    set_bend(3 + 3 * f, 15);
  }
  set_bend(13, 10);
  set_bend(14, 15);
  set_bend(15, 10);
  angles[3 * 12 + 1] = 20 * kDeg;  // thumb CMC abduction, away from the index
  impl_->flex = impl_->anatomy->pose_from_angles(angles);
}

GraspSynthesizer::~GraspSynthesizer() = default;

const geom::SdfGrid& GraspSynthesizer::sdf() const { return impl_->grid; }

std::vector<SynthesisResult> GraspSynthesizer::synthesise(const std::string& intent) const {
  return synthesise(parse_intent(intent));
}

namespace {

// One evaluation of the energy (and, when H is not null, its Gauss-Newton system).
struct Problem {
  const hand::HandLayer& layer;
  const geom::SdfGrid& grid;
  const std::vector<std::unique_ptr<geom::Bvh>>& part_bvh;
  const std::vector<std::unique_ptr<geom::Bvh>>& inner_bvh;  // per part: its opening's inner face
  const hand::Anatomy& anatomy;
  const GraspTargets& targets;
  const SynthesisOptions& o;
  hand::Pose48 prior;
  int P = 0, S = 0;
  int actuated_part = -1;  // the part a finger actuates (a trigger), weighted up
  const geom::Bvh* obstacle = nullptr;
  double obstacle_clearance = 0, obstacle_weight = 0;
  double penetration_weight = 0;  // eq. 6's, in this pass
  std::vector<std::pair<int, Eigen::Vector3d>> bone_targets{};  // finger, point of the opening (m)
  double through_weight = 0;

  SynthesisEnergy evaluate(const Eigen::VectorXd& x, hand::HandOutput& out, Eigen::MatrixXd* H,
                           Eigen::VectorXd* g, double* mean_target_m = nullptr) const {
    const bool jac = H != nullptr;
    // Vertex Jacobian rows only for the vertices a term uses (the anchors' and the penetrating
    // or obstructed ones), not all #V.
    layer.forward(x.data(), x.data() + 48, x.data() + 48 + S, out, hand::ForwardOptions{jac, true});
    std::vector<char> have(jac ? std::size_t(out.verts.rows()) : 0, 0);
    auto vertex_rows = [&](int v) {
      if (!have[std::size_t(v)]) layer.vertex_jacobian(out, v), have[std::size_t(v)] = 1;
      return out.d_verts.middleRows(3 * v, 3);
    };
    SynthesisEnergy e;
    if (jac) {
      H->setZero(P, P);
      g->setZero(P);
    }
    auto add_row = [&](double r, const auto& row, double& term) {
      term += r * r;
      if (jac) {
        H->selfadjointView<Eigen::Lower>().rankUpdate(row.transpose());
        *g += r * row.transpose();
      }
    };
    // Contact: anchors to the closest point of their target part.
    const auto& model = layer.model();
    double anchors[96];
    hand::anchor_positions(model, out.verts.data(), anchors);
    hand::RowMatXd dA;
    if (jac) {
      for (const auto& id : model.anchor_vertices)
        for (int v : id) vertex_rows(v);
      dA = hand::anchor_jacobian(model, out.d_verts);  // reads the anchors' vertex rows only
    }
    double dist_sum = 0;
    int dist_n = 0;
    for (int a = 0; a < hand::kNumAnchors; ++a) {
      const int region = hand::anchor_region(a);
      const int part = targets.region_part[std::size_t(region)];
      if (part < 0 || !part_bvh[std::size_t(part)]) continue;
      const Eigen::Vector3d p(anchors[3 * a], anchors[3 * a + 1], anchors[3 * a + 2]);
      const geom::Bvh& target_bvh = targets.region_through[std::size_t(region)] && inner_bvh[std::size_t(part)]
                                        ? *inner_bvh[std::size_t(part)]
                                        : *part_bvh[std::size_t(part)];
      const auto cp = target_bvh.closest_point(p);
      const double w = o.contact_weight * (region >= 15 ? o.palm_contact_weight : 1.0) *
                       (part == actuated_part ? o.actuator_contact_weight : 1.0);
      dist_sum += (p - cp.point).norm();
      ++dist_n;
      // The target sits contact_depth_m under the surface: the hand presses on the object.
      geom::Vec3 target = cp.point;
      if (o.contact_depth_m > 0) {
        geom::Vec3 n;
        grid.value_and_gradient(cp.point, &n);
        if (n.norm() > 1e-9) target -= o.contact_depth_m * n.normalized();
      }
      for (int c = 0; c < 3; ++c) {
        const double r = w * (p[c] - target[c]);
        if (jac) {
          const Eigen::RowVectorXd row = w * dA.row(3 * a + c);
          add_row(r, row, e.contact);
        } else {
          e.contact += r * r;
        }
      }
    }
    if (mean_target_m) *mean_target_m = dist_n ? dist_sum / dist_n : 0;
    // Fingers through an opening: the middle bone's midpoint (PIP to DIP) on its point of the
    // opening (one finger above the other).
    for (const auto& [f, target] : bone_targets) {
      const int k0 = 2 + 4 * f, k1 = 3 + 4 * f;  // kKeypointOrder: PIP, DIP
      for (int c = 0; c < 3; ++c) {
        const double r = through_weight * (0.5 * (out.keypoints(k0, c) + out.keypoints(k1, c)) - target[c]);
        if (jac) {
          const Eigen::RowVectorXd row =
              0.5 * through_weight * (out.d_keypoints.row(3 * k0 + c) + out.d_keypoints.row(3 * k1 + c));
          add_row(r, row, e.contact);
        } else {
          e.contact += r * r;
        }
      }
    }
    // Penetration: hand vertices inside the object.
    for (int v = 0; v < out.verts.rows(); ++v) {
      geom::Vec3 grad;
      const geom::Vec3 p = out.verts.row(v).transpose();
      const double s = grid.value_and_gradient(p, &grad);
      if (s >= 0) continue;
      const double r = penetration_weight * s;
      if (jac) {
        const Eigen::RowVectorXd row = penetration_weight * (grad.transpose() * vertex_rows(v));
        add_row(r, row, e.penetration);
      } else {
        e.penetration += r * r;
      }
    }
    // Obstacle: hand vertices closer than the clearance to the other hand are pushed away.
    if (obstacle) {
      for (int v = 0; v < out.verts.rows(); ++v) {
        const geom::Vec3 p = out.verts.row(v).transpose();
        const auto cp = obstacle->closest_point(p, obstacle_clearance);
        if (cp.face < 0 || cp.distance >= obstacle_clearance) continue;
        const double r = obstacle_weight * (obstacle_clearance - cp.distance);
        if (jac) {
          const geom::Vec3 n = cp.distance > 1e-9 ? geom::Vec3((p - cp.point) / cp.distance) : geom::Vec3::UnitZ();
          const Eigen::RowVectorXd row = -obstacle_weight * (n.transpose() * vertex_rows(v));
          add_row(r, row, e.penetration);
        } else {
          e.penetration += r * r;
        }
      }
    }
    // Anatomy: squared hinge on twist / spread / bend of joints 1..15.
    std::vector<hand::Anatomy::LimitResidual> hinges;
    anatomy.limit_residuals(x.head<48>(), hinges, jac);
    for (const auto& h : hinges) {
      const double r = o.anatomy_weight * h.excess;
      if (jac) {
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(P);
        row.segment<3>(3 * h.joint) = o.anatomy_weight * h.d_axis_angle;
        add_row(r, row, e.anatomy);
      } else {
        e.anatomy += r * r;
      }
    }
    // Regularisers: finger pose towards the initial flex, shape towards the mean.
    for (int i = 3; i < 48 + S; ++i) {
      const double w = i < 48 ? o.pose_prior_weight : o.shape_weight;
      const double r = w * (x[i] - (i < 48 ? prior[i] : 0.0));
      e.regulariser += r * r;
      if (jac) {
        (*H)(i, i) += w * w;
        (*g)[i] += w * r;
      }
    }
    if (jac) *H = H->selfadjointView<Eigen::Lower>();
    return e;
  }
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

std::vector<SynthesisResult> GraspSynthesizer::synthesise(Intent intent) const { return synthesise(intent, nullptr); }

const metrics::GraspEvaluator& GraspSynthesizer::evaluator() const {
  std::call_once(impl_->evaluator_once,
                 [&] { impl_->evaluator = std::make_unique<metrics::GraspEvaluator>(object_.mesh, options_.ranking); });
  return *impl_->evaluator;
}

SynthesisResult GraspSynthesizer::synthesise_one(Intent intent, int k, const SynthesisObstacle* obstacle) const {
  require(k >= 0 && k < options_.num_grasps, "synthesise_one: grasp index out of range");
  const auto& o = options_;
  const int C = std::max(1, o.candidates);
  if (C == 1) return optimise(intent, k, 0, obstacle);
  // Tier 0: passes the checks and the filter; 1: passes the checks; 2: fails them. Within a
  // tier, the metrics over the OakInk-Shape figures.
  const metrics::FilterLimits limits{o.filter_max_penetration_cm, o.filter_max_displacement_cm};
  auto rank = [&](const SynthesisResult& r) {
    const metrics::GraspMetrics& m = *r.report.metrics;
    const int tier = !r.report.success ? 2 : metrics::passes_filter(m, limits) ? 0 : 1;
    return 1000.0 * tier + metrics::quality_score(m);
  };
  std::optional<SynthesisResult> best;
  double best_score = std::numeric_limits<double>::infinity(), time_ms = 0;
  int tried = 0;
  const int most = std::max(C, o.max_candidates);
  for (int c = 0; c < most; ++c) {
    if (c >= C && best_score < 1000) break;  // the extra starts only while none passes
    const auto t0 = std::chrono::steady_clock::now();
    SynthesisResult r = optimise(intent, k, c, obstacle);
    r.report.metrics = evaluator().evaluate(hand_mesh(layer_, r.interaction.hand));
    time_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++tried;
    const double score = rank(r);
    if (score < best_score) best_score = score, best = std::move(r);
    const metrics::GraspMetrics& m = *best->report.metrics;
    if (best_score < 1000 && !(m.sim_displacement_cm > o.good_displacement_cm) &&
        m.intersection_volume_cm3 <= o.good_volume_cm3 && m.penetration_depth_cm <= o.good_penetration_cm)
      break;
  }
  // Deep in the object, or a rim or wall in the hand: the same start again with eq. 6 weighted
  // up, kept if it ranks better.
  const metrics::GraspMetrics& bm = *best->report.metrics;
  if (o.second_pass_penetration_weight > 0 &&
      (bm.penetration_depth_cm > o.good_penetration_cm || bm.intersection_volume_cm3 > o.second_pass_above_cm3)) {
    const auto t0 = std::chrono::steady_clock::now();
    SynthesisResult again =
        optimise(intent, k, best->report.candidate, obstacle, nullptr, o.second_pass_penetration_weight);
    again.report.metrics = evaluator().evaluate(hand_mesh(layer_, again.interaction.hand));
    time_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    again.report.second_pass = true;
    if (rank(again) < best_score) best = std::move(again);
  }
  best->report.candidates_tried = tried;
  best->report.time_ms = time_ms;
  best->interaction.provenance.settings["candidate"] = best->report.candidate;
  best->interaction.provenance.settings["candidates"] = C;
  best->interaction.provenance.settings["max_candidates"] = most;
  best->interaction.provenance.settings["second_pass"] = best->report.second_pass;
  return std::move(*best);
}

SynthesisResult GraspSynthesizer::optimise(Intent intent, int k, int candidate, const SynthesisObstacle* obstacle,
                                           const HandParams* start, double penetration_weight) const {
  const GraspTargets targets = grasp_targets(object_, intent, options_.fingers_through);
  const auto& model = layer_.model();
  const int S = layer_.num_shape();
  const int P = layer_.num_params();
  const auto& o = options_;
  // The grip part (the one most regions target) decides where the hand goes.
  std::array<int, 64> votes{};
  for (int p : targets.region_part) ++votes[std::size_t(std::min(p, 63))];
  const int grip = int(std::max_element(votes.begin(), votes.end()) - votes.begin());
  const auto& grip_ids = object_.parts[std::size_t(grip)].vertices;
  Eigen::Vector3d centre, axis;
  principal_axis(object_.mesh.V, grip_ids, centre, axis);
  // Azimuths around the grip axis; a part off the object's centre is approached from outside.
  Eigen::Vector3d obj_centre = Eigen::Vector3d::Zero();
  for (int i = 0; i < object_.mesh.num_vertices(); ++i) obj_centre += object_.mesh.vertex(i);
  obj_centre /= double(object_.mesh.num_vertices());
  Eigen::Vector3d outward = centre - obj_centre;
  double spanv = 140 * kDeg;
  // A finger on an actuated part (a trigger): the hand sits on the grip next to that part,
  // its palm on the far side, so the wrapping fingers reach it.
  int actuated = -1;
  for (int p : targets.region_part)
    if (p != grip) actuated = p;
  if (actuated >= 0) {
    const auto& act_ids = object_.parts[std::size_t(actuated)].vertices;
    Eigen::Vector3d act_centre = Eigen::Vector3d::Zero();
    for (int i : act_ids) act_centre += object_.mesh.vertex(i);
    act_centre /= double(act_ids.size());
    Eigen::Vector3d near = Eigen::Vector3d::Zero();
    int n = 0;
    for (int i : grip_ids)
      if ((object_.mesh.vertex(i) - act_centre).norm() < 0.05) near += object_.mesh.vertex(i), ++n;
    if (n > 0) centre = near / n;
    outward = centre - act_centre;
    spanv = 80 * kDeg;
  }
  // Fingers through a loop: from outside the loop, where they wrap its far side.
  if (!targets.through_fingers.empty()) spanv = 40 * kDeg;
  std::unique_ptr<geom::Bvh> obstacle_bvh;
  if (obstacle) {
    require(!obstacle->mesh.empty() && obstacle->clearance_m > 0 && obstacle->weight > 0,
            "synthesis obstacle: needs a non-empty mesh, clearance_m > 0 and weight > 0");
    obstacle_bvh = std::make_unique<geom::Bvh>(obstacle->mesh);
    // Approach from the side away from the other hand.
    if (actuated < 0) {
      const Eigen::Vector3d oc = obstacle->mesh.V.colwise().mean().transpose();
      outward = centre - oc;
      spanv = 120 * kDeg;
    }
  }
  outward -= outward.dot(axis) * axis;
  const bool offset = outward.norm() > 0.01;
  if (!offset) spanv = 2 * std::numbers::pi;
  const Eigen::Vector3d e1 = offset ? Eigen::Vector3d(outward.normalized()) : any_perpendicular(axis);
  const Eigen::Vector3d e2 = axis.cross(e1);
  // Thumb axis sign: upwards for near-vertical parts (objects are z-up).
  const bool vertical = std::abs(axis.z()) > 0.7;
  // Hand-out of a part wider than a hand closes around (a teapot's body, the handle left free
  // for the receiver): the hand carries it from below, palm up under the centre of mass.
  const bool carry = intent == Intent::HandOut && actuated < 0 && !obstacle && grip_width(object_, grip) > kMaxGripWidthM;
  // Which way (horizontal, unit) the part lies that the receiver will take; zero if none.
  Eigen::Vector3d free_dir = Eigen::Vector3d::Zero();
  if (carry) try {
      const int p = usable_part(object_, grasp_targets(object_, Intent::Receive).primary_part, Intent::Receive);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int i : object_.parts[std::size_t(p)].vertices) c += object_.mesh.vertex(i);
      if (p != grip && !object_.parts[std::size_t(p)].vertices.empty()) {
        c = c / double(object_.parts[std::size_t(p)].vertices.size()) - obj_centre;
        c.z() = 0;
        if (c.norm() > 0.01) free_dir = c.normalized();
      }
    } catch (const InvalidInputError&) {
      // no receive part: any direction
    }

  Problem prob{layer_, impl_->grid, impl_->part_bvh, impl_->inner_bvh, *impl_->anatomy, targets, o, impl_->flex, P, S};
  prob.actuated_part = actuated;
  prob.penetration_weight = penetration_weight > 0 ? penetration_weight : o.penetration_weight;
  const oak::Aperture& opening = impl_->aperture[std::size_t(grip)];
  if (opening.found && !targets.through_fingers.empty()) {
    // One finger's width apart along the opening's upward direction (the thumb's side up).
    Eigen::Vector3d up = axis.z() >= 0 ? axis : Eigen::Vector3d(-axis);
    up = (up - up.dot(opening.axis) * opening.axis).normalized();
    const double h = std::min(kThroughFingerSpacingM / 2, 0.4 * opening.extent_m);
    prob.through_weight = o.through_weight;
    for (int f : targets.through_fingers)
      prob.bone_targets.emplace_back(f, opening.centre + (f == 1 ? h : -h) * up);
  }
  // A knife (a part that cuts beside the grip): the hand's roll is fixed by the blade. The
  // thumb side points along the handle towards the blade, the palm faces the blade's flat
  // side and the fingers leave the palm towards the edge (they wrap under the handle on the
  // edge side, the thumb closes over the spine side).
  Eigen::Vector3d blade_thumb = Eigen::Vector3d::Zero(), blade_edge = Eigen::Vector3d::Zero();
  if (intent != Intent::HandOut && actuated < 0) {
    for (std::size_t p = 0; p < object_.parts.size(); ++p) {
      if (int(p) == grip || !has_phrase(object_.parts[p], "cut sth") || object_.parts[p].vertices.empty()) continue;
      Eigen::Vector3d bc = Eigen::Vector3d::Zero();
      for (int i : object_.parts[p].vertices) bc += object_.mesh.vertex(i);
      bc /= double(object_.parts[p].vertices.size());
      const Eigen::Vector3d rel = bc - centre;
      const Eigen::Vector3d t = rel.dot(axis) >= 0 ? axis : Eigen::Vector3d(-axis);
      const Eigen::Vector3d e = rel - rel.dot(t) * t;
      if (e.norm() < 0.002) continue;  // the blade is in line with the handle: no edge side
      blade_thumb = t;
      blade_edge = e.normalized();
      break;
    }
  }
  if (obstacle_bvh) {
    prob.obstacle = obstacle_bvh.get();
    prob.obstacle_clearance = obstacle->clearance_m;
    prob.obstacle_weight = obstacle->weight;
  }
  // Smallest distance of the posed hand's vertices to the obstacle (m; +inf without one).
  auto obstacle_distance = [&](const hand::HandOutput& h) {
    double best = std::numeric_limits<double>::infinity();
    if (!obstacle_bvh) return best;
    for (int v = 0; v < h.verts.rows(); ++v)
      best = std::min(best, obstacle_bvh->closest_point(h.verts.row(v).transpose(), best).distance);
    return best;
  };
  // One generator per grasp, so grasp k does not depend on the others.
  SplitMix rng{SplitMix{o.seed ^ 0x5ee0a11ce5ULL ^ (std::uint64_t(k) << 40) ^
                        (std::uint64_t(candidate) * 0x9e3779b97f4a7c15ULL)}
                   .next()};
  hand::HandOutput out = layer_.make_output(true);
  hand::HandOutput probe = layer_.make_output(false);
  require(start || (k >= 0 && k < o.num_grasps), "synthesise_one: grasp index out of range");
  {
    const auto t0 = std::chrono::steady_clock::now();
    Eigen::VectorXd x = Eigen::VectorXd::Zero(P);
    Eigen::Vector3d d;
    double anc[96];
    // The palm's centre (the mean of its anchors) of the hand x, posed into `probe`.
    auto palm_centre = [&] {
      layer_.forward(x.data(), x.data() + 48, x.data() + 48 + S, probe);
      hand::anchor_positions(model, probe.verts.data(), anc);
      Eigen::Vector3d palm = Eigen::Vector3d::Zero();
      int np = 0;
      for (int a = 0; a < hand::kNumAnchors; ++a)
        if (hand::anchor_region(a) >= 15) palm += Eigen::Vector3d(anc[3 * a], anc[3 * a + 1], anc[3 * a + 2]), ++np;
      return Eigen::Vector3d(palm / np);
    };
    if (start) {
      // From the given hand: the finger prior holds it to its own pose; the approach is from
      // its palm towards the grip centre.
      x.head<48>() = start->pose;
      for (int i = 0; i < std::min(10, S); ++i) x[48 + i] = start->shape[i];
      x.tail<3>() = start->tsl;
      prob.prior = start->pose;
      d = centre - palm_centre();
      d = d.norm() > 1e-9 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitZ();
    } else {
      const double slot = spanv / o.num_grasps;
      const double theta = (offset ? -spanv / 2 + slot * (k + 0.5) : slot * k) + (rng.uniform() - 0.5) * 0.6 * slot;
      const double tilt = (rng.uniform() * 2 - 1) * o.max_tilt_deg * kDeg;
      const bool flip = vertical ? axis.z() < 0 : rng.uniform() < 0.5;
      const Eigen::Vector3d radial = std::cos(theta) * e1 + std::sin(theta) * e2;
      d = -(std::cos(tilt) * radial + std::sin(tilt) * axis).normalized();
      // Intents that share a part differ in where and from where the hand takes it (objects
      // are z-up): lift-up from above, hand-out low on the part from slightly below (leaving
      // the top and the functional part free for the receiver), hold from the side.
      const double bias = intent == Intent::LiftUp ? 35 * kDeg : intent == Intent::HandOut ? -10 * kDeg : 0.0;
      if (bias != 0 && std::abs(d.z()) < 0.9) {
        const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d level = (d - d.dot(up) * up).normalized();
        d = (std::cos(bias) * level - std::sin(bias) * up).normalized();
      }
      Eigen::Vector3d thumb = (flip ? -axis : axis);
      if (carry) {
        // Palm up (the approach +z, tilted), the fingers pointing away from the part the
        // receiver takes (within +-60 degrees over the K grasps), so that it stays free.
        const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
        Eigen::Vector3d away = -free_dir;
        if (away.squaredNorm() < 1e-12) away = any_perpendicular(z);
        const double span = 120 * kDeg / o.num_grasps;
        const double az = -60 * kDeg + span * (k + 0.2 + 0.6 * rng.uniform());
        const Eigen::Vector3d fingers = std::cos(az) * away + std::sin(az) * z.cross(away);
        thumb = fingers.cross(z);  // palm up (R y = -z), the open hand's fingers point along z x thumb
        d = (std::cos(tilt) * z + std::sin(tilt) * fingers).normalized();
      }
      if (blade_thumb.squaredNorm() > 0) {
        // Fingers (R x = -d x thumb) along the edge direction: d = edge x thumb, rolled by up
        // to +-25 deg about the handle over the K grasps.
        const Eigen::Vector3d d0 = blade_edge.cross(blade_thumb);
        const double roll = (o.num_grasps > 1 ? -25 + 50.0 * k / (o.num_grasps - 1) : 0) * kDeg + 0.3 * tilt;
        d = std::cos(roll) * d0 + std::sin(roll) * blade_thumb.cross(d0);
        thumb = blade_thumb;
      }
      thumb = (thumb - thumb.dot(d) * d).normalized();
      // Rest hand: palm normal -y, thumb side +z. R y = -d, R z = thumb, R x = R y x R z.
      Eigen::Matrix3d R;
      R.col(1) = -d;
      R.col(2) = thumb;
      R.col(0) = R.col(1).cross(R.col(2));
      if (model.side == hand::Side::Left) R.col(0) = -R.col(0), R.col(2) = -R.col(2);
      x.head<48>() = impl_->flex;
      x.head<3>() = hand::axis_angle(R);
      // Palm centre on the grip centre, then back off along the approach until clear.
      const Eigen::Vector3d palm = palm_centre();
      // Along a vertical part: lift-up grips its upper half, hand-out its lower half.
      Eigen::Vector3d target_centre = centre;
      if (carry) {
        // Under the object's centre, at the bottom of the part.
        double lo = 1e9;
        for (int i : grip_ids) lo = std::min(lo, object_.mesh.vertex(i).z());
        target_centre = Eigen::Vector3d(obj_centre.x(), obj_centre.y(), lo);
      } else if (vertical && actuated < 0 && (intent == Intent::LiftUp || intent == Intent::HandOut)) {
        const Eigen::Vector3d up = axis.z() >= 0 ? axis : Eigen::Vector3d(-axis);
        double lo = 1e9, hi = -1e9;
        for (int i : grip_ids) {
          const double t = (object_.mesh.vertex(i) - centre).dot(up);
          lo = std::min(lo, t), hi = std::max(hi, t);
        }
        target_centre += (intent == Intent::LiftUp ? 0.25 * hi : 0.25 * lo) * up;
      }
      x.tail<3>() = target_centre - palm;
      // Fingers through an opening: those fingers' targeted segments level with its centre.
      if (opening.found && !targets.through_fingers.empty()) {
        layer_.forward(x.data(), x.data() + 48, x.data() + 48 + S, probe);
        hand::anchor_positions(model, probe.verts.data(), anc);
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        int n = 0;
        for (int a = 0; a < hand::kNumAnchors; ++a)
          if (targets.region_through[std::size_t(hand::anchor_region(a))])
            mean += Eigen::Vector3d(anc[3 * a], anc[3 * a + 1], anc[3 * a + 2]), ++n;
        if (n > 0) x.tail<3>() += (opening.centre - mean / n).dot(axis) * axis;
      }
      for (int step = 0; step < 200; ++step) {
        layer_.forward(x.data(), x.data() + 48, x.data() + 48 + S, probe);
        double mind = 1e9;
        for (int v = 0; v < probe.verts.rows(); ++v)
          mind = std::min(mind, impl_->grid.value(probe.verts.row(v).transpose()));
        if (mind > 0.002 && (!obstacle_bvh || obstacle_distance(probe) > obstacle->clearance_m)) break;
        x.tail<3>() -= 0.003 * d;
      }
    }
    // Levenberg-Marquardt.
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
    SynthesisEnergy e = prob.evaluate(x, out, &H, &g);
    SynthesisReport rep;
    rep.index = k;
    rep.candidate = candidate;
    rep.approach = d;
    rep.before = e;
    double lambda = 1e-3;
    int it = 0;
    for (; it < o.iterations; ++it) {
      bool accepted = false;
      for (int tries = 0; tries < 8 && !accepted; ++tries) {
        Eigen::MatrixXd A = H;
        A.diagonal() += lambda * H.diagonal() + Eigen::VectorXd::Constant(P, 1e-9);
        const Eigen::VectorXd delta = -A.ldlt().solve(g);
        const Eigen::VectorXd xn = x + delta;
        const SynthesisEnergy en = prob.evaluate(xn, probe, nullptr, nullptr);
        if (en.total() < e.total()) {
          const double gain = e.total() - en.total();
          x = xn;
          lambda = std::max(lambda / 3, 1e-7);
          accepted = true;
          if (gain < 1e-10 * std::max(e.total(), 1e-12)) it = o.iterations;  // converged
        } else {
          lambda *= 4;
        }
      }
      if (!accepted) break;
      e = prob.evaluate(x, out, &H, &g);
    }
    rep.iterations = std::min(it, o.iterations);
    double mean_target = 0;
    rep.after = prob.evaluate(x, probe, nullptr, nullptr, &mean_target);
    rep.mean_target_distance_mm = mean_target * 1000;
    // Checks on the final hand.
    double mind = 1e9;
    for (int v = 0; v < probe.verts.rows(); ++v) mind = std::min(mind, impl_->grid.value(probe.verts.row(v).transpose()));
    rep.penetration_depth_mm = std::max(0.0, -mind) * 1000;
    hand::anchor_positions(model, probe.verts.data(), anc);
    std::array<bool, hand::kNumRegions> touch{};
    for (int a = 0; a < hand::kNumAnchors; ++a)
      if (std::abs(impl_->grid.value(Eigen::Vector3d(anc[3 * a], anc[3 * a + 1], anc[3 * a + 2]))) * 1000 <=
          o.contact_distance_mm)
        touch[std::size_t(hand::anchor_region(a))] = true;
    for (int r = 0; r < hand::kNumRegions; ++r)
      if (touch[std::size_t(r)]) rep.contact_regions.push_back(r);
    hand::Pose48 pose = x.head<48>();
    rep.max_anatomy_excess_deg = impl_->anatomy->check(pose, 0.0).max_excess_deg;
    std::vector<std::string> why;
    if (obstacle_bvh) {
      rep.obstacle_distance_mm = obstacle_distance(probe) * 1000;
      if (rep.obstacle_distance_mm < o.min_obstacle_distance_mm)
        why.push_back("comes within " + fmt("%.1f", rep.obstacle_distance_mm) + " mm of the other hand (need " +
                      fmt("%.1f", o.min_obstacle_distance_mm) + ")");
    }
    if (rep.penetration_depth_mm > o.max_penetration_mm)
      why.push_back("penetrates " + fmt("%.1f", rep.penetration_depth_mm) + " mm (limit " +
                    fmt("%.1f", o.max_penetration_mm) + ")");
    const bool thumb_touch = touch[0] || touch[1] || touch[2];
    if (int(rep.contact_regions.size()) < o.min_contact_regions || !thumb_touch)
      why.push_back(std::to_string(rep.contact_regions.size()) + " regions in contact" +
                    (thumb_touch ? "" : ", thumb not") + " (need " + std::to_string(o.min_contact_regions) +
                    " with the thumb)");
    if (rep.max_anatomy_excess_deg > o.max_anatomy_excess_deg)
      why.push_back("joint limits exceeded by " + fmt("%.1f", rep.max_anatomy_excess_deg) + " deg");
    // Fingers through the opening: a bone of the finger crosses it (keypoints root to tip).
    if (opening.found) {
      for (int f = 0; f < 5; ++f)
        for (int b = 0; b < 3; ++b)
          if (oak::passes_through(opening, probe.keypoints.row(1 + 4 * f + b).transpose(),
                                  probe.keypoints.row(2 + 4 * f + b).transpose())) {
            rep.fingers_through.push_back(f);
            break;
          }
      std::string missing;
      for (int f : targets.through_fingers)
        if (std::find(rep.fingers_through.begin(), rep.fingers_through.end(), f) == rep.fingers_through.end())
          missing += std::string(missing.empty() ? "" : " and ") + (f == 1 ? "index" : f == 2 ? "middle" : "a");
      if (!missing.empty()) why.push_back("the " + missing + " finger not through the " + targets.primary_part);
    }
    rep.success = why.empty();
    for (std::size_t i = 0; i < why.size(); ++i) rep.failure += (i ? "; " : "") + why[i];
    rep.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    SynthesisResult res;
    Interaction& in = res.interaction;
    char seed_hex[17];
    std::snprintf(seed_hex, sizeof seed_hex, "%016llx", static_cast<unsigned long long>(o.seed));
    in.id = object_.id + "/synth/" + intent_name(intent) + "/" + seed_hex + "/" + std::to_string(k);
    in.category = object_.category;
    in.object_id = object_.id;
    in.intent = intent;
    in.hand.side = model.side;
    in.hand.pose = pose;
    for (int i = 0; i < std::min(10, S); ++i) in.hand.shape[i] = x[48 + i];
    in.hand.tsl = x.tail<3>();
    in.provenance.kind = ProvenanceKind::Synthesised;
    in.provenance.settings = {
        {"generator", "oakink.synthesis/6"},
        {"seed", o.seed},
        {"index", k},
        {"num_grasps", o.num_grasps},
        {"primary_part", targets.primary_part},
        {"approach", {d.x(), d.y(), d.z()}},
        {"iterations", o.iterations},
        {"sdf_pitch_m", o.sdf_pitch_m},
        {"contact_depth_m", o.contact_depth_m},
        {"weights",
         {{"contact", o.contact_weight},
          {"palm_contact", o.palm_contact_weight},
          {"actuator_contact", o.actuator_contact_weight},
          {"penetration", prob.penetration_weight},
          {"anatomy", o.anatomy_weight},
          {"pose_prior", o.pose_prior_weight},
          {"shape", o.shape_weight}}}};
    if (opening.found) in.provenance.settings["fingers_through"] = rep.fingers_through;
    if (obstacle) {
      in.provenance.settings["obstacle"] = {{"clearance_m", obstacle->clearance_m}, {"weight", obstacle->weight}};
    }
    res.report = std::move(rep);
    return res;
  }
}

SynthesisResult GraspSynthesizer::refine(Intent intent, const HandParams& start, const SynthesisObstacle* obstacle) const {
  require(start.side == layer_.model().side, "GraspSynthesizer::refine: the start is a " +
                                                 std::string(start.side == hand::Side::Left ? "left" : "right") +
                                                 " hand, the synthesiser's layer is not");
  require(start.pose.allFinite() && start.shape.allFinite() && start.tsl.allFinite(),
          "GraspSynthesizer::refine: the start has non-finite parameters");
  SynthesisResult r = optimise(intent, 0, 0, obstacle, &start);
  r.interaction.provenance.settings["refined_from_start"] = true;
  return r;
}

std::vector<SynthesisResult> GraspSynthesizer::synthesise(Intent intent, const SynthesisObstacle* obstacle) const {
  std::vector<SynthesisResult> results;
  for (int k = 0; k < options_.num_grasps; ++k) results.push_back(synthesise_one(intent, k, obstacle));
  return results;
}

}  // namespace oakink::ink
