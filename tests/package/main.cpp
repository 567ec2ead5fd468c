// A user of the installed package: the open hand at rest and a signed distance to it.
#include <cstdio>

#include "oakink/core/version.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"

int main() {
  using namespace oakink;
  const hand::HandLayer layer(hand::open_hand());
  hand::HandOutput out = layer.make_output();
  const hand::Pose48 pose = hand::Pose48::Zero();
  layer.forward(pose, Eigen::VectorXd(), Eigen::Vector3d::Zero(), out);
  geom::Mesh mesh;
  mesh.V = out.verts;
  mesh.F = layer.model().faces;
  geom::MatX3d wrist(1, 3);
  wrist.row(0) = out.keypoints.row(0);
  const double d = geom::signed_distance(mesh, wrist)[0];
  std::printf("package %s library %s vertices %d keypoints %d wrist_inside %d\n", OAKINK_PACKAGE_VERSION, kVersion,
              layer.num_vertices(), int(out.keypoints.rows()), d < 0 ? 1 : 0);
  return 0;
}
