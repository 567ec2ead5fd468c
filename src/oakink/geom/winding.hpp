#pragma once
// Generalised winding number (Jacobson et al. 2013): ~1 inside, ~0 outside, robust on open
// and self-intersecting scans. Exact: sum of solid angles. Fast: a hierarchy with dipole
// (first-order) far-field approximation (Barill et al. 2018), accuracy set by beta.
#include <memory>

#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

// Exact winding number at p: O(#F).
double winding_number_exact(const Mesh& mesh, const Vec3& p);

class WindingNumber {
 public:
  // beta: the far-field approximation is used for clusters at distance > beta * cluster radius.
  // \pre mesh has at least one face
  explicit WindingNumber(const Mesh& mesh, double beta = 2.0);
  ~WindingNumber();
  WindingNumber(WindingNumber&&) noexcept;
  WindingNumber& operator=(WindingNumber&&) noexcept;
  double operator()(const Vec3& p) const;
  bool inside(const Vec3& p) const { return (*this)(p) > 0.5; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::geom
