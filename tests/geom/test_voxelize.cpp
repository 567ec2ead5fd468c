#include <gtest/gtest.h>

#include <cmath>

#include "oakink/core/errors.hpp"
#include "oakink/geom/voxelize.hpp"
#include "shapes.hpp"

using namespace oakink::geom;

namespace {

// Number of voxel centres origin + pitch * i (0 <= i < n) in [lo, hi].
int centres_in(double origin, double pitch, int n, double lo, double hi) {
  int c = 0;
  for (int i = 0; i < n; ++i) {
    const double x = origin + pitch * i;
    c += (x > lo && x < hi) ? 1 : 0;
  }
  return c;
}

double mesh_volume(const Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

// Brute-force inside test: parity of crossings of a ray in a generic direction.
bool inside_brute(const Mesh& m, const Vec3& p) {
  const Vec3 d = Vec3(0.2311, -0.4173, 0.8786).normalized();
  int n = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    Vec3 a, b, c;
    m.triangle(f, a, b, c);
    // Moeller-Trumbore.
    const Vec3 e1 = b - a, e2 = c - a, h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-300) continue;
    const Vec3 s = p - a;
    const double u = s.dot(h) / det;
    const Vec3 q = s.cross(e1);
    const double v = d.dot(q) / det;
    const double t = e2.dot(q) / det;
    if (u >= 0 && v >= 0 && u + v <= 1 && t > 0) ++n;
  }
  return n % 2 == 1;
}

}  // namespace

TEST(Voxelize, AlignedBoxCountIsExact) {
  const Mesh box = shapes::make_box(Vec3(0.1, 0.0, -0.2), Vec3(0.5, 0.3, 0.4));
  for (double pitch : {0.1, 0.05, 0.025, 0.02}) {
    const VoxelGrid g = voxelize_solid(box, pitch);
    EXPECT_EQ(g.nx, int(std::lround(0.4 / pitch)));
    EXPECT_EQ(g.ny, int(std::lround(0.3 / pitch)));
    EXPECT_EQ(g.nz, int(std::lround(0.6 / pitch)));
    EXPECT_EQ(g.count(), std::size_t(g.nx) * g.ny * g.nz) << "pitch " << pitch;
    EXPECT_NEAR(g.volume_m3(), 0.4 * 0.3 * 0.6, 1e-12);
  }
}

TEST(Voxelize, CentresExactlyOnFaceDiagonalsAreCountedOnce) {
  // Binary-exact cube and pitch: every centre with i == j sits exactly on a face diagonal
  // of the triangulated top and bottom faces.
  const Mesh cube = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const VoxelGrid g = voxelize_solid(cube, 0.125);
  EXPECT_EQ(g.nx, 8);
  EXPECT_EQ(g.count(), 512u);
  // Centres exactly on the cube's faces, edges and vertices: two tiny boxes stretch the
  // bounding box to [-0.125, 1.125]^3 so that the 5^3 centres are 0, 0.25, ..., 1. Ties
  // resolve as the half-open box [0, 1)^3 (columns perturbed towards +x, +y; a crossing at
  // the centre's own height counts as below it): 4^3 centres.
  const Mesh lo = shapes::make_box(Vec3::Constant(-0.125), Vec3::Constant(-0.0625));
  const Mesh hi = shapes::make_box(Vec3::Constant(1.0625), Vec3::Constant(1.125));
  const Mesh all = concatenate({&cube, &lo, &hi});
  const VoxelGrid h = voxelize_solid(all, 0.25);
  ASSERT_EQ(h.nx, 5);
  EXPECT_EQ(h.origin, Vec3::Zero());
  EXPECT_EQ(h.count(), 64u);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i)
        EXPECT_EQ(h.occupied[i + 5 * (j + 5 * k)], i < 4 && j < 4 && k < 4) << i << " " << j << " " << k;
}

TEST(Voxelize, UnalignedBoxMatchesAnalyticCount) {
  const Vec3 lo(-0.013, 0.021, 0.0), hi(0.071, 0.05, 0.043);
  const Mesh box = shapes::make_box(lo, hi);
  for (double pitch : {0.007, 0.0033, 0.0021}) {
    const VoxelGrid g = voxelize_solid(box, pitch);
    // The grid covers the box.
    EXPECT_LE(g.origin.x() - 0.5 * pitch, lo.x());
    EXPECT_GE(g.origin.x() + (g.nx - 0.5) * pitch, hi.x());
    const std::size_t expect = std::size_t(centres_in(g.origin.x(), pitch, g.nx, lo.x(), hi.x())) *
                               centres_in(g.origin.y(), pitch, g.ny, lo.y(), hi.y()) *
                               centres_in(g.origin.z(), pitch, g.nz, lo.z(), hi.z());
    EXPECT_EQ(g.count(), expect) << "pitch " << pitch;
  }
}

TEST(Voxelize, SphereVolumeConverges) {
  const Mesh sphere = shapes::make_uv_sphere(Vec3(0.01, -0.02, 0.03), 0.04, 96, 192);
  const double exact = mesh_volume(sphere);
  double previous = 1;
  for (int res : {16, 32, 64, 128}) {
    const VoxelGrid g = voxelize_solid_resolution(sphere, res);
    EXPECT_EQ(g.nx, res);
    EXPECT_EQ(g.nz, res);
    const double err = std::abs(g.volume_m3() - exact) / exact;
    EXPECT_LT(err, previous + 1e-3) << "res " << res;
    previous = err;
  }
  EXPECT_LT(previous, 0.005);
}

TEST(Voxelize, TorusMatchesBruteForceRayParity) {
  Mesh torus = shapes::make_torus(0.05, 0.02, 40, 20);
  const VoxelGrid g = voxelize_solid_resolution(torus, 28);
  int mismatches = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const bool in = g.occupied[std::size_t(i) + std::size_t(g.nx) * (j + std::size_t(g.ny) * k)];
        mismatches += in != inside_brute(torus, g.origin + g.pitch * Vec3(i, j, k));
      }
  EXPECT_EQ(mismatches, 0);
  // The hole in the middle is empty.
  const MatX3d C = g.centers();
  ASSERT_EQ(std::size_t(C.rows()), g.count());
  for (Eigen::Index r = 0; r < C.rows(); ++r) EXPECT_GT(std::hypot(C(r, 0), C(r, 1)), 0.05 - 0.02 - 1e-9);
  // Orientation does not matter for either rule.
  flip_faces(torus);
  EXPECT_EQ(voxelize_solid_resolution(torus, 28).occupied, g.occupied);
  EXPECT_EQ(voxelize_solid_resolution(torus, 28, FillRule::Nonzero).occupied, g.occupied);
}

TEST(Voxelize, OverlappingBoxesParityVersusNonzero) {
  // Two unit boxes overlapping by half along x: parity keeps the symmetric difference,
  // non-zero winding the union.
  const Mesh a = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const Mesh b = shapes::make_box(Vec3(0.5, 0, 0), Vec3(1.5, 1, 1));
  const Mesh both = concatenate({&a, &b});
  const double pitch = 0.125;  // 12 x 8 x 8 cells
  const VoxelGrid parity = voxelize_solid(both, pitch);
  const VoxelGrid winding = voxelize_solid(both, pitch, FillRule::Nonzero);
  EXPECT_EQ(parity.nx, 12);
  EXPECT_EQ(winding.count(), 12u * 8 * 8);
  EXPECT_EQ(parity.count(), 8u * 8 * 8);
  EXPECT_NEAR(winding.volume_m3(), 1.5, 1e-12);
  EXPECT_NEAR(parity.volume_m3(), 1.0, 1e-12);
}

TEST(Voxelize, RejectsBadInput) {
  const Mesh box = shapes::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(voxelize_solid(box, 0.0), oakink::InvalidInputError);
  EXPECT_THROW(voxelize_solid(box, std::nan("")), oakink::InvalidInputError);
  EXPECT_THROW(voxelize_solid(box, 1e-9), oakink::InvalidInputError);
  EXPECT_THROW(voxelize_solid(Mesh{}, 0.1), oakink::InvalidInputError);
  EXPECT_THROW(voxelize_solid_resolution(box, 0), oakink::InvalidInputError);
}
