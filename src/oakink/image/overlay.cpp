#include "oakink/image/overlay.hpp"

#include <algorithm>
#include <cmath>

#include "oakink/annotate/fit.hpp"
#include "oakink/annotate/overlay.hpp"
#include "oakink/render/raster.hpp"

namespace oakink::image {

namespace {

using Vec2 = Eigen::Vector2d;

// uv = (K X)[:2] / z, as the toolkit projects.
bool project(const Eigen::Matrix3d& K, const Eigen::Vector3d& X, Vec2& uv) {
  if (X.z() < 1e-3) return false;
  const Eigen::Vector3d p = K * X;
  uv = p.head<2>() / p.z();
  return true;
}

// The hand's silhouette (pixel centres) by the project's rasteriser, in the camera frame.
render::Image silhouette(const Points& V, const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>& F,
                         const Eigen::Matrix3d& K, int w, int h) {
  geom::Mesh mesh;
  mesh.V = V;
  mesh.F = F;
  render::Scene scene;
  scene.add(mesh);
  render::Camera cam;  // identity pose: V is in the camera frame
  cam.intrinsics.fx = K(0, 0);
  cam.intrinsics.fy = K(1, 1);
  cam.intrinsics.cx = K(0, 2) + 0.5;  // pixel centres, as annotate's CaptureCamera::render_camera
  cam.intrinsics.cy = K(1, 2) + 0.5;
  cam.intrinsics.width = w;
  cam.intrinsics.height = h;
  return render::render_mask(scene, cam);
}

}  // namespace

render::Image sample_overlay(const Dataset& data, const SampleKey& k, const OverlayOptions& o) {
  render::Image img = render::read_png(data.image_path(k), 3);
  const Eigen::Matrix3d K = data.intrinsics(k);
  const Points V = data.hand_verts(k);
  const int w = img.width, h = img.height;
  const render::Color white(1, 1, 1);
  if (o.hand_faces && o.hand_faces->size() && o.hand_faces->maxCoeff() < V.rows()) {
    const render::Image m = silhouette(V, *o.hand_faces, K, w, h);
    const auto& in = m.data;
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        const std::size_t i = std::size_t(y) * w + x;
        if (in[i] && (!in[i - 1] || !in[i + 1] || !in[i - std::size_t(w)] || !in[i + std::size_t(w)])) img.set(x, y, white);
      }
  } else {
    for (int i = 0; i < V.rows(); i += 2) {
      Vec2 uv;
      if (project(K, V.row(i).transpose(), uv)) annotate::draw_disc(img, uv, 0.8, white);
    }
  }
  if (o.object_box) {
    const SequenceId seq = SequenceId::parse(k.seq_id());
    const Corners8 c = box_corners(data.object_mesh(seq.object), data.object_transform(k));
    static const int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                     {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : edges) {
      Vec2 a, b;
      if (project(K, c.row(e[0]).transpose(), a) && project(K, c.row(e[1]).transpose(), b))
        annotate::draw_line(img, a, b, render::Color(1.0f, 0.85f, 0.1f), 2);
    }
  }
  auto skeleton = [&](const Joints21& J, const render::Color& colour) {
    for (const auto& [a, b] : annotate::keypoint_bones()) {
      Vec2 pa, pb;
      if (project(K, J.row(a).transpose(), pa) && project(K, J.row(b).transpose(), pb))
        annotate::draw_line(img, pa, pb, colour, 2);
    }
    for (int j = 0; j < 21; ++j) {
      Vec2 p;
      if (project(K, J.row(j).transpose(), p)) annotate::draw_disc(img, p, 2.5, colour);
    }
  };
  skeleton(data.hand_joints(k), render::Color(0.1f, 0.8f, 0.2f));
  if (o.predicted) skeleton(*o.predicted, render::Color(0.9f, 0.1f, 0.1f));
  return img;
}

}  // namespace oakink::image
