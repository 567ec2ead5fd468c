#include "oakink/gen/distances.hpp"

#include <cmath>

#include "oakink/core/errors.hpp"

namespace oakink::gen {
namespace {

Eigen::VectorXd nearest_distances(const geom::MatX3d& points, const geom::KdTree& tree) {
  Eigen::VectorXd d(points.rows());
  for (Eigen::Index v = 0; v < points.rows(); ++v) {
    double sq = 0;
    tree.nearest(points.row(v).transpose(), &sq);
    d[v] = std::sqrt(sq);
  }
  return d;
}

}  // namespace

const char* convention_name(TranslConvention c) { return c == TranslConvention::OakInk ? "oakink" : "grabnet"; }

Eigen::Vector3d raw_translation(const hand::HandOutput& posed_at_origin, const HandParams& hand,
                                TranslConvention convention) {
  if (convention == TranslConvention::GrabNet) return hand.transl;
  return hand.transl - posed_at_origin.joints.row(4).transpose();
}

Eigen::Vector3d raw_translation(const hand::HandLayer& layer, const HandParams& hand, TranslConvention convention) {
  if (convention == TranslConvention::GrabNet) return hand.transl;
  hand::HandOutput out = layer.make_output();
  layer.forward(hand.pose.data(), nullptr, nullptr, out);
  return raw_translation(out, hand, convention);
}

MeshHandDistances::MeshHandDistances(const hand::HandLayer& layer, const geom::MatX3d& object_points,
                                     TranslConvention convention, const geom::MatX3d& giver_vertices)
    : layer_(&layer), convention_(convention) {
  require(object_points.rows() >= 1, "MeshHandDistances: the object has no points");
  if (giver_vertices.rows() != 0 && giver_vertices.rows() != layer.num_vertices())
    throw InvalidInputError("MeshHandDistances: the giver's hand has " + std::to_string(giver_vertices.rows()) +
                            " vertices, the hand model '" + layer.model().name + "' " +
                            std::to_string(layer.num_vertices()) + " (both hands must come from the same model)");
  object_ = std::make_shared<const geom::KdTree>(object_points);
  if (giver_vertices.rows() > 0) giver_ = std::make_shared<const geom::KdTree>(giver_vertices);
}

int MeshHandDistances::num_vertices() const { return layer_->num_vertices(); }

geom::MatX3d MeshHandDistances::vertices(const HandParams& hand) const {
  hand::HandOutput out = layer_->make_output();
  layer_->forward(hand.pose.data(), nullptr, nullptr, out);
  Eigen::RowVector3d offset = hand.transl.transpose();
  if (convention_ == TranslConvention::OakInk) offset -= out.joints.row(4);
  geom::MatX3d v = out.verts;
  v.rowwise() += offset;
  return v;
}

HandDistances MeshHandDistances::operator()(int, const HandParams& hand) const {
  const geom::MatX3d v = vertices(hand);
  HandDistances d;
  d.to_object = nearest_distances(v, *object_);
  if (giver_) d.to_giver = nearest_distances(v, *giver_);
  return d;
}

}  // namespace oakink::gen
