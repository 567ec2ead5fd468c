#pragma once
// The 17 hand regions and 32 anchors of CPF / manotorch (FACTS.md section 2).
// Regions 0-14: three segments (proximal to distal) per finger in the order thumb, index,
// middle, ring, little (2, 5, 8, 11, 14 hold the tips); 15, 16: palm. An anchor is a point
// on a face: a = v0 + w1 (v1 - v0) + w2 (v2 - v0) (HandModel::anchor_vertices / _weights).
#include <array>
#include <string>
#include <vector>

#include "oakink/hand/model.hpp"

namespace oakink::hand {

constexpr int kNumRegions = 17;
constexpr int kNumAnchors = 32;

// Region -> anchors (FACTS.md: 0:[0] 1:[1] 2:[2,3,4] ... 15:[5,12,18,25] 16:[6,19,26]).
const std::array<std::vector<int>, kNumRegions>& region_anchors();
// Anchor -> its region (inverse of region_anchors()).
int anchor_region(int anchor);
// "thumb proximal", ..., "little distal", "palm distal", "palm proximal".
const std::string& region_name(int region);
// True for the tip regions 2, 5, 8, 11, 14.
bool is_tip_region(int region);

// Anchor positions (32 x 3, m) from posed vertices (#V x 3). \pre model has 32 anchors.
RowMatXd anchor_positions(const HandModel& model, const RowMatXd& verts);
// Same into a preallocated buffer: verts = #V*3 doubles, out = 96 doubles (no allocation).
void anchor_positions(const HandModel& model, const double* verts, double* out);
void anchor_positions(const HandModel& model, const float* verts, float* out);  // float32 hands
// The transpose (the backward pass): grad_verts (#V*3) += d(anchors)/d(verts)^T grad_anchors (96).
void add_anchor_gradient(const HandModel& model, const double* grad_anchors, double* grad_verts);
// d(anchors)/d(params) (96 x P) from the vertex Jacobian d_verts (3#V x P, HandOutput).
RowMatXd anchor_jacobian(const HandModel& model, const RowMatXd& d_verts);
// Rows 3a .. 3a+2 of it into `rows` (3 x P): reads only anchor a's three vertex rows of d_verts
// (for HandLayer::vertex_jacobian on demand). \pre model has 32 anchors, 0 <= a < 32.
void anchor_jacobian_rows(const HandModel& model, const RowMatXd& d_verts, int a, Eigen::Ref<RowMatXd> rows);

// manotorch's asset files for MANO (a user's own copy):
//   face_vertex_idx.txt          32 lines of 3 vertex ids
//   anchor_weight.txt            32 lines of 2 weights (w1, w2)
//   merged_vertex_assignment.txt #V lines of one region id (0..16)
struct RegionAssets {
  std::vector<std::array<int, 3>> anchor_vertices;
  std::vector<std::array<double, 2>> anchor_weights;
  std::vector<int> vertex_regions;
};
// Reads the three files from `dir` (or from dir/anchor, manotorch's assets/anchor layout).
// num_vertices > 0 checks the ids and the assignment length. Throws IOError naming the file
// and line.
RegionAssets load_region_assets(const std::string& dir, int num_vertices = -1);
// Copies the assets into the model (after checking them against its #V).
void apply_region_assets(HandModel& model, const RegionAssets& assets);
// Writes the three files into `dir` (the same layout), e.g. for the open hand.
void save_region_assets(const std::string& dir, const HandModel& model);

}  // namespace oakink::hand
