#pragma once
// A differentiable hand layer in libtorch, for training the generators: the LBS of
// hand::HandLayer (layer.hpp: template + shape blend shapes, joints regressed from the shaped
// template, lrotmin pose blend shapes, kinematic tree, linear blend skinning, + translation)
// on batches, float32, with autograd through pose, shape and translation. Any MANO-structured
// model (MANO, 778 vertices; the open hand, 1,754) works.
//
// The torch side is private to the gen module (torch_internal.hpp); this header gives the
// Eigen view used by tests and tools: double in, float32 inside, double out.
#include <memory>

#include "oakink/hand/model.hpp"

namespace oakink::gen {

using hand::RowMatXd;

struct TorchHandOutput {
  RowMatXd verts;   // B x 3V: row b = (x0, y0, z0, x1, ...) of hand b (m)
  RowMatXd joints;  // B x 48: the 16 posed joints (m)
};

// The gradient of sum_{b,i} seed(b, i) * verts(b, i) (autograd) w.r.t. the inputs.
struct TorchHandGradient {
  RowMatXd pose;    // B x 48
  RowMatXd shape;   // B x #S
  RowMatXd transl;  // B x 3
};

class TorchHandLayer {
 public:
  // Copies the model's arrays into float32 tensors. \pre hand::validate(model) passes
  explicit TorchHandLayer(const hand::HandModel& model);
  ~TorchHandLayer();
  TorchHandLayer(TorchHandLayer&&) noexcept;
  TorchHandLayer& operator=(TorchHandLayer&&) noexcept;

  int num_vertices() const;
  int num_shape() const;

  // pose B x 48 axis-angle (root first, rad, mean already added), shape B x (up to #S) (the
  // missing columns are zeros; 0 columns: all zeros), transl B x 3 (m; 0 rows: zeros).
  // Rotations by Rodrigues' formula, its Taylor series below |r|^2 = 0.01 (exact gradient at
  // r = 0). \pre B >= 1, consistent sizes, finite values
  TorchHandOutput forward(const RowMatXd& pose, const RowMatXd& shape, const RowMatXd& transl) const;
  // Autograd gradient of <seed, verts> w.r.t. pose, shape (all #S columns, the missing ones
  // at 0) and transl; seed B x 3V, laid out as TorchHandOutput::verts.
  TorchHandGradient gradient(const RowMatXd& pose, const RowMatXd& shape, const RowMatXd& transl,
                             const RowMatXd& seed) const;

  struct Impl;  // torch_internal.hpp
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::gen
