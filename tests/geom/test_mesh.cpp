#include <gtest/gtest.h>

#include "oakink/core/errors.hpp"
#include "oakink/geom/mesh.hpp"

using namespace oakink::geom;

namespace {
Mesh two_triangles_with_seam() {
  Mesh m;
  m.V.resize(6, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0,  //
      1, 0, 0, 1, 1, 0, 0, 1, 0;      // two vertices duplicated at the seam
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 3, 4, 5;
  return m;
}
}  // namespace

TEST(Mesh, WeldMergesSeamVertices) {
  Mesh m = two_triangles_with_seam();
  EXPECT_EQ(weld_vertices(m), 2);
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.F(1, 0), 1);
  EXPECT_EQ(m.F(1, 2), 2);
}

TEST(Mesh, ValidateRejectsOutOfRangeAndNaN) {
  Mesh m = two_triangles_with_seam();
  m.F(1, 2) = 9;
  EXPECT_THROW(validate(m), oakink::InvalidInputError);
  m = two_triangles_with_seam();
  m.V(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate(m), oakink::InvalidInputError);
}

TEST(Mesh, RemoveUnreferencedKeepsLabelsAligned) {
  Mesh m = two_triangles_with_seam();
  m.labels = {0, 1, 2, 3, 4, 5};
  m.F.conservativeResize(1, 3);
  EXPECT_EQ(remove_unreferenced_vertices(m), 3);
  EXPECT_EQ(m.labels, (std::vector<int>{0, 1, 2}));
}

TEST(Mesh, NormalsOfPlaneFacePlusZ) {
  Mesh m = two_triangles_with_seam();
  MatX3d N = vertex_normals(m);
  for (int i = 0; i < N.rows(); ++i) EXPECT_NEAR(N(i, 2), 1.0, 1e-12);
}
