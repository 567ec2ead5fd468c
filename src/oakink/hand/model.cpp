#include "oakink/hand/model.hpp"

#include <cmath>
#include <sstream>

#include "oakink/core/errors.hpp"

namespace oakink::hand {
namespace {

std::string shape_str(const RowMatXd& m) {
  std::ostringstream s;
  s << m.rows() << " x " << m.cols();
  return s.str();
}

void require_shape(const RowMatXd& m, Eigen::Index rows, Eigen::Index cols, const std::string& key,
                   const std::string& expected) {
  if (m.rows() != rows || m.cols() != cols)
    throw InvalidInputError("hand model key '" + key + "' is " + shape_str(m) + ", expected " + expected + ".");
  if (!m.allFinite()) throw InvalidInputError("hand model key '" + key + "' holds non-finite values.");
}

}  // namespace

void validate(const HandModel& model) {
  const Eigen::Index V = model.v_template.rows();
  if (V <= 0 || model.v_template.cols() != 3)
    throw InvalidInputError("hand model key 'v_template' is " + shape_str(model.v_template) +
                            ", expected #V x 3 with #V > 0.");
  require_shape(model.v_template, V, 3, "v_template", "#V x 3");
  const std::string v3 = std::to_string(3 * V);
  if (model.shapedirs.rows() != 3 * V)
    throw InvalidInputError("hand model key 'shapedirs' is " + shape_str(model.shapedirs) + ", expected " + v3 +
                            " x #S (rows = 3 * #V).");
  require_shape(model.shapedirs, 3 * V, model.shapedirs.cols(), "shapedirs", v3 + " x #S");
  require_shape(model.posedirs, 3 * V, 135, "posedirs", v3 + " x 135");
  if (int(model.parents.size()) != 16)
    throw InvalidInputError("hand model key 'kintree_table' has " + std::to_string(model.parents.size()) +
                            " joints, expected 16.");
  require_shape(model.J_regressor, 16, V, "J_regressor", "16 x " + std::to_string(V));
  require_shape(model.weights, V, 16, "weights", std::to_string(V) + " x 16");
  if (model.parents[0] != -1)
    throw InvalidInputError("hand model key 'kintree_table': joint 0 must be the root (parent -1), got " +
                            std::to_string(model.parents[0]) + ".");
  for (int j = 1; j < 16; ++j)
    if (model.parents[j] < 0 || model.parents[j] >= j)
      throw InvalidInputError("hand model key 'kintree_table': parent of joint " + std::to_string(j) + " is " +
                              std::to_string(model.parents[j]) + ", expected a joint index in [0, " +
                              std::to_string(j) + ").");
  for (Eigen::Index v = 0; v < V; ++v) {
    const double s = model.weights.row(v).sum();
    if (std::abs(s - 1.0) > 1e-3)
      throw InvalidInputError("hand model key 'weights': row " + std::to_string(v) + " sums to " + std::to_string(s) +
                              ", expected 1.");
  }
  for (Eigen::Index j = 0; j < 16; ++j)
    if (model.J_regressor.row(j).cwiseAbs().sum() == 0.0)
      throw InvalidInputError("hand model key 'J_regressor': row " + std::to_string(j) + " is all zero.");
  if (model.faces.rows() == 0)
    throw InvalidInputError("hand model key 'f' is empty, expected #F x 3 triangle indices.");
  if ((model.faces.array() < 0).any() || (model.faces.array() >= V).any())
    throw InvalidInputError("hand model key 'f' has a vertex index outside [0, " + std::to_string(V) + ").");
  const Eigen::Index C = model.hands_components.rows();
  if (C > 0 || model.hands_mean.size() > 0) {
    if (model.hands_components.cols() != 45 || C > 45)
      throw InvalidInputError("hand model key 'hands_components' is " + shape_str(model.hands_components) +
                              ", expected #C x 45 with #C <= 45.");
    if (!model.hands_components.allFinite())
      throw InvalidInputError("hand model key 'hands_components' holds non-finite values.");
    if (model.hands_mean.size() != 45)
      throw InvalidInputError("hand model key 'hands_mean' has " + std::to_string(model.hands_mean.size()) +
                              " values, expected 45.");
    if (!model.hands_mean.allFinite())
      throw InvalidInputError("hand model key 'hands_mean' holds non-finite values.");
  }
  for (int t = 0; t < 5; ++t)
    if (model.tip_vertex_ids[t] < 0 || model.tip_vertex_ids[t] >= V)
      throw InvalidInputError("hand model tip vertex id " + std::to_string(model.tip_vertex_ids[t]) +
                              " is outside [0, " + std::to_string(V) + ").");
  if (!model.vertex_regions.empty()) {
    if (Eigen::Index(model.vertex_regions.size()) != V)
      throw InvalidInputError("hand model vertex_regions has " + std::to_string(model.vertex_regions.size()) +
                              " entries, expected " + std::to_string(V) + ".");
    for (int r : model.vertex_regions)
      if (r < 0 || r >= 17)
        throw InvalidInputError("hand model vertex_regions holds region " + std::to_string(r) +
                                ", expected 0..16.");
  }
  if (model.anchor_vertices.size() != model.anchor_weights.size())
    throw InvalidInputError("hand model has " + std::to_string(model.anchor_vertices.size()) +
                            " anchor vertex triples but " + std::to_string(model.anchor_weights.size()) +
                            " weight pairs.");
  if (!model.anchor_vertices.empty() && model.anchor_vertices.size() != 32)
    throw InvalidInputError("hand model has " + std::to_string(model.anchor_vertices.size()) +
                            " anchors, expected 32 (or none).");
  for (const auto& a : model.anchor_vertices)
    for (int v : a)
      if (v < 0 || v >= V)
        throw InvalidInputError("hand model anchor vertex id " + std::to_string(v) + " is outside [0, " +
                                std::to_string(V) + ").");
  for (const auto& w : model.anchor_weights)
    if (!std::isfinite(w[0]) || !std::isfinite(w[1]))
      throw InvalidInputError("hand model anchor weights hold non-finite values.");
}

}  // namespace oakink::hand
