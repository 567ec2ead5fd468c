#pragma once
// The image benchmarks' metrics (paper section 5.1-5.2, supplementary F.1): hand mesh recovery
// (HMR: 21 joints and 778 vertices from one image) and hand-object pose estimation (HOPE:
// joints and the 8 corners of the object's box), with the conventions of the reference
// evaluators (../shared/reference/ANNOTATION.md section 4):
// - OakInk-HMR (default): MPJPE / MPVPE in the camera frame, no alignment; PA-MPJPE /
//   PA-MPVPE after a similarity Procrustes as FreiHAND's align_w_scale with
//   scipy.linalg.orthogonal_procrustes (reflections allowed); AUC of the PCK over
//   linspace(0, 0.05 m, 20) per joint over the samples where the joint is visible (its 2D
//   inside the image), trapezoid normalised by 0.05 m, mean over joints.
// - DexYCB / HO-3D: root = wrist (joint 0); MPJPE absolute, root-relative and after
//   Procrustes, the AUC of each over 100 thresholds in [0, 0.05 m], every joint counted.
// - HOPE: MPJPE as OakInk-HMR and MPCPE, the mean distance of the 8 corners of the object's
//   AABB-centred box (trimesh order) under T_c_o, over all samples and per category.
// Everything is accumulated sample by sample: 77,000 samples of 778 vertices need no more
// memory than one. Inputs in metres, reports in mm as the field does (names say the unit).
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/geom/procrustes.hpp"

namespace oakink::image {

using Joints21 = Eigen::Matrix<double, 21, 3, Eigen::RowMajor>;
using Corners8 = Eigen::Matrix<double, 8, 3, Eigen::RowMajor>;
using Points = geom::MatX3d;

enum class Convention { OakInk, DexYcb };
// "oakink" | "dexycb" (InvalidInputError naming both otherwise).
Convention parse_convention(const std::string& name);
const char* convention_name(Convention c);

// The PA metrics' similarity Procrustes (FreiHAND's align_w_scale with scipy's
// orthogonal_procrustes, reflections allowed): geom/procrustes.hpp.
using geom::align_similarity;

// Thresholds of the PCK curve: n values linspace(0, max_m, n). \pre n >= 2
std::vector<double> pck_thresholds(double max_m, int n);

// PCK per joint and its AUC (trapezoid over the thresholds divided by their span, mean over
// the joints with at least one counted sample), accumulated sample by sample.
class PckCurve {
 public:
  PckCurve(double max_m, int steps);
  // distances (m) of the 21 joints; counted only where visible[j] (nullptr: all).
  void add(const double* distances, const bool* visible = nullptr);
  const std::vector<double>& thresholds() const { return thresholds_; }
  std::vector<double> pck() const;  // mean over joints of the per-joint PCK, per threshold
  double auc() const;

 private:
  std::vector<double> thresholds_;
  std::array<std::vector<long>, 21> hits_;  // per joint, per threshold
  std::array<long, 21> counted_{};
};

struct HmrScores {
  Convention convention = Convention::OakInk;
  long samples = 0, samples_with_verts = 0;
  double mpjpe_mm = 0, pa_mpjpe_mm = 0;  // OakInk: camera frame; DexYCB: absolute and Procrustes
  double mpvpe_mm = 0, pa_mpvpe_mm = 0;  // over the samples with vertices (0 when none)
  double auc = 0;                        // OakInk: camera-frame joints, visible only; DexYCB: absolute
  double rr_mpjpe_mm = 0, auc_rr = 0, auc_pa = 0;  // DexYCB only: root-relative and Procrustes AUC
  std::vector<double> pck_thresholds_m, pck;       // the curve of `auc`
  nlohmann::json to_json() const;
  std::string summary() const;  // one line
};

class HmrEvaluator {
 public:
  explicit HmrEvaluator(Convention convention = Convention::OakInk);
  // One sample: predicted and true joints (21 x 3, the OpenPose order, camera frame, m);
  // vertices (778 x 3, or any V x 3 with the same V) when both are given; visible: the 21
  // joints' visibility for the OakInk AUC (nullptr: all). Throws InvalidInputError naming
  // `key` for a non-finite value or mismatched vertex counts.
  void add(const std::string& key, const Joints21& pred, const Joints21& gt, const Points* pred_verts = nullptr,
           const Points* gt_verts = nullptr, const bool* visible = nullptr);
  HmrScores scores() const;

 private:
  Convention c_;
  long n_ = 0, nv_ = 0;
  double sum_j_ = 0, sum_pa_j_ = 0, sum_v_ = 0, sum_pa_v_ = 0, sum_rr_ = 0;
  PckCurve pck_, pck_rr_, pck_pa_;
};

// The 8 corners of the mesh's axis-aligned box after centring it on the box's centre (as the
// OakInk-Image loader does), in trimesh's order: (minx, miny, minz), (maxx, miny, minz),
// (maxx, maxy, minz), (minx, maxy, minz), then the same four at maxz; transformed by T_c_o.
Corners8 box_corners(const geom::Mesh& object, const Eigen::Matrix4d& T_c_o);

struct HopeScores {
  long samples = 0;
  double mpjpe_mm = 0, mpcpe_mm = 0;
  struct Category {
    long samples = 0;
    double mpjpe_mm = 0, mpcpe_mm = 0;
  };
  std::map<std::string, Category> per_category;
  nlohmann::json to_json() const;
  std::string summary() const;
};

class HopeEvaluator {
 public:
  // Joints as HmrEvaluator (camera frame, no alignment), corners 8 x 3 (camera frame, m).
  void add(const std::string& key, const std::string& category, const Joints21& pred_joints, const Joints21& gt_joints,
           const Corners8& pred_corners, const Corners8& gt_corners);
  HopeScores scores() const;

 private:
  struct Sums {
    long n = 0;
    double joints = 0, corners = 0;
  };
  Sums all_;
  std::map<std::string, Sums> per_category_;
};

}  // namespace oakink::image
