#include "oakink/learn/samples.hpp"

#include <cmath>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/geom/sdf.hpp"

namespace oakink::learn {

Normalization category_normalization(const std::vector<const geom::Mesh*>& meshes, double margin) {
  require(margin >= 1.0, "category_normalization: margin must be >= 1");
  geom::AABB box;
  for (const geom::Mesh* m : meshes)
    if (m && m->num_vertices() > 0) box.extend(geom::bounding_box(*m));
  require(box.valid(), "category_normalization: needs at least one non-empty mesh");
  Normalization n;
  n.centre_m = box.center();
  double radius = 0;
  for (const geom::Mesh* m : meshes)
    if (m)
      for (int i = 0; i < m->num_vertices(); ++i)
        radius = std::max(radius, (m->vertex(i) - n.centre_m).norm());
  require(radius > 0, "category_normalization: the meshes have zero extent");
  n.scale_per_m = 1.0 / (margin * radius);
  return n;
}

SdfSamples sample_sdf(const geom::Mesh& mesh_m, const Normalization& normalization,
                      const SampleOptions& options, const std::string& id) {
  const std::string what = "sample_sdf" + (id.empty() ? std::string() : " (" + id + ")");
  require(options.count >= 1, what + ": count must be >= 1");
  require(options.near_surface_fraction >= 0 && options.near_surface_fraction <= 1,
          what + ": near_surface_fraction must be in [0, 1]");
  require(options.variance > 0 && options.second_variance > 0, what + ": variances must be > 0");
  require(normalization.scale_per_m > 0 && std::isfinite(normalization.scale_per_m),
          what + ": normalization scale must be positive and finite");
  require(!mesh_m.empty(), what + ": the mesh is empty");
  const geom::TopologyReport topo = geom::check_topology(mesh_m);
  require(topo.watertight, what + ": the mesh is not watertight (" + topo.summary() +
                               "); repair it first with `oakink mesh watertight`");

  const int near = int(std::lround(options.count * options.near_surface_fraction));
  const int uniform = options.count - near;
  const int surface = (near + 1) / 2;  // each surface point gives two perturbed samples

  std::mt19937_64 rng(options.seed ^ 0x5dee7d5dfULL);
  geom::MatX3d P(options.count, 3);
  if (surface > 0) {
    const geom::SurfaceSamples s = geom::sample_uniform(mesh_m, surface, options.seed);
    std::normal_distribution<double> n1(0.0, std::sqrt(options.variance));
    std::normal_distribution<double> n2(0.0, std::sqrt(options.second_variance));
    int row = 0;
    for (int i = 0; i < surface && row < near; ++i) {
      const geom::Vec3 q = normalization.to_unit(s.points.row(i).transpose());
      P.row(row++) = (q + geom::Vec3(n1(rng), n1(rng), n1(rng))).transpose();
      if (row < near) P.row(row++) = (q + geom::Vec3(n2(rng), n2(rng), n2(rng))).transpose();
    }
  }
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < uniform; ++i) P.row(near + i) << u(rng), u(rng), u(rng);

  geom::MatX3d P_m(options.count, 3);
  for (int i = 0; i < options.count; ++i) P_m.row(i) = normalization.to_metres(P.row(i).transpose()).transpose();
  const geom::SignedDistance sdf(mesh_m, geom::SignMethod::PseudoNormal);
  const Eigen::VectorXd d_m = sdf(P_m);

  SdfSamples out;
  out.id = id;
  out.points.resize(std::size_t(options.count) * 3);
  out.sdf.resize(std::size_t(options.count));
  for (int i = 0; i < options.count; ++i) {
    for (int k = 0; k < 3; ++k) out.points[std::size_t(i) * 3 + k] = float(P(i, k));
    out.sdf[std::size_t(i)] = float(d_m[i] * normalization.scale_per_m);
  }
  return out;
}

}  // namespace oakink::learn
