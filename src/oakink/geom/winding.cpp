#include "oakink/geom/winding.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/geom/bvh.hpp"

namespace oakink::geom {

namespace {

constexpr double kInv4Pi = 1.0 / (4 * std::numbers::pi);

// Signed solid angle of triangle (a, b, c) seen from p (Van Oosterom & Strackee 1983):
// tan(omega / 2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|), corners relative
// to p. Positive when p sees the triangle counter-clockwise (p behind the face).
inline double solid_angle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 A = a - p, B = b - p, C = c - p;
  const double la = A.norm(), lb = B.norm(), lc = C.norm();
  const double num = A.dot(B.cross(C));
  const double den = la * lb * lc + A.dot(B) * lc + B.dot(C) * la + C.dot(A) * lb;
  return 2 * std::atan2(num, den);
}

}  // namespace

double winding_number_exact(const Mesh& mesh, const Vec3& p) {
  validate(mesh, "winding_number_exact mesh");
  double sum = 0;
  Vec3 a, b, c;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    mesh.triangle(f, a, b, c);
    sum += solid_angle(p, a, b, c);
  }
  return sum * kInv4Pi;
}

// Barill et al. 2018, "Fast winding numbers for soups and clouds": each BVH node stores a
// Taylor expansion of its triangles' double-layer potential about their area-weighted centre
// c. Far from the node (|c - q| > beta * radius) it replaces the exact sum. With
// phi(x) = 1 / |x - q| the integrand is -n . grad phi(x); expanding grad phi about c gives
//   4 pi w ~= -N . d1 - C : d2 - 1/2 D : d3,   d_k = k-th derivatives of phi at c, s = c - q:
//   -N . d1 = N . s / |s|^3                                   (dipole, first order)
//   C : d2  = (3 s^T C s - |s|^2 tr C) / |s|^5                 (second order)
//   D : d3  = -15 D(s, s, s) / |s|^7 + 3 (2 D_iik + D_kii) s_k / |s|^5   (third order)
// with N = sum a_t n_t, C_ij = sum a_t n_i (x_t - c)_j (x_t the centroid: the exact first
// moment), D_ijk = sum a_t n_i M_jk, M the exact second moment of the triangle about c:
// (1/12) (sum of y y^T over the corners + 9 ybar ybar^T). These are Barill's three terms
// (their p = 2); with beta = 2 the error is a few 1e-3 at worst.
struct WindingNumber::Impl {
  struct Cluster {
    Vec3 center = Vec3::Zero();
    Vec3 normal_area = Vec3::Zero();          // N (m^2)
    Eigen::Matrix3d moment = Eigen::Matrix3d::Zero();  // C (m^3)
    // D as three symmetric matrices D_i = D_i.. (m^4)
    std::array<Eigen::Matrix3d, 3> moment2{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(),
                                           Eigen::Matrix3d::Zero()};
    double radius = 0;                        // max distance from center to a corner (m)
  };

  Impl(const Mesh& mesh, double beta_in) : bvh(mesh), beta(beta_in) {
    const auto& nodes = bvh.nodes();
    const auto& order = bvh.leaf_faces();
    const int nf = int(order.size());
    std::vector<Vec3> centroid(nf), vector_area(nf);
    std::vector<double> area(nf);
    for (int i = 0; i < nf; ++i) {  // indexed by leaf position
      Vec3 a, b, c;
      mesh.triangle(order[i], a, b, c);
      centroid[i] = (a + b + c) / 3;
      vector_area[i] = 0.5 * (b - a).cross(c - a);
      area[i] = vector_area[i].norm();
    }
    // Leaf-position range of each subtree: children follow their parent in the array, so a
    // reverse sweep sees both children first.
    const int nn = int(nodes.size());
    std::vector<std::pair<int, int>> range(nn);
    clusters.resize(nn);
    for (int n = nn - 1; n >= 0; --n) {
      const auto& node = nodes[n];
      range[n] = node.count > 0 ? std::pair{node.first, node.first + node.count}
                                : std::pair{range[n + 1].first, range[node.first].second};
      Cluster& cl = clusters[n];
      double total_area = 0;
      Vec3 weighted = Vec3::Zero();
      for (int i = range[n].first; i < range[n].second; ++i) {
        total_area += area[i];
        weighted += area[i] * centroid[i];
        cl.normal_area += vector_area[i];
      }
      cl.center = total_area > 0 ? Vec3(weighted / total_area) : node.box.center();
      double r2 = 0;
      for (int i = range[n].first; i < range[n].second; ++i) {
        cl.moment += vector_area[i] * (centroid[i] - cl.center).transpose();
        Eigen::Matrix3d second = 9 * (centroid[i] - cl.center) * (centroid[i] - cl.center).transpose();
        for (int k = 0; k < 3; ++k) {
          const Vec3 y = bvh.vertices().row(bvh.faces()(order[i], k)).transpose() - cl.center;
          second += y * y.transpose();
          r2 = std::max(r2, y.squaredNorm());
        }
        for (int k = 0; k < 3; ++k) cl.moment2[k] += (vector_area[i][k] / 12) * second;
      }
      cl.radius = std::sqrt(r2);
    }
  }

  double evaluate(const Vec3& q) const {
    const auto& nodes = bvh.nodes();
    const auto& order = bvh.leaf_faces();
    const MatX3d& V = bvh.vertices();
    const MatX3i& F = bvh.faces();
    std::array<int, 128> stack;  // the BVH depth is bounded well below this
    int top = 0;
    stack[top++] = 0;
    double sum = 0;
    while (top > 0) {
      const int n = stack[--top];
      const Cluster& cl = clusters[n];
      const Vec3 s = cl.center - q;
      const double d2 = s.squaredNorm();
      if (d2 > beta * beta * cl.radius * cl.radius) {
        const double d = std::sqrt(d2), inv_d3 = 1 / (d2 * d), inv_d5 = inv_d3 / d2;
        sum += cl.normal_area.dot(s) * inv_d3 -
               (3 * s.dot(cl.moment * s) - d2 * cl.moment.trace()) * inv_d5;
        double sds = 0, lin = 0;
        for (int k = 0; k < 3; ++k) {
          const Vec3 ds = cl.moment2[k] * s;
          sds += s[k] * s.dot(ds);
          lin += 2 * ds[k] + cl.moment2[k].trace() * s[k];
        }
        const double third = -15 * sds * inv_d5 / d2 + 3 * lin * inv_d5;
        sum -= 0.5 * third;
        continue;
      }
      const auto& node = nodes[n];
      if (node.count > 0) {
        for (int i = node.first; i < node.first + node.count; ++i) {
          const int f = order[i];
          sum += solid_angle(q, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(),
                             V.row(F(f, 2)).transpose());
        }
        continue;
      }
      stack[top++] = node.first;
      stack[top++] = n + 1;
    }
    return sum * kInv4Pi;
  }

  Bvh bvh;
  double beta;
  std::vector<Cluster> clusters;  // one per BVH node
};

WindingNumber::WindingNumber(const Mesh& mesh, double beta) {
  require(std::isfinite(beta) && beta > 0,
          "WindingNumber: beta must be a positive number (2 is a good default), got " +
              std::to_string(beta));
  impl_ = std::make_unique<Impl>(mesh, beta);
}
WindingNumber::~WindingNumber() = default;
WindingNumber::WindingNumber(WindingNumber&&) noexcept = default;
WindingNumber& WindingNumber::operator=(WindingNumber&&) noexcept = default;

double WindingNumber::operator()(const Vec3& p) const { return impl_->evaluate(p); }

const Bvh& WindingNumber::bvh() const { return impl_->bvh; }

}  // namespace oakink::geom
