#pragma once
// SDF training samples for DeepSDF (Park et al. 2019) and the category-wide normalisation of
// OakInk. Samples live in the normalised frame of the category: x_n = (x - centre) * scale,
// where one centre and one scale serve every object of the category, so relative sizes are
// kept (a small mug stays smaller than a large one in the latent space's frame).
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"

namespace oakink::learn {

// Metres <-> the unit frame shared by one category.
struct Normalization {
  geom::Vec3 centre_m = geom::Vec3::Zero();  // subtracted first (m)
  double scale_per_m = 1.0;                  // then multiplied (1/m)
  geom::Vec3 to_unit(const geom::Vec3& p_m) const { return (p_m - centre_m) * scale_per_m; }
  geom::Vec3 to_metres(const geom::Vec3& p) const { return p / scale_per_m + centre_m; }
};

// One centre and one scale for all meshes: the centre of the union of their bounding boxes,
// and the scale that puts the farthest vertex of any mesh at radius 1 / margin (DeepSDF's
// per-shape unit-sphere normalisation with its 1.03 buffer, taken over the whole category).
// \pre at least one non-empty mesh; margin >= 1
Normalization category_normalization(const std::vector<const geom::Mesh*>& meshes, double margin = 1.03);

// DeepSDF's preprocessing (FACTS.md section 4): `count` samples per shape, 47/50 of them near
// the surface: area-uniform surface points each perturbed twice with Gaussian noise, once with
// variance 0.005 and once with variance 0.0005 (units of the normalised frame), the rest
// uniform in the cube [-1, 1]^3.
struct SampleOptions {
  int count = 500000;
  double near_surface_fraction = 47.0 / 50.0;
  double variance = 0.005;         // first noise level (normalised units^2)
  double second_variance = 0.0005; // second noise level
  std::uint64_t seed = 0;
};

// Signed distance samples of one shape in the normalised frame (negative inside).
struct SdfSamples {
  std::string id;                   // the object's id (for reports and code tables)
  std::vector<float> points;        // #S * 3, x y z interleaved, normalised frame
  std::vector<float> sdf;           // #S signed distances, normalised units
  int size() const { return int(sdf.size()); }
};

// Samples a closed mesh (metres) as above; distances from geom::SignedDistance with the exact
// pseudo-normal sign. Throws InvalidInputError when the mesh is empty or not watertight, or
// the options are out of range (count < 1, fraction outside [0, 1], variance <= 0).
SdfSamples sample_sdf(const geom::Mesh& mesh_m, const Normalization& normalization,
                      const SampleOptions& options = {}, const std::string& id = {});

}  // namespace oakink::learn
