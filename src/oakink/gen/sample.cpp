#include "oakink/gen/sample.hpp"

#include <chrono>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/random.hpp"

namespace oakink::gen {
namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string SampleResult::summary() const {
  std::ostringstream s;
  s.precision(3);
  s << grasps.size() << " grasps in " << seconds * 1e3 << " ms (object " << object_seconds * 1e3 << ", CoarseNet "
    << coarse_seconds * 1e3 << ", RefineNet " << refine_seconds * 1e3 << "); mean hand-to-object distance (mm)";
  for (double d : refine.mean_h2o_m) s << " " << d * 1e3;
  return s.str();
}

SampleResult sample_grasps(const GenModel& model, const hand::HandLayer& layer, const geom::Mesh& mesh,
                           const SampleOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const ModelInfo& info = model.info;
  require(o.count >= 1, "sample_grasps: count must be at least 1");
  require(o.num_points >= 1, "sample_grasps: num_points must be at least 1");
  require(o.refine_iterations >= -1, "sample_grasps: refine_iterations must be -1 (the model's), 0 or more");
  if (layer.num_vertices() != info.hand_vertices || layer.model().name != info.hand_model)
    throw InvalidInputError("sample_grasps: the model was trained with the hand '" + info.hand_model + "' (" +
                            std::to_string(info.hand_vertices) + " vertices), the layer is '" + layer.model().name + "'");
  if (info.variant == Variant::HoverGen && !o.giver)
    throw InvalidInputError("sample_grasps: a HoverGen model samples the receiver of a handover: give the giver's hand");
  if (info.variant != Variant::HoverGen && o.giver)
    throw InvalidInputError(std::string("sample_grasps: a giver's hand is HoverGen's input; this model is ") +
                            variant_name(info.variant));
  if (o.giver && o.side == hand::Side::Left)
    throw InvalidInputError("sample_grasps: HoverGen samples right-hand receivers only (the networks saw right givers "
                            "and receivers)");
  if (o.giver && (o.giver->shape.size() > layer.model().num_shape() || !o.giver->pose.allFinite() ||
                  !o.giver->shape.allFinite() || !o.giver->transl.allFinite()))
    throw InvalidInputError("sample_grasps: the giver's hand needs finite values and at most " +
                            std::to_string(layer.model().num_shape()) + " shape coefficients");
  if (info.variant == Variant::IntGen && (o.intent < 0 || o.intent >= info.num_intents))
    throw InvalidInputError("sample_grasps: an IntGen model needs an intent 0.." + std::to_string(info.num_intents - 1) +
                            " (use, hold, lift-up, hand-out in that order), got " + std::to_string(o.intent));
  if (info.variant == Variant::GraspGen && o.intent != -1)
    throw InvalidInputError("sample_grasps: a GraspGen model takes no intent (train an IntGen model for intents)");

  SampleResult r;
  ObjectOptions oo;
  oo.num_points = o.num_points;
  oo.seed = o.seed;
  const bool left = o.side == hand::Side::Left;
  const PreparedObject obj = prepare_object(left ? mirror_mesh_x(mesh) : mesh, oo);
  r.center_m = obj.center_m;
  if (left) r.center_m.x() = -r.center_m.x();
  const Eigen::VectorXd bps = bps_distances(model.basis, obj.points);
  r.object_seconds = since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  const int B = o.count;
  RowMatXd z(B, kLatentSize), bps_rows(B, kBpsSize);
  if (o.numpy_z && o.seed > 0xffffffffULL)
    throw InvalidInputError("sample_grasps: numpy's np.random.seed takes seeds below 2^32, got " + std::to_string(o.seed));
  std::uint64_t x = o.seed ^ 0x7a5eed5eedULL;
  NumpyRandomState numpy(std::uint32_t(o.seed & 0xffffffffULL));
  for (int b = 0; b < B; ++b) {  // row-major, as numpy fills a (B, 16) array
    for (int k = 0; k < kLatentSize; ++k) z(b, k) = o.numpy_z ? numpy.gauss() : standard_normal(x);
    bps_rows.row(b) = bps.transpose();
  }
  Condition cond;
  if (info.variant == Variant::IntGen) cond.intent.assign(std::size_t(B), o.intent);
  geom::MatX3d giver_verts;  // centred frame
  if (o.giver) {
    Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.model().num_shape());
    shape.head(o.giver->shape.size()) = o.giver->shape;
    hand::HandOutput g = layer.make_output();
    layer.forward(o.giver->pose, shape, Eigen::Vector3d::Zero(), g);
    const Eigen::Vector3d raw = o.giver->transl - obj.center_m;
    giver_verts = g.verts;
    giver_verts.rowwise() += raw.transpose();
    const Eigen::Vector3d t = info.convention == TranslConvention::OakInk ? Eigen::Vector3d(raw + g.joints.row(4).transpose()) : raw;
    const Eigen::Matrix3d R = hand::rodrigues(o.giver->pose.head<3>());
    cond.giver_rotation.resize(B, 9);
    cond.giver_transl.resize(B, 3);
    for (int b = 0; b < B; ++b) {
      for (int k = 0; k < 9; ++k) cond.giver_rotation(b, k) = R(k / 3, k % 3);  // row-major
      cond.giver_transl.row(b) = t.transpose();
    }
  }
  const std::vector<HandParams> coarse = decode_poses(model.coarse.decode(z, bps_rows, cond));
  r.coarse_seconds = since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  const MeshHandDistances distances(layer, obj.points, info.convention, giver_verts);
  const std::vector<HandParams> refined = model.refine.refine(coarse, distances, &r.refine, o.refine_iterations);
  r.refine_seconds = since(t2);

  hand::HandOutput out = layer.make_output();
  const Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.model().num_shape());
  for (int b = 0; b < B; ++b) {
    const HandParams& h = refined[std::size_t(b)];
    GeneratedGrasp g;
    g.pose = h.pose;
    g.shape = shape;
    layer.forward(g.pose, g.shape, Eigen::Vector3d::Zero(), out);  // once: joints and vertices
    g.tsl = raw_translation(out, h, info.convention) + obj.center_m;
    g.verts = out.verts;
    g.verts.rowwise() += g.tsl.transpose();
    if (left) {  // back to the caller's left hand and frame
      g.pose = hand::mirror_pose(g.pose);
      g.tsl.x() = -g.tsl.x();
      g.verts.col(0) *= -1;
    }
    g.z = z.row(b).transpose();
    r.grasps.push_back(std::move(g));
  }
  r.seconds = since(t0);
  return r;
}

}  // namespace oakink::gen
