#pragma once
// Pictures of dataset samples with their annotations drawn, to look at an export (or a
// prediction) before trusting it: the colour image, the hand mesh's outline (the silhouette
// of hand_v's triangles, or its vertices as dots without faces) in white, the 21-joint
// skeleton (hand_j) in green, a predicted skeleton in red, and the object's box (the 8
// corners of the AABB-centred mesh under obj_transf, trimesh order) in yellow.
#include <optional>

#include "oakink/image/layout.hpp"
#include "oakink/render/image.hpp"

namespace oakink::image {

struct OverlayOptions {
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>* hand_faces = nullptr;  // the model's, when hand_v has its vertices
  const Joints21* predicted = nullptr;          // a prediction to draw beside the truth
  bool object_box = true;                       // needs the object's mesh in obj/
};

// The sample's picture with the layers above. \throws IOError when the image or an
// annotation is missing
render::Image sample_overlay(const Dataset& data, const SampleKey& key, const OverlayOptions& options = {});

}  // namespace oakink::image
