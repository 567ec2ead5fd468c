#pragma once
// Object poses from MoCap markers (docs/annotate.md, section 1): the markers' positions on
// the object (its mesh frame), their per-frame observations in the MoCap frame (a CSV as
// Motive exports), a rigid fit per frame (weighted Kabsch / Umeyama without scale, with
// outlier rejection) and the MoCap-to-world transform (given, or solved from a calibration
// recording of points seen by both systems).
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace oakink::annotate {

// markers.json: {"unit": "m" | "cm" | "mm", "markers": {"<name>": [x, y, z], ...}} in the
// object's mesh frame; read in metres, in the file's order. "unit" is required. Written in m.
struct MarkerSet {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> object_m;  // position on the object (mesh frame, m)
};
MarkerSet read_markers_json(const std::string& path);
void write_markers_json(const std::string& path, const MarkerSet& markers);

// Marker observations per frame in the MoCap frame (m); NaN = not seen in that frame.
struct MocapRecording {
  std::vector<int> frames;                               // frame numbers, increasing
  std::vector<std::string> marker_names;                 // columns
  std::vector<std::vector<Eigen::Vector3d>> positions;   // [frame][marker] (m), NaN when missing
};
// Long CSV `frame,marker,x,y,z` (one row per observation, a header line, optional
// `# unit: mm` comment line before the rows it applies to; empty or "nan" cells = missing;
// frames sorted, markers in order of first appearance) or Motive's wide export (header rows
// "Format Version", "Length Units", "Type" / "Name" / "ID" rows, then Frame, Time, X, Y, Z per
// marker; empty cells = missing). Motive: the header row is the first whose first cell is
// "Frame"; names come from the row whose first cell is "Name" (else the row 3 above "Frame"),
// types from "Type" (else 4 above); only X, Y, Z groups of Type "Marker" (labelled and
// unlabelled markers) under "Position" are read, so "Rigid Body" and "Rigid Body Marker"
// columns (the solver's, not observations) are skipped; names are kept verbatim
// ("mug:M1"); no Length Units = Meters (Motive's default). Units converted to metres.
MocapRecording read_mocap_csv(const std::string& path);
// Writes the long form (metres, `# unit: m`, %.17g: exact), one row per frame and marker,
// missing ones with empty x, y, z, so every frame and marker comes back.
void write_mocap_csv(const std::string& path, const MocapRecording& recording);

struct RigidFitOptions {
  // A marker further than this from its fitted position is dropped (m; > 0, INFINITY keeps all).
  double outlier_m = 0.005;
  int min_markers = 3;  // >= 3
};
struct RigidFit {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();  // maps model points onto observed ones
  double rms_m = 0;                                 // over inliers (unweighted)
  int inliers = 0;
  std::vector<bool> inlier;                         // per input pair
  bool ok = false;                                  // >= min_markers inliers, not collinear
  std::string why;                                  // when not ok (T is then the identity)
};
// Weighted least-squares rigid transform (rotation with det +1, translation; Umeyama's
// method without scale), then the worst pair beyond outlier_m is dropped and the fit redone
// until every residual is within outlier_m. Non-finite observations and zero weights are skipped.
// Mirrored or coplanar inputs still give a rotation (det +1); collinear markers are not ok.
RigidFit fit_rigid(const std::vector<Eigen::Vector3d>& model, const std::vector<Eigen::Vector3d>& observed,
                   const std::vector<double>& weights = {}, const RigidFitOptions& options = {});

// A 4x4 transform file: {"T": 4x4 rows} (or {"R": 3x3, "t": [3]}, or a bare 4x4), metres
// unless an optional "unit" ("m", "cm", "mm") says otherwise; the 3x3 block must be a rotation.
Eigen::Matrix4d read_transform_json(const std::string& path);
void write_transform_json(const std::string& path, const Eigen::Matrix4d& T, const std::string& comment = "");
// The MoCap-to-world transform of --mocap-to-world: a transform file, or a calibration
// recording {"pairs": [{"mocap": [x,y,z], "world": [x,y,z]}, ...]} solved with fit_rigid
// (optional "unit" as above and "outlier_m", default 0.005 m).
Eigen::Matrix4d read_mocap_to_world(const std::string& path);

// Per-frame object pose in the world: T_world_object = T_world_mocap * fit(markers -> observed).
// A set marker matches the recording column of the same name, else the one column whose name
// after its last ':' is the marker's (Motive's "mug:M1" for "M1"; two such columns are an
// error). Recording markers not in the set are ignored, set markers never seen are fine; no
// match at all is an error listing both sets of names.
struct ObjectPoseFrame {
  int frame = 0;
  Eigen::Matrix4d T_world_object = Eigen::Matrix4d::Identity();
  double rms_m = 0;
  int markers_used = 0;
  bool ok = false;  // false: too few markers (the pose is then the previous frame's, or identity)
};
std::vector<ObjectPoseFrame> object_poses_from_mocap(const MarkerSet& markers, const MocapRecording& recording,
                                                     const Eigen::Matrix4d& T_world_mocap,
                                                     const RigidFitOptions& options = {});
// --object-poses P.json: {"frames": [{"frame": n, "T_world_object": 4x4}, ...]} or a bare
// list of 4x4 matrices (frame i = index i). Frames increase; optional "ok", "rms_m",
// "markers_used" per frame (written by write_object_poses_json) are read back.
std::vector<ObjectPoseFrame> read_object_poses_json(const std::string& path);
void write_object_poses_json(const std::string& path, const std::vector<ObjectPoseFrame>& poses);

}  // namespace oakink::annotate
