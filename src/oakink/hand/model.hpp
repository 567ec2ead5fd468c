#pragma once
// A MANO-layout hand model: the data of MANO_RIGHT.pkl / MANO_LEFT.pkl (or the open hand),
// in double precision, metres. Shapes follow the MANO file (#V = 778 for MANO).
#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

namespace oakink::hand {

using RowMatXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

enum class Side { Right, Left };

struct HandModel {
  Side side = Side::Right;
  std::string name;                 // e.g. "MANO_RIGHT" or "oakink-open-hand-right"
  RowMatXd v_template;              // #V by 3 (m)
  // Shape blend shapes: #V*3 by #S, row index = 3*v + coord (i.e. shapedirs[v, c, s]).
  RowMatXd shapedirs;
  // Pose blend shapes: #V*3 by 135, row index = 3*v + c, column = 9*(j-1) + 3*r + c'
  // for the lrotmin feature (R_j - I) of non-root joint j (MANO's posedirs reshaped).
  RowMatXd posedirs;
  // Joint regressor: 16 by #V (dense; MANO stores it as a scipy csc matrix).
  RowMatXd J_regressor;
  RowMatXd weights;                 // #V by 16 skinning weights
  std::vector<int> parents;         // 16 parents, -1 for the root
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faces;  // #F by 3
  RowMatXd hands_components;        // #C by 45 pose PCA basis (rows = components)
  Eigen::VectorXd hands_mean;       // 45 mean pose (non-root joints, axis-angle)
  // Fingertip vertex ids in the order thumb, index, middle, ring, little.
  std::array<int, 5> tip_vertex_ids{745, 317, 444, 556, 673};
  // Optional per-vertex region ids (17 regions, FACTS.md section 2); empty if unknown.
  std::vector<int> vertex_regions;
  // Optional 32 anchors: three vertex ids and two weights each (a = v0 + w1 (v1-v0) + w2 (v2-v0)).
  std::vector<std::array<int, 3>> anchor_vertices;
  std::vector<std::array<double, 2>> anchor_weights;
  // MANO_LEFT.pkl's shapedirs[:, 0, :] was negated on load (smplx's convention; manotorch and
  // manopth, with which OakInk's data was made, use the file's values). Saving as a MANO
  // pickle undoes it; .oakhand files record it.
  bool left_shapedirs_negated = false;

  int num_vertices() const { return int(v_template.rows()); }
  int num_shape() const { return int(shapedirs.cols()); }
  int num_joints() const { return int(parents.size()); }
};

// Checks shapes and values are consistent (#V, 16 joints, parents precede children, ...);
// throws oakink::InvalidInputError naming the key and the expected shape.
void validate(const HandModel& model);

}  // namespace oakink::hand
