#include "oakink/gen/dataset.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/torch_internal.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::gen {
namespace {

std::uint64_t object_seed(std::uint64_t seed, const std::string& id) {
  const auto d = md5(id);
  std::uint64_t s = 0;
  for (int i = 0; i < 8; ++i) s = (s << 8) | d[std::size_t(i)];
  return seed ^ s;
}

torch::Tensor points_tensor(const geom::MatX3d& m) {
  torch::Tensor t = torch::empty({1, m.rows(), 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (Eigen::Index i = 0; i < m.size(); ++i) p[i] = float(m.data()[i]);
  return t;
}

Eigen::VectorXd to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous().reshape({-1});
  Eigen::VectorXd v(c.numel());
  const float* p = c.data_ptr<float>();
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = p[i];
  return v;
}

}  // namespace

const char* split_name(Split split) {
  switch (split) {
    case Split::Train: return "train";
    case Split::Val: return "val";
    case Split::Test: return "test";
  }
  return "?";
}

geom::Mesh mirror_mesh_x(const geom::Mesh& mesh) {
  geom::Mesh m = mesh;
  m.V.col(0) *= -1;
  m.F.col(1).swap(m.F.col(2));
  if (m.N.rows() > 0) m.N.col(0) *= -1;  // normals mirror like the positions
  return m;
}

Split object_split(std::string_view object_id) {
  const int r = md5_mod(object_id, 10);  // the digest as a big-endian 128-bit integer, mod 10
  return r < 8 ? Split::Train : r == 8 ? Split::Val : Split::Test;
}


std::vector<int> GraspDataset::split_indices(Split split) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (split_of(samples[i]) == split) out.push_back(int(i));
  return out;
}

std::string GraspDataset::split_digest(Split split) const {
  std::vector<std::string> lines;
  for (int i : split_indices(split))
    lines.push_back(objects[std::size_t(samples[std::size_t(i)].object)].id + "\t" + samples[std::size_t(i)].id + "\n");
  std::sort(lines.begin(), lines.end());
  std::string all;
  for (const std::string& l : lines) all += l;
  return md5_hex(all);
}

SplitSummary GraspDataset::split_summary(Split split) const {
  SplitSummary s;
  s.split = split;
  std::vector<bool> seen(objects.size(), false);
  for (int i : split_indices(split)) {
    ++s.grasps;
    const auto o = std::size_t(samples[std::size_t(i)].object);
    if (!seen[o]) seen[o] = true, ++s.objects;
  }
  s.digest = split_digest(split);
  return s;
}

std::string GraspDataset::summary() const {
  std::ostringstream out;
  for (Split sp : {Split::Train, Split::Val, Split::Test}) {
    const SplitSummary s = split_summary(sp);
    out << (sp == Split::Train ? "" : ", ") << split_name(sp) << " " << s.grasps << " grasps on " << s.objects
        << " objects (md5 " << s.digest << ")";
  }
  return out.str();
}

ContactWeights GraspDataset::contact_weights(Split split, double radius_m) const {
  ContactCounter counter(std::max(1, num_vertices), radius_m);
  for (int i : split_indices(split)) counter.add(samples[std::size_t(i)].surface_distance);
  return counter.result();
}

Eigen::Matrix3d euler_xyz(const Eigen::Vector3d& a) {
  return (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

RotatedSample rotate_sample(const GraspDataset& ds, int index, const Eigen::Matrix3d& R, bool with_bps) {
  if (index < 0 || std::size_t(index) >= ds.samples.size())
    throw InvalidInputError("rotate_sample: sample " + std::to_string(index) + " outside 0.." +
                            std::to_string(int(ds.samples.size()) - 1));
  if (!R.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-9 || R.determinant() < 0)
    throw InvalidInputError("rotate_sample: R is not a rotation matrix");
  if (with_bps && ds.basis.rows() != kBpsSize) throw InvalidInputError("rotate_sample: the dataset holds no BPS basis");
  const GraspSample& in = ds.samples[std::size_t(index)];
  const ObjectData& o = ds.objects[std::size_t(in.object)];
  RotatedSample out;
  out.points = o.points * R.transpose();
  if (with_bps) out.bps = bps_distances(ds.basis, out.points);
  out.sample = in;
  GraspSample& s = out.sample;
  s.verts = in.verts * R.transpose();
  s.global_rotation = R * in.global_rotation;
  s.pose.head<3>() = hand::axis_angle(s.global_rotation);
  auto rotate_transl = [&](const Eigen::Vector3d& t, const Eigen::Vector3d& root) -> Eigen::Vector3d {
    return ds.convention == TranslConvention::OakInk ? Eigen::Vector3d(R * t) : Eigen::Vector3d(R * (root + t) - root);
  };
  s.transl = rotate_transl(in.transl, in.root_joint);
  if (in.has_giver) {
    s.giver_verts = in.giver_verts * R.transpose();
    s.giver_rotation = R * in.giver_rotation;
    s.giver_transl = rotate_transl(in.giver_transl, in.giver_root_joint);
  }
  return out;
}

GraspDataset build_grasp_dataset(const std::vector<DatasetObject>& objects, const std::vector<DatasetGrasp>& grasps,
                                 const hand::HandModel& model, const DatasetOptions& options) {
  if (objects.empty()) throw InvalidInputError("build_grasp_dataset: no objects given (the dataset would be empty)");
  if (grasps.empty()) throw InvalidInputError("build_grasp_dataset: no grasps given (the dataset would be empty)");
  require(options.num_points >= 1, "build_grasp_dataset: num_points must be >= 1");
  if (options.basis.rows() != 0 && options.basis.rows() != kBpsSize)
    throw InvalidInputError("build_grasp_dataset: the BPS basis must be " + std::to_string(kBpsSize) +
                            " x 3 (or empty for the default), got " + std::to_string(options.basis.rows()) + " x 3");
  const geom::MatX3d& basis = options.basis.rows() ? options.basis : default_bps_basis();
  const hand::HandLayer layer(model);  // validates the model
  const int V = layer.num_vertices(), S = layer.num_shape();

  GraspDataset ds;
  ds.hand_model = model.name;
  ds.num_vertices = V;
  ds.num_points = options.num_points;
  ds.convention = options.convention;
  ds.basis_fingerprint = bps_fingerprint(basis);
  ds.basis = basis;

  std::map<std::string, std::size_t> ids;
  std::vector<geom::Bvh> surfaces;
  surfaces.reserve(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const DatasetObject& in = objects[o];
    const std::string where = "build_grasp_dataset: object " + std::to_string(o) + (in.id.empty() ? "" : " ('" + in.id + "')");
    if (in.id.empty()) throw InvalidInputError(where + " has no id (the split is decided by the object id)");
    if (!ids.emplace(in.id, o).second)
      throw InvalidInputError(where + ": the id is also object " + std::to_string(ids[in.id]) + "'s");
    if (in.mesh.empty()) throw InvalidInputError(where + ": the mesh has no faces");
    geom::validate(in.mesh, "object '" + in.id + "'");
    ObjectData od;
    od.id = in.id;
    od.split = object_split(in.split_key.empty() ? in.id : in.split_key);
    const PreparedObject prep =
        prepare_object(in.mesh, {.num_points = options.num_points, .seed = object_seed(options.seed, in.id)});
    od.center_m = prep.center_m;
    od.points = prep.points;
    od.bps = bps_distances(basis, od.points);
    geom::Mesh centred = in.mesh;
    centred.V.rowwise() -= prep.center_m.transpose();
    surfaces.emplace_back(centred);
    ds.objects.push_back(std::move(od));
  }

  const detail::LossContext ctx = detail::make_loss_context(Eigen::VectorXd::Ones(V), {}, model.faces);
  std::vector<int> per_object(objects.size(), 0);
  hand::HandOutput out = layer.make_output();
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    const DatasetGrasp& in = grasps[g];
    const std::string where = "build_grasp_dataset: grasp " + std::to_string(g) + (in.id.empty() ? "" : " ('" + in.id + "')");
    if (in.object < 0 || std::size_t(in.object) >= objects.size())
      throw InvalidInputError(where + " names object " + std::to_string(in.object) + ", there are " +
                              std::to_string(objects.size()) + " (0.." + std::to_string(objects.size() - 1) + ")");
    if (in.intent < -1 || in.intent >= kNumIntents)
      throw InvalidInputError(where + ": intent " + std::to_string(in.intent) +
                              " is not -1 (none) or 0..3 (use, hold, lift-up, handover)");
    if (in.shape.size() > S)
      throw InvalidInputError(where + ": " + std::to_string(in.shape.size()) + " shape coefficients, the hand model '" +
                              model.name + "' has " + std::to_string(S));
    if (!in.pose.allFinite() || !in.shape.allFinite() || !in.transl.allFinite())
      throw InvalidInputError(where + ": pose, shape or transl holds non-finite values");
    if (in.giver && in.giver->shape.size() > S)
      throw InvalidInputError(where + ": the giver's hand has " + std::to_string(in.giver->shape.size()) +
                              " shape coefficients, the hand model '" + model.name + "' has " + std::to_string(S));
    if (in.giver && (!in.giver->pose.allFinite() || !in.giver->shape.allFinite() || !in.giver->transl.allFinite()))
      throw InvalidInputError(where + ": the giver's pose, shape or transl holds non-finite values");
    const ObjectData& od = ds.objects[std::size_t(in.object)];
    GraspSample s;
    s.object = in.object;
    s.id = in.id.empty() ? od.id + "#" + std::to_string(per_object[std::size_t(in.object)]) : in.id;
    ++per_object[std::size_t(in.object)];
    s.intent = in.intent;
    s.pose = in.pose;
    s.shape = Eigen::VectorXd::Zero(S);
    s.shape.head(in.shape.size()) = in.shape;
    s.global_rotation = hand::rodrigues(in.pose.head<3>());
    layer.forward(s.pose.data(), s.shape.data(), nullptr, out);
    const Eigen::Vector3d raw = in.transl - od.center_m;  // verts = LBS + raw in the centred frame
    s.verts = out.verts;
    s.verts.rowwise() += raw.transpose();
    s.transl = raw;
    if (options.convention == TranslConvention::OakInk) s.transl += out.joints.row(4).transpose();  // OGG: joint 9
    s.root_joint = out.J.row(0).transpose();
    if (in.giver) {
      s.has_giver = true;
      Eigen::VectorXd giver_shape = Eigen::VectorXd::Zero(S);
      giver_shape.head(in.giver->shape.size()) = in.giver->shape;
      hand::HandOutput giver = layer.make_output();
      layer.forward(in.giver->pose.data(), giver_shape.data(), nullptr, giver);
      const Eigen::Vector3d giver_raw = in.giver->transl - od.center_m;
      s.giver_verts = giver.verts;
      s.giver_verts.rowwise() += giver_raw.transpose();
      s.giver_rotation = hand::rodrigues(in.giver->pose.head<3>());
      s.giver_transl = giver_raw;
      if (options.convention == TranslConvention::OakInk) s.giver_transl += giver.joints.row(4).transpose();
      s.giver_root_joint = giver.J.row(0).transpose();
    }
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor hv = points_tensor(s.verts);
      const detail::SignedDistances d =
          detail::point2point_signed(hv, detail::vertex_normals(hv, ctx.faces), points_tensor(od.points));
      s.h2o = to_vector(d.h2o);
      s.o2h = to_vector(d.o2h);
      if (s.has_giver)  // OGG: point2point_signed(verts_rhand, alt_verts_rhand)'s hand-side distances
        s.h2h = to_vector(detail::point2point_signed(hv, torch::zeros_like(hv), points_tensor(s.giver_verts)).h2o);
    }
    const geom::Bvh& surface = surfaces[std::size_t(in.object)];
    s.surface_distance.resize(V);
    for (int v = 0; v < V; ++v) s.surface_distance[v] = surface.closest_point(s.verts.row(v).transpose()).distance;
    ds.samples.push_back(std::move(s));
  }
  return ds;
}

}  // namespace oakink::gen
