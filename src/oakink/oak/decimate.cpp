#include "oakink/oak/decimate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <queue>

#include "oakink/core/errors.hpp"

namespace oakink::oak {

using geom::Vec3;

std::string DecimateReport::summary() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "decimated %d -> %d vertices (%d -> %d faces), max error %.3f mm", vertices_before,
                vertices_after, faces_before, faces_after, max_error_m * 1e3);
  return buf;
}

namespace {

using Quadric = Eigen::Matrix4d;

struct Candidate {
  double cost;
  int a, b;
  unsigned sa, sb;  // vertex stamps when computed (stale entries are skipped)
  Vec3 x;
  bool operator>(const Candidate& o) const { return cost > o.cost; }
};

double quadric_error(const Quadric& q, const Vec3& x) {
  Eigen::Vector4d h(x.x(), x.y(), x.z(), 1.0);
  return std::max(0.0, h.dot(q * h));
}

class Decimator {
 public:
  Decimator(const geom::Mesh& m, const DecimateOptions& o) : opt_(o) {
    const int nv = m.num_vertices(), nf = m.num_faces();
    pos_.resize(std::size_t(nv));
    for (int i = 0; i < nv; ++i) pos_[std::size_t(i)] = m.vertex(i);
    labels_ = m.labels;
    faces_.resize(std::size_t(nf));
    face_alive_.assign(std::size_t(nf), 1);
    vf_.assign(std::size_t(nv), {});
    q_.assign(std::size_t(nv), Quadric::Zero());
    stamp_.assign(std::size_t(nv), 0);
    alive_.assign(std::size_t(nv), 0);
    for (int f = 0; f < nf; ++f) {
      auto& t = faces_[std::size_t(f)];
      for (int k = 0; k < 3; ++k) {
        t[std::size_t(k)] = m.F(f, k);
        vf_[std::size_t(t[std::size_t(k)])].push_back(f);
        alive_[std::size_t(t[std::size_t(k)])] = 1;
      }
      Vec3 n = (pos_[std::size_t(t[1])] - pos_[std::size_t(t[0])]).cross(pos_[std::size_t(t[2])] - pos_[std::size_t(t[0])]);
      double area2 = n.norm();
      if (area2 <= 0) continue;
      n /= area2;
      Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(pos_[std::size_t(t[0])]));
      Quadric k = (0.5 * area2) * plane * plane.transpose();
      for (int c = 0; c < 3; ++c) q_[std::size_t(t[std::size_t(c)])] += k;
    }
    for (int i = 0; i < nv; ++i) live_vertices_ += alive_[std::size_t(i)];
    double area = 0;
    for (int f = 0; f < nf; ++f) {
      const auto& t = faces_[std::size_t(f)];
      area += 0.5 * (pos_[std::size_t(t[1])] - pos_[std::size_t(t[0])]).cross(pos_[std::size_t(t[2])] - pos_[std::size_t(t[0])]).norm();
    }
    length_weight_ = nf > 0 ? 1e-3 * area / nf : 0.0;
    cos_limit_ = std::cos(opt_.max_normal_change_deg * M_PI / 180.0);
  }

  void run(DecimateReport* report) {
    for (std::size_t f = 0; f < faces_.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        int a = faces_[f][std::size_t(k)], b = faces_[f][std::size_t((k + 1) % 3)];
        if (a < b) push(a, b);
      }
    while (live_vertices_ > opt_.target_vertices && !heap_.empty()) {
      Candidate c = heap_.top();
      heap_.pop();
      if (!alive_[std::size_t(c.a)] || !alive_[std::size_t(c.b)]) continue;
      if (stamp_[std::size_t(c.a)] != c.sa || stamp_[std::size_t(c.b)] != c.sb) continue;
      if (!collapse(c.a, c.b, c.x)) continue;
      max_error_ = std::max(max_error_, c.cost);
    }
    if (report) report->max_error_m = std::sqrt(max_error_);
  }

  geom::Mesh result() const {
    geom::Mesh out;
    std::vector<int> remap(pos_.size(), -1);
    int nv = 0;
    for (std::size_t i = 0; i < pos_.size(); ++i)
      if (alive_[i]) remap[i] = nv++;
    out.V.resize(nv, 3);
    if (!labels_.empty()) out.labels.resize(std::size_t(nv));
    for (std::size_t i = 0; i < pos_.size(); ++i)
      if (alive_[i]) {
        out.V.row(remap[i]) = pos_[i].transpose();
        if (!labels_.empty()) out.labels[std::size_t(remap[i])] = labels_[i];
      }
    int nf = 0;
    for (auto a : face_alive_) nf += a;
    out.F.resize(nf, 3);
    int r = 0;
    for (std::size_t f = 0; f < faces_.size(); ++f)
      if (face_alive_[f]) {
        for (int k = 0; k < 3; ++k) out.F(r, k) = remap[std::size_t(faces_[f][std::size_t(k)])];
        ++r;
      }
    return out;
  }

 private:
  void push(int a, int b) {
    if (opt_.keep_label_boundaries && !labels_.empty() && labels_[std::size_t(a)] != labels_[std::size_t(b)]) return;
    Quadric q = q_[std::size_t(a)] + q_[std::size_t(b)];
    const Vec3& pa = pos_[std::size_t(a)];
    const Vec3& pb = pos_[std::size_t(b)];
    Vec3 mid = 0.5 * (pa + pb);
    Vec3 best = mid;
    double cost = quadric_error(q, mid);
    Eigen::Matrix3d A = q.topLeftCorner<3, 3>();
    Vec3 rhs = -q.topRightCorner<3, 1>();
    // Optimal point only when well conditioned and near the edge (flat areas are singular).
    Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() == Eigen::Success && std::abs(A.determinant()) > 1e-12 * std::pow(A.norm(), 3)) {
      Vec3 x = ldlt.solve(rhs);
      if (x.allFinite() && (x - mid).norm() < (pb - pa).norm()) {
        double c = quadric_error(q, x);
        if (c < cost) cost = c, best = x;
      }
    }
    for (const Vec3& x : {pa, pb}) {
      double c = quadric_error(q, x);
      if (c < cost) cost = c, best = x;
    }
    // On flat patches every collapse costs ~0; a small length term makes short edges go
    // first there, which keeps triangles well shaped instead of growing huge fans.
    cost += length_weight_ * (pb - pa).squaredNorm();
    heap_.push({cost, a, b, stamp_[std::size_t(a)], stamp_[std::size_t(b)], best});
  }

  void neighbours(int v, std::vector<int>& out) const {
    out.clear();
    for (int f : vf_[std::size_t(v)])
      for (int u : faces_[std::size_t(f)])
        if (u != v) out.push_back(u);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  Vec3 normal(const std::array<int, 3>& t, int moved, const Vec3& x) const {
    auto p = [&](int v) -> const Vec3& { return v == moved ? x : pos_[std::size_t(v)]; };
    return (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
  }

  bool collapse(int a, int b, const Vec3& x) {
    // Faces shared by the edge; a closed manifold edge has exactly two.
    std::vector<int> shared;
    for (int f : vf_[std::size_t(a)]) {
      const auto& t = faces_[std::size_t(f)];
      if (t[0] == b || t[1] == b || t[2] == b) shared.push_back(f);
    }
    if (shared.size() != 2) return false;
    std::vector<int> opposite;
    for (int f : shared)
      for (int u : faces_[std::size_t(f)])
        if (u != a && u != b) opposite.push_back(u);
    std::sort(opposite.begin(), opposite.end());
    if (opposite.size() != 2 || opposite[0] == opposite[1]) return false;
    // Link condition: the one-rings of a and b meet only in the two opposite vertices.
    neighbours(a, na_);
    neighbours(b, nb_);
    common_.clear();
    std::set_intersection(na_.begin(), na_.end(), nb_.begin(), nb_.end(), std::back_inserter(common_));
    if (common_ != opposite) return false;
    // Never collapse a tetrahedron (or anything that small) to a flat pair of faces, and
    // keep valences bounded (the merged vertex has |N(a) u N(b)| - 2 neighbours).
    if (na_.size() + nb_.size() < 8) return false;
    if (na_.size() + nb_.size() - 4 > std::size_t(opt_.max_valence)) return false;
    // No face may flip or degenerate.
    for (int v : {a, b})
      for (int f : vf_[std::size_t(v)]) {
        if (f == shared[0] || f == shared[1]) continue;
        const auto& t = faces_[std::size_t(f)];
        Vec3 before = (pos_[std::size_t(t[1])] - pos_[std::size_t(t[0])]).cross(pos_[std::size_t(t[2])] - pos_[std::size_t(t[0])]);
        Vec3 after = normal(t, v, x);
        double lb = before.norm(), la = after.norm();
        if (la <= 1e-14 || lb <= 1e-14) return false;
        if (before.dot(after) < cos_limit_ * lb * la) return false;
      }
    // Apply: drop the two shared faces, move b's faces to a.
    for (int f : shared) {
      face_alive_[std::size_t(f)] = 0;
      for (int u : faces_[std::size_t(f)]) {
        auto& l = vf_[std::size_t(u)];
        l.erase(std::remove(l.begin(), l.end(), f), l.end());
      }
    }
    for (int f : vf_[std::size_t(b)]) {
      auto& t = faces_[std::size_t(f)];
      for (auto& u : t)
        if (u == b) u = a;
      vf_[std::size_t(a)].push_back(f);
    }
    vf_[std::size_t(b)].clear();
    alive_[std::size_t(b)] = 0;
    --live_vertices_;
    pos_[std::size_t(a)] = x;
    q_[std::size_t(a)] += q_[std::size_t(b)];
    ++stamp_[std::size_t(a)];
    // Only edges at a changed cost; entries for a's old stamp and for b are now stale.
    neighbours(a, na_);
    for (int u : na_) push(std::min(a, u), std::max(a, u));
    return true;
  }

  DecimateOptions opt_;
  std::vector<Vec3> pos_;
  std::vector<int> labels_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<char> face_alive_, alive_;
  std::vector<std::vector<int>> vf_;
  std::vector<Quadric> q_;
  std::vector<unsigned> stamp_;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> heap_;
  std::vector<int> na_, nb_, common_;
  int live_vertices_ = 0;
  double cos_limit_ = 0.5;
  double length_weight_ = 0;
  double max_error_ = 0;
};

}  // namespace

geom::Mesh decimate(const geom::Mesh& mesh, const DecimateOptions& options, DecimateReport* report) {
  require(options.target_vertices >= 4, "decimate: target_vertices must be at least 4");
  geom::validate(mesh, "decimate input");
  Decimator d(mesh, options);
  d.run(report);
  geom::Mesh out = d.result();
  if (report) {
    report->vertices_before = mesh.num_vertices();
    report->faces_before = mesh.num_faces();
    report->vertices_after = out.num_vertices();
    report->faces_after = out.num_faces();
  }
  return out;
}

}  // namespace oakink::oak
