#include "oakink/oak/implicit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/marching_cubes.hpp"
#include "oakink/oak/decimate.hpp"

namespace oakink::oak {

using geom::AABB;
using geom::Vec3;
using Eigen::Vector2d;

Frame Frame::along(const Vec3& a, const Vec3& b) {
  Frame f;
  Vec3 z = b - a;
  double len = z.norm();
  require(len > 0, "Frame::along: the two points coincide");
  z /= len;
  Vec3 helper = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 x = helper.cross(z).normalized();
  Vec3 y = z.cross(x);
  f.R.col(0) = x;
  f.R.col(1) = y;
  f.R.col(2) = z;
  f.t = a;
  return f;
}

Frame Frame::rotate(const Vec3& axis, double angle_rad, const Vec3& t) {
  Frame f;
  f.R = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  f.t = t;
  return f;
}

Frame Frame::at(const Vec3& t) {
  Frame f;
  f.t = t;
  return f;
}

namespace {

AABB transform_box(const Frame& f, const Vec3& lo, const Vec3& hi) {
  AABB b;
  for (int c = 0; c < 8; ++c) {
    Vec3 p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    b.extend(f.R * p + f.t);
  }
  return b;
}

double box_distance(const AABB& b, const Vec3& p) { return std::sqrt(b.squared_distance(p)); }

// Polynomial smooth minimum (quadratic); exact min when k == 0.
double smin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
double smax(double a, double b, double k) { return -smin(-a, -b, k); }

class Placed : public Implicit {
 public:
  Placed(const Frame& f, int part) : frame_(f), part_(part) {}
  FieldSample eval(const Vec3& p) const final { return {local(frame_.R.transpose() * (p - frame_.t)), part_}; }
  virtual double local(const Vec3& q) const = 0;

 protected:
  Frame frame_;
  int part_;
};

class RoundedCylinder final : public Placed {
 public:
  RoundedCylinder(const Frame& f, double r, double half_h, double rr, int part)
      : Placed(f, part), r_(r), h_(half_h), rr_(rr) {}
  double local(const Vec3& q) const override {
    Vector2d d(std::hypot(q.x(), q.y()) - r_ + rr_, std::abs(q.z() - h_) - h_ + rr_);
    return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm() - rr_;
  }
  AABB bounds() const override { return transform_box(frame_, Vec3(-r_, -r_, 0), Vec3(r_, r_, 2 * h_)); }

 private:
  double r_, h_, rr_;
};

class RoundCone final : public Implicit {
 public:
  RoundCone(const Vec3& a, const Vec3& b, double r1, double r2, int part) : a_(a), b_(b), r1_(r1), r2_(r2), part_(part) {}
  FieldSample eval(const Vec3& p) const override {
    // Inigo Quilez's exact round-cone distance.
    Vec3 ba = b_ - a_;
    double l2 = ba.squaredNorm();
    double rr = r1_ - r2_;
    double a2 = l2 - rr * rr;
    double il2 = 1.0 / l2;
    Vec3 pa = p - a_;
    double y = pa.dot(ba);
    double z = y - l2;
    double x2 = (pa * l2 - ba * y).squaredNorm();
    double y2 = y * y * l2;
    double z2 = z * z * l2;
    double k = (rr > 0 ? 1.0 : (rr < 0 ? -1.0 : 0.0)) * rr * rr * x2;
    double d;
    if ((z > 0 ? 1.0 : (z < 0 ? -1.0 : 0.0)) * a2 * z2 > k)
      d = std::sqrt(x2 + z2) * il2 - r2_;
    else if ((y > 0 ? 1.0 : (y < 0 ? -1.0 : 0.0)) * a2 * y2 < k)
      d = std::sqrt(x2 + y2) * il2 - r1_;
    else
      d = (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1_;
    return {d, part_};
  }
  AABB bounds() const override {
    AABB b;
    b.extend(a_ - Vec3::Constant(r1_));
    b.extend(a_ + Vec3::Constant(r1_));
    b.extend(b_ - Vec3::Constant(r2_));
    b.extend(b_ + Vec3::Constant(r2_));
    return b;
  }

 private:
  Vec3 a_, b_;
  double r1_, r2_;
  int part_;
};

class Capsule final : public Implicit {
 public:
  Capsule(const Vec3& a, const Vec3& b, double r, int part) : a_(a), b_(b), r_(r), part_(part) {}
  FieldSample eval(const Vec3& p) const override {
    Vec3 pa = p - a_, ba = b_ - a_;
    double h = std::clamp(pa.dot(ba) / ba.squaredNorm(), 0.0, 1.0);
    return {(pa - ba * h).norm() - r_, part_};
  }
  AABB bounds() const override {
    AABB b;
    b.extend(a_.cwiseMin(b_) - Vec3::Constant(r_));
    b.extend(a_.cwiseMax(b_) + Vec3::Constant(r_));
    return b;
  }

 private:
  Vec3 a_, b_;
  double r_;
  int part_;
};

class CappedCone final : public Implicit {
 public:
  CappedCone(const Vec3& a, const Vec3& b, double ra, double rb, int part) : a_(a), b_(b), ra_(ra), rb_(rb), part_(part) {}
  FieldSample eval(const Vec3& p) const override {
    // Inigo Quilez's exact capped-cone distance.
    double rba = rb_ - ra_;
    double baba = (b_ - a_).squaredNorm();
    double papa = (p - a_).squaredNorm();
    double paba = (p - a_).dot(b_ - a_) / baba;
    double x = std::sqrt(std::max(papa - paba * paba * baba, 0.0));
    double cax = std::max(0.0, x - (paba < 0.5 ? ra_ : rb_));
    double cay = std::abs(paba - 0.5) - 0.5;
    double k = rba * rba + baba;
    double f = std::clamp((rba * (x - ra_) + paba * baba) / k, 0.0, 1.0);
    double cbx = x - ra_ - f * rba;
    double cby = paba - f;
    double s = (cbx < 0.0 && cay < 0.0) ? -1.0 : 1.0;
    return {s * std::sqrt(std::min(cax * cax + cay * cay * baba, cbx * cbx + cby * cby * baba)), part_};
  }
  AABB bounds() const override {
    double r = std::max(ra_, rb_);
    AABB b;
    b.extend(a_.cwiseMin(b_) - Vec3::Constant(r));
    b.extend(a_.cwiseMax(b_) + Vec3::Constant(r));
    return b;
  }

 private:
  Vec3 a_, b_;
  double ra_, rb_;
  int part_;
};

class RoundedBox final : public Placed {
 public:
  RoundedBox(const Frame& f, const Vec3& half, double rr, int part) : Placed(f, part), h_(half), rr_(rr) {}
  double local(const Vec3& p) const override {
    Vec3 q = p.cwiseAbs() - h_ + Vec3::Constant(rr_);
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - rr_;
  }
  AABB bounds() const override { return transform_box(frame_, -h_, h_); }

 private:
  Vec3 h_;
  double rr_;
};

class Torus final : public Placed {
 public:
  Torus(const Frame& f, double R, double r, int part) : Placed(f, part), R_(R), r_(r) {}
  double local(const Vec3& p) const override { return Vector2d(std::hypot(p.x(), p.y()) - R_, p.z()).norm() - r_; }
  AABB bounds() const override {
    double o = R_ + r_;
    return transform_box(frame_, Vec3(-o, -o, -r_), Vec3(o, o, r_));
  }

 private:
  double R_, r_;
};

class Ellipsoid final : public Placed {
 public:
  Ellipsoid(const Frame& f, const Vec3& r, int part) : Placed(f, part), r_(r) {}
  double local(const Vec3& p) const override {
    double k0 = p.cwiseQuotient(r_).norm();
    double k1 = p.cwiseQuotient(r_.cwiseProduct(r_)).norm();
    if (k1 == 0) return -r_.minCoeff();
    return k0 * (k0 - 1.0) / k1;
  }
  AABB bounds() const override { return transform_box(frame_, -r_, r_); }

 private:
  Vec3 r_;
};

class Lathe final : public Placed {
 public:
  Lathe(const Frame& f, std::vector<Vector2d> v, int part) : Placed(f, part), v_(std::move(v)) {
    for (const auto& q : v_) {
      rmax_ = std::max(rmax_, q.x());
      zmin_ = std::min(zmin_, q.y());
      zmax_ = std::max(zmax_, q.y());
    }
  }
  double local(const Vec3& p3) const override {
    Vector2d p(std::hypot(p3.x(), p3.y()), p3.z());
    // Inigo Quilez's exact polygon distance with crossing-number sign.
    double d = std::numeric_limits<double>::infinity();
    double s = 1.0;
    const std::size_t n = v_.size();
    for (std::size_t i = 0, j = n - 1; i < n; j = i, ++i) {
      Vector2d e = v_[j] - v_[i];
      Vector2d w = p - v_[i];
      // Edges on the axis (r = 0 at both ends) are not surface in 3D: they count for the
      // sign only.
      if (v_[i].x() > 0 || v_[j].x() > 0) {
        Vector2d b = w - e * std::clamp(w.dot(e) / e.squaredNorm(), 0.0, 1.0);
        d = std::min(d, b.squaredNorm());
      }
      bool c1 = p.y() >= v_[i].y(), c2 = p.y() < v_[j].y(), c3 = e.x() * w.y() > e.y() * w.x();
      if ((c1 && c2 && c3) || (!c1 && !c2 && !c3)) s = -s;
    }
    return s * std::sqrt(d);
  }
  AABB bounds() const override { return transform_box(frame_, Vec3(-rmax_, -rmax_, zmin_), Vec3(rmax_, rmax_, zmax_)); }

 private:
  std::vector<Vector2d> v_;
  double rmax_ = 0, zmin_ = std::numeric_limits<double>::infinity(), zmax_ = -std::numeric_limits<double>::infinity();
};

class Union final : public Implicit {
 public:
  Union(std::vector<ImplicitPtr> s, double k) : s_(std::move(s)), k_(k) {
    for (const auto& c : s_) {
      boxes_.push_back(c->bounds());
      box_.extend(boxes_.back());
    }
    box_.min -= Vec3::Constant(k_);
    box_.max += Vec3::Constant(k_);
  }
  FieldSample eval(const Vec3& p) const override {
    // Children are evaluated nearest box first; a child whose box is farther than the current
    // value + k cannot change the (smooth) minimum (the box distance bounds its distance).
    constexpr std::size_t kMax = 64;
    std::size_t n = s_.size();
    double lb[kMax];
    std::size_t order[kMax];
    bool small = n <= kMax;
    FieldSample best{std::numeric_limits<double>::infinity(), -1};
    double raw_best = best.distance;
    if (small) {
      for (std::size_t i = 0; i < n; ++i) lb[i] = box_distance(boxes_[i], p), order[i] = i;
      std::sort(order, order + n, [&](std::size_t a, std::size_t b) { return lb[a] < lb[b]; });
    }
    for (std::size_t r = 0; r < n; ++r) {
      std::size_t i = small ? order[r] : r;
      if (small && lb[i] > best.distance + k_ && lb[i] > raw_best) break;
      FieldSample c = s_[i]->eval(p);
      if (c.distance < raw_best) raw_best = c.distance, best.part = c.part;
      best.distance = std::isinf(best.distance) ? c.distance : smin(best.distance, c.distance, k_);
    }
    return best;
  }
  AABB bounds() const override { return box_; }

 private:
  std::vector<ImplicitPtr> s_;
  std::vector<AABB> boxes_;
  AABB box_;
  double k_;
};

class Subtract final : public Implicit {
 public:
  Subtract(ImplicitPtr a, ImplicitPtr b, double k) : a_(std::move(a)), b_(std::move(b)), k_(k), bb_(b_->bounds()) {}
  FieldSample eval(const Vec3& p) const override {
    FieldSample a = a_->eval(p);
    // Far outside the cutter's box the cutter cannot matter.
    if (box_distance(bb_, p) > std::abs(a.distance) + k_) return a;
    FieldSample b = b_->eval(p);
    double d = smax(a.distance, -b.distance, k_);
    return {d, a.distance >= -b.distance ? a.part : b.part};
  }
  AABB bounds() const override { return a_->bounds(); }

 private:
  ImplicitPtr a_, b_;
  double k_;
  AABB bb_;
};

class Intersect final : public Implicit {
 public:
  Intersect(ImplicitPtr a, ImplicitPtr b, double k) : a_(std::move(a)), b_(std::move(b)), k_(k) {}
  FieldSample eval(const Vec3& p) const override {
    FieldSample a = a_->eval(p), b = b_->eval(p);
    return {smax(a.distance, b.distance, k_), a.distance >= b.distance ? a.part : b.part};
  }
  AABB bounds() const override {
    AABB x = a_->bounds(), y = b_->bounds();
    AABB o;
    o.min = x.min.cwiseMax(y.min);
    o.max = x.max.cwiseMin(y.max);
    return o;
  }

 private:
  ImplicitPtr a_, b_;
  double k_;
};

class Transformed final : public Implicit {
 public:
  Transformed(const Frame& f, ImplicitPtr s) : f_(f), s_(std::move(s)) {}
  FieldSample eval(const Vec3& p) const override { return s_->eval(f_.R.transpose() * (p - f_.t)); }
  AABB bounds() const override {
    AABB b = s_->bounds();
    return transform_box(f_, b.min, b.max);
  }

 private:
  Frame f_;
  ImplicitPtr s_;
};

class Scaled final : public Implicit {
 public:
  Scaled(ImplicitPtr s, const Vec3& k) : s_(std::move(s)), k_(k), m_(k.minCoeff()) {}
  FieldSample eval(const Vec3& p) const override {
    FieldSample f = s_->eval(p.cwiseQuotient(k_));
    return {f.distance * m_, f.part};
  }
  AABB bounds() const override {
    AABB b = s_->bounds();
    AABB o;
    o.extend(b.min.cwiseProduct(k_));
    o.extend(b.max.cwiseProduct(k_));
    return o;
  }

 private:
  ImplicitPtr s_;
  Vec3 k_;
  double m_;
};

class Paint final : public Implicit {
 public:
  Paint(ImplicitPtr s, ImplicitPtr r, int part) : s_(std::move(s)), r_(std::move(r)), part_(part), rb_(r_->bounds()) {}
  FieldSample eval(const Vec3& p) const override {
    FieldSample f = s_->eval(p);
    if (rb_.squared_distance(p) == 0 && r_->eval(p).distance < 0) f.part = part_;
    return f;
  }
  AABB bounds() const override { return s_->bounds(); }

 private:
  ImplicitPtr s_, r_;
  int part_;
  AABB rb_;
};

class Field final : public Implicit {
 public:
  Field(std::function<double(const Vec3&)> f, const AABB& b, int part) : f_(std::move(f)), b_(b), part_(part) {}
  FieldSample eval(const Vec3& p) const override { return {f_(p), part_}; }
  AABB bounds() const override { return b_; }

 private:
  std::function<double(const Vec3&)> f_;
  AABB b_;
  int part_;
};

class Relabel final : public Implicit {
 public:
  Relabel(ImplicitPtr s, int part) : s_(std::move(s)), part_(part) {}
  FieldSample eval(const Vec3& p) const override { return {s_->eval(p).distance, part_}; }
  AABB bounds() const override { return s_->bounds(); }

 private:
  ImplicitPtr s_;
  int part_;
};

void check_positive(double v, const char* what) {
  if (!(v > 0) || !std::isfinite(v)) throw InvalidInputError(std::string("implicit primitive: ") + what + " must be positive");
}

}  // namespace

ImplicitPtr capped_cylinder(const Vec3& a, const Vec3& b, double r, double rounding_m, int part) {
  check_positive(r, "cylinder radius");
  double half = 0.5 * (b - a).norm();
  check_positive(half, "cylinder length");
  double rr = std::clamp(rounding_m, 0.0, 0.999 * std::min(r, half));
  return std::make_shared<RoundedCylinder>(Frame::along(a, b), r, half, rr, part);
}

ImplicitPtr capsule(const Vec3& a, const Vec3& b, double r, int part) {
  check_positive(r, "capsule radius");
  if ((b - a).norm() == 0) return std::make_shared<Capsule>(a, a + Vec3(1e-9, 0, 0), r, part);
  return std::make_shared<Capsule>(a, b, r, part);
}

ImplicitPtr round_cone(const Vec3& a, const Vec3& b, double ra, double rb, int part) {
  check_positive(ra, "round cone radius");
  check_positive(rb, "round cone radius");
  double l = (b - a).norm();
  check_positive(l, "round cone length");
  // One sphere inside the other degenerates; a capsule-like cone needs |ra - rb| < length.
  if (std::abs(ra - rb) >= l) return capsule(a, b, std::max(ra, rb), part);
  return std::make_shared<RoundCone>(a, b, ra, rb, part);
}

ImplicitPtr cone(const Vec3& a, const Vec3& b, double ra, double rb, int part) {
  require(ra >= 0 && rb >= 0 && ra + rb > 0, "implicit primitive: cone radii must be >= 0, not both 0");
  check_positive((b - a).norm(), "cone length");
  return std::make_shared<CappedCone>(a, b, ra, rb, part);
}

ImplicitPtr rounded_box(const Frame& frame, const Vec3& half, double rounding_m, int part) {
  check_positive(half.minCoeff(), "box half extent");
  return std::make_shared<RoundedBox>(frame, half, std::clamp(rounding_m, 0.0, 0.999 * half.minCoeff()), part);
}

ImplicitPtr torus(const Frame& frame, double major_m, double minor_m, int part) {
  check_positive(major_m, "torus major radius");
  check_positive(minor_m, "torus minor radius");
  return std::make_shared<Torus>(frame, major_m, minor_m, part);
}

ImplicitPtr ellipsoid(const Frame& frame, const Vec3& radii, int part) {
  check_positive(radii.minCoeff(), "ellipsoid radius");
  return std::make_shared<Ellipsoid>(frame, radii, part);
}

ImplicitPtr lathe(const Frame& frame, const std::vector<Vector2d>& profile, int part) {
  require(profile.size() >= 3, "implicit primitive: a lathe profile needs at least 3 points");
  for (const auto& q : profile) require(q.x() >= 0 && q.allFinite(), "implicit primitive: lathe profile radii must be >= 0");
  return std::make_shared<Lathe>(frame, profile, part);
}

ImplicitPtr unite(const std::vector<ImplicitPtr>& shapes, double smoothing_m) {
  require(!shapes.empty(), "implicit union of nothing");
  if (shapes.size() == 1) return shapes[0];
  return std::make_shared<Union>(shapes, std::max(smoothing_m, 0.0));
}

ImplicitPtr subtract(const ImplicitPtr& a, const ImplicitPtr& b, double smoothing_m) {
  return std::make_shared<Subtract>(a, b, std::max(smoothing_m, 0.0));
}

ImplicitPtr intersect(const ImplicitPtr& a, const ImplicitPtr& b, double smoothing_m) {
  return std::make_shared<Intersect>(a, b, std::max(smoothing_m, 0.0));
}

ImplicitPtr transformed(const Frame& frame, const ImplicitPtr& shape) { return std::make_shared<Transformed>(frame, shape); }

ImplicitPtr scaled(const ImplicitPtr& shape, const Vec3& s) {
  check_positive(s.minCoeff(), "scale factor");
  return std::make_shared<Scaled>(shape, s);
}

ImplicitPtr paint(const ImplicitPtr& shape, const ImplicitPtr& region, int part) {
  return std::make_shared<Paint>(shape, region, part);
}

ImplicitPtr field(std::function<double(const Vec3&)> distance, const AABB& bounds, int part) {
  require(bool(distance) && bounds.valid(), "implicit field: needs a function and valid bounds");
  return std::make_shared<Field>(std::move(distance), bounds, part);
}

ImplicitPtr relabel(const ImplicitPtr& shape, int part) { return std::make_shared<Relabel>(shape, part); }

// ---------------------------------------------------------------- meshing

std::string MeshingReport::summary() const {
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "implicit meshed at pitch %.2f mm on a %dx%dx%d grid: %d vertices decimated to %d (%d faces) in %.0f ms",
                pitch_m * 1e3, nx, ny, nz, raw_vertices, vertices, faces, seconds * 1e3);
  return buf;
}

namespace {

geom::Grid3 sample(const Implicit& shape, const AABB& box, double pitch) {
  constexpr int kPad = 2;
  geom::Grid3 g;
  g.pitch = pitch;
  g.origin = box.min - Vec3::Constant(kPad * pitch);
  Vec3 ext = box.extent();
  g.nx = int(std::ceil(ext.x() / pitch)) + 2 * kPad + 1;
  g.ny = int(std::ceil(ext.y() / pitch)) + 2 * kPad + 1;
  g.nz = int(std::ceil(ext.z() / pitch)) + 2 * kPad + 1;
  g.values.assign(std::size_t(g.nx) * std::size_t(g.ny) * std::size_t(g.nz), 0.0);
  unsigned threads = unsigned(std::min(oakink::hardware_threads(), 8));
  auto work = [&](int k0, int k1) {
    for (int k = k0; k < k1; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          double d = shape.eval(g.point(i, j, k)).distance;
          // The border layer is outside by construction: a closed surface even if the
          // bounds were optimistic.
          if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) d = std::max(d, pitch);
          g.values[g.index(i, j, k)] = d;
        }
  };
  std::vector<std::thread> pool;
  int per = (g.nz + int(threads) - 1) / int(threads);
  for (unsigned t = 0; t < threads; ++t) {
    int k0 = int(t) * per, k1 = std::min(g.nz, k0 + per);
    if (k0 < k1) pool.emplace_back(work, k0, k1);
  }
  for (auto& th : pool) th.join();
  return g;
}

}  // namespace

geom::Mesh mesh_implicit(const Implicit& shape, const MeshingOptions& options, MeshingReport* report) {
  auto t0 = std::chrono::steady_clock::now();
  AABB box = shape.bounds();
  require(box.valid() && box.min.allFinite() && box.max.allFinite(), "mesh_implicit: the shape has no finite bounds");
  require(options.target_vertices > 0, "mesh_implicit: target_vertices must be positive");
  double max_pitch = options.max_pitch_m;
  if (options.min_feature_m > 0) max_pitch = std::min(max_pitch, options.min_feature_m / 2.0);
  max_pitch = std::max(max_pitch, options.min_pitch_m);
  // Calibration pass on a coarse grid (~40 cells along the longest side): for a fixed surface
  // the vertex count scales with 1 / pitch^2.
  double coarse = std::max(box.extent().maxCoeff() / 40.0, options.min_pitch_m);
  geom::Mesh probe = geom::marching_cubes(sample(shape, box, coarse), 0.0);
  const double raw_target = std::max(1.0, options.oversample) * options.target_vertices;
  double pitch = max_pitch;
  if (probe.num_vertices() > 0) pitch = coarse * std::sqrt(double(probe.num_vertices()) / raw_target);
  pitch = std::clamp(pitch, options.min_pitch_m, max_pitch);
  geom::Grid3 grid = sample(shape, box, pitch);
  geom::Mesh mesh = geom::marching_cubes(grid, 0.0);
  const int raw_vertices = mesh.num_vertices();
  mesh.labels.resize(std::size_t(mesh.num_vertices()));
  for (int v = 0; v < mesh.num_vertices(); ++v) mesh.labels[std::size_t(v)] = std::max(0, shape.eval(mesh.vertex(v)).part);
  if (mesh.num_vertices() > options.target_vertices * 23 / 20) {
    DecimateOptions d;
    d.target_vertices = options.target_vertices;
    mesh = decimate(mesh, d);
  }
  if (report) {
    report->pitch_m = pitch;
    report->nx = grid.nx;
    report->ny = grid.ny;
    report->nz = grid.nz;
    report->raw_vertices = raw_vertices;
    report->vertices = mesh.num_vertices();
    report->faces = mesh.num_faces();
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return mesh;
}

}  // namespace oakink::oak
