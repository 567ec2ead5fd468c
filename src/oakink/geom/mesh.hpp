#pragma once
// The triangle mesh type every module shares. Units: metres.
#include <Eigen/Dense>
#include <limits>
#include <string>
#include <vector>

namespace oakink::geom {

using Vec3 = Eigen::Vector3d;
using Vec3i = Eigen::Vector3i;
// #rows by 3, row-major so that a row is one point / one triangle in memory.
using MatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A triangle mesh.
//   V: #V by 3 vertex positions (m)
//   F: #F by 3 vertex indices, counter-clockwise seen from outside for closed meshes
//   N: optional #V by 3 unit vertex normals (empty when absent)
//   labels: optional #V integer labels (part ids, hand regions); empty when absent
//   colors: optional #V by 3 RGB in [0, 1]; empty when absent
struct Mesh {
  MatX3d V;
  MatX3i F;
  MatX3d N;
  std::vector<int> labels;
  MatX3d colors;

  int num_vertices() const { return int(V.rows()); }
  int num_faces() const { return int(F.rows()); }
  bool empty() const { return V.rows() == 0 || F.rows() == 0; }
  Vec3 vertex(int i) const { return V.row(i).transpose(); }
  // The three corners of face f.
  void triangle(int f, Vec3& a, Vec3& b, Vec3& c) const {
    a = V.row(F(f, 0)).transpose();
    b = V.row(F(f, 1)).transpose();
    c = V.row(F(f, 2)).transpose();
  }
};

// Axis-aligned box; min > max componentwise when empty.
struct AABB {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const AABB& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
  bool valid() const { return (min.array() <= max.array()).all(); }
  Vec3 center() const { return 0.5 * (min + max); }
  Vec3 extent() const { return max - min; }
  // Squared distance from p to the box (0 inside).
  double squared_distance(const Vec3& p) const {
    Vec3 d = (min - p).cwiseMax(p - max).cwiseMax(Vec3::Zero());
    return d.squaredNorm();
  }
};

// Checks indices are in range and coordinates finite; throws InvalidInputError naming `what`.
void validate(const Mesh& mesh, const std::string& what = "mesh");

// Per-face unit normals (#F by 3); zero rows for degenerate faces.
MatX3d face_normals(const Mesh& mesh);
// Area-weighted vertex normals (#V by 3), unit length (zero for isolated vertices).
MatX3d vertex_normals(const Mesh& mesh);
// Fills mesh.N with vertex_normals(mesh).
void compute_normals(Mesh& mesh);

// Applies x -> R x + t to vertices (and rotates normals).
void transform(Mesh& mesh, const Eigen::Matrix3d& R, const Vec3& t);
// Uniform scale about the origin.
void scale(Mesh& mesh, double s);
// Concatenates meshes (faces re-indexed; labels/colors kept only if all inputs have them).
Mesh concatenate(const std::vector<const Mesh*>& meshes);
// Merges vertices closer than tol_m (e.g. texture seams); faces that collapse are dropped.
// Returns the number of vertices removed.
int weld_vertices(Mesh& mesh, double tol_m = 1e-7);
// Removes vertices no face uses; keeps per-vertex attributes aligned.
int remove_unreferenced_vertices(Mesh& mesh);
// Flips the orientation of every face.
void flip_faces(Mesh& mesh);

}  // namespace oakink::geom
