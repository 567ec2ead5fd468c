#include "oakink/gen/bps.hpp"

#include <cmath>
#include <cstring>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/core/npy.hpp"

namespace oakink::gen {

geom::MatX3d generate_bps_basis(std::uint64_t seed, int count, double radius_m) {
  require(count >= 0 && radius_m > 0, "generate_bps_basis: count must be >= 0 and radius_m > 0");
  std::mt19937_64 rng(seed);
  const auto u = [&rng] { return double(rng() >> 11) * 0x1.0p-53; };
  geom::MatX3d basis(count, 3);
  for (int i = 0; i < count; ++i) {
    double x, y, z, s;
    do {
      x = 2 * u() - 1;
      y = 2 * u() - 1;
      z = 2 * u() - 1;
      s = x * x + y * y + z * z;
    } while (s < 1e-6 || s > 1);
    const double norm = std::sqrt(s);
    const double r = radius_m * std::sqrt(u());
    basis(i, 0) = x / norm * r;
    basis(i, 1) = y / norm * r;
    basis(i, 2) = z / norm * r;
  }
  return basis;
}

const geom::MatX3d& default_bps_basis() {
  static const geom::MatX3d basis = generate_bps_basis(kBpsSeed, kBpsSize, kBpsRadius_m);
  return basis;
}

geom::MatX3d load_bps_basis(const std::string& npz_path) {
  const NpyArray a = read_npz_array(npz_path, "basis");
  require_shape(a, {kBpsSize, 3}, npz_path + ":basis (the BPS basis)");
  geom::MatX3d basis(kBpsSize, 3);
  for (int i = 0; i < kBpsSize * 3; ++i) {
    if (!std::isfinite(a.values[std::size_t(i)]))
      throw IOError(npz_path + ":basis: non-finite value at point " + std::to_string(i / 3));
    basis(i / 3, i % 3) = a.values[std::size_t(i)];
  }
  return basis;
}

std::uint64_t bps_fingerprint(const geom::MatX3d& basis) {
  std::uint64_t h = 1469598103934665603ULL;
  for (Eigen::Index i = 0; i < basis.rows(); ++i)
    for (int c = 0; c < 3; ++c) {
      std::uint64_t bits;
      const double v = basis(i, c);
      std::memcpy(&bits, &v, 8);
      for (int k = 0; k < 8; ++k) h = (h ^ ((bits >> (8 * k)) & 0xff)) * 1099511628211ULL;
    }
  return h;
}

Eigen::VectorXd bps_distances(const geom::MatX3d& basis, const geom::KdTree& object_points) {
  require(object_points.points().rows() >= 1, "bps_distances: the object has no points");
  Eigen::VectorXd d(basis.rows());
  for (Eigen::Index j = 0; j < basis.rows(); ++j) {
    double sq = 0;
    object_points.nearest(basis.row(j).transpose(), &sq);
    d[j] = std::sqrt(sq);
  }
  return d;
}

Eigen::VectorXd bps_distances(const geom::MatX3d& basis, const geom::MatX3d& object_points) {
  require(object_points.rows() >= 1, "bps_distances: the object has no points");
  return bps_distances(basis, geom::KdTree(object_points));
}

PreparedObject prepare_object(const geom::Mesh& mesh, const ObjectOptions& options) {
  require(options.num_points >= 1, "prepare_object: num_points must be >= 1");
  require(options.rescale_above_m >= 0 && options.rescaled_max_abs_m > 0,
          "prepare_object: rescale_above_m must be >= 0 and rescaled_max_abs_m > 0");
  geom::validate(mesh, "object mesh");
  require(!mesh.empty(), "prepare_object: the object mesh has no faces");
  PreparedObject out;
  const double max_abs = mesh.V.cwiseAbs().maxCoeff();
  if (options.rescale_above_m > 0 && max_abs > options.rescale_above_m) out.scale = options.rescaled_max_abs_m / max_abs;
  out.center_m = 0.5 * (mesh.V.colwise().minCoeff() + mesh.V.colwise().maxCoeff()).transpose();
  geom::Mesh m = mesh;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) = out.to_object(mesh.vertex(int(v))).transpose();
  out.points = geom::sample_uniform(m, options.num_points, options.seed).points;
  return out;
}

}  // namespace oakink::gen
