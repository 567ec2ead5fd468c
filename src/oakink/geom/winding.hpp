#pragma once
// Generalised winding number (Jacobson et al. 2013): ~1 inside, ~0 outside, robust on open
// and self-intersecting scans. Exact: sum of solid angles (Van Oosterom & Strackee), O(#F).
// Fast: a BVH whose nodes carry the far-field expansion of Barill et al. 2018 (the dipole
// term plus the second- and third-order terms), used for nodes farther than beta times their
// radius; exact solid angles near the query. Absolute error a few 1e-3 at beta = 2.
#include <memory>

#include "oakink/geom/bvh.hpp"
#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

// Exact winding number at p: O(#F). \pre mesh passes validate()
double winding_number_exact(const Mesh& mesh, const Vec3& p);

// Immutable after construction; queries are thread-safe. Keeps its own copy of the mesh.
class WindingNumber {
 public:
  // beta: the far-field approximation is used for clusters at distance > beta * cluster radius.
  // \pre mesh has at least one face and passes validate(); beta > 0
  explicit WindingNumber(const Mesh& mesh, double beta = 2.0);
  ~WindingNumber();
  WindingNumber(WindingNumber&&) noexcept;
  WindingNumber& operator=(WindingNumber&&) noexcept;
  // Winding number at p (dimensionless): the number of times the surface wraps around p.
  double operator()(const Vec3& p) const;
  // Inside when the winding number exceeds 1/2.
  bool inside(const Vec3& p) const { return (*this)(p) > 0.5; }
  // The tree it walks (shared by SignedDistance for the distance part).
  const Bvh& bvh() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::geom
