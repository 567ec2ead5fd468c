#pragma once
// Meshes from latent codes (marching cubes on the decoded SDF, back in metres) and the
// Chamfer distance used to judge reconstructions.
#include <cstdint>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/learn/deepsdf.hpp"

namespace oakink::learn {

struct ReconstructOptions {
  int resolution = 64;  // grid nodes per axis over the normalised cube [-1, 1]^3 (>= 8)
  // Coarse to fine: decode every `coarse_step`-th node first, then the fine nodes only in
  // coarse cells that may hold surface (corner signs differ or some |sdf| is below half the
  // cell diagonal, dilated by one cell); elsewhere the sign cannot change and the coarse values
  // are interpolated. 1: decode every node. The resolution is rounded up to
  // k * coarse_step + 1.
  int coarse_step = 2;
  // Torch threads for decoding (see TrainOptions::threads). interpolation_path decodes this
  // many shapes at once instead, each on one thread (the same meshes, bit for bit).
  int threads = 1;
};

// The surface {f(code, x) = 0} in the object's metric frame (metres, the model's category
// normalisation undone): closed and outward (the grid border is forced outside). Empty when the
// code decodes to no inside. \pre code.size() == code_size, resolution >= 8, coarse_step >= 1
geom::Mesh reconstruct_mesh(const DeepSdf& model, const std::vector<float>& code,
                            const ReconstructOptions& options = {});

struct ChamferResult {
  double chamfer_mm = 0;  // (a_to_b_mm + b_to_a_mm) / 2
  double a_to_b_mm = 0;   // mean distance of samples of a to the nearest sample of b
  double b_to_a_mm = 0;
  int samples = 0;        // per mesh
};

// Symmetric Chamfer distance (mean nearest-neighbour distance, both ways, in mm) between
// area-uniform samples of two meshes in metres (geom::KdTree).
// \pre both meshes with positive area, samples >= 1
ChamferResult chamfer_distance(const geom::Mesh& a, const geom::Mesh& b, int samples = 20000,
                               std::uint64_t seed = 0);

}  // namespace oakink::learn
