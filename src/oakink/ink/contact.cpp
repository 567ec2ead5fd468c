#include "oakink/ink/contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "oakink/core/errors.hpp"
#include "oakink/geom/sampling.hpp"

namespace oakink::ink {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

ContactMap empty_map(int n) {
  ContactMap m;
  m.region.assign(size_t(n), -1);
  m.contactness.assign(size_t(n), 0.0);
  m.anchor.assign(size_t(n), -1);
  m.anchor_distance_m.assign(size_t(n), kInf);
  return m;
}

void check_points(const geom::MatX3d& p, const char* what) {
  require(p.allFinite(), std::string("contact: non-finite ") + what);
}

}  // namespace

int ContactMap::num_in_contact() const {
  return int(std::count_if(region.begin(), region.end(), [](int r) { return r >= 0; }));
}

std::array<int, hand::kNumRegions> ContactMap::region_counts() const {
  std::array<int, hand::kNumRegions> counts{};
  for (int r : region)
    if (r >= 0) ++counts[size_t(r)];
  return counts;
}

std::vector<int> ContactMap::regions_in_contact() const {
  std::vector<int> out;
  const auto counts = region_counts();
  for (int r = 0; r < hand::kNumRegions; ++r)
    if (counts[size_t(r)] > 0) out.push_back(r);
  return out;
}

ContactMap paper_contact(const geom::MatX3d& points, const geom::MatX3d& anchors, const ContactOptions& o) {
  require(anchors.rows() == hand::kNumAnchors,
          "paper_contact: expected 32 anchors, got " + std::to_string(anchors.rows()));
  require(o.anchor_radius_m > 0, "paper_contact: anchor_radius_m must be positive");
  check_points(points, "object points");
  check_points(anchors, "anchors");
  ContactMap m = empty_map(int(points.rows()));
  if (points.rows() == 0) return m;
  const geom::KdTree tree(points);
  const double r = o.anchor_radius_m;
  std::vector<int> idx;
  std::vector<double> dist;
  for (int a = 0; a < hand::kNumAnchors; ++a) {
    const geom::Vec3 pa = anchors.row(a).transpose();
    tree.radius(pa, r, idx);
    if (idx.empty()) continue;
    dist.resize(idx.size());
    double d_min = kInf;
    for (size_t k = 0; k < idx.size(); ++k) {
      dist[k] = (points.row(idx[k]).transpose() - pa).norm();
      d_min = std::min(d_min, dist[k]);
    }
    const int region = hand::anchor_region(a);
    for (size_t k = 0; k < idx.size(); ++k) {
      const double d = dist[k];
      if (d >= r) continue;
      double c = 0;
      if (o.relative_to_closest)
        c = d <= d_min ? 1.0 : (r - d) / (r - d_min);
      else
        c = 1.0 - d / r;
      c = std::clamp(c, 0.0, 1.0);
      const size_t p = size_t(idx[k]);
      const bool better = m.region[p] < 0 || c > m.contactness[p] ||
                          (c == m.contactness[p] && d < m.anchor_distance_m[p]);
      if (!better) continue;
      m.region[p] = region;
      m.contactness[p] = c;
      m.anchor[p] = a;
      m.anchor_distance_m[p] = d;
    }
  }
  return m;
}

ContactMap tink_contact(const geom::MatX3d& points, const geom::MatX3d& hand_verts, const geom::MatX3d& hand_normals,
                        const std::vector<int>& hand_regions, const geom::MatX3d& anchors, const ContactOptions& o) {
  require(hand_normals.rows() == hand_verts.rows() && hand_regions.size() == size_t(hand_verts.rows()),
          "tink_contact: hand vertices, normals and regions differ in count");
  require(anchors.rows() == hand::kNumAnchors,
          "tink_contact: expected 32 anchors, got " + std::to_string(anchors.rows()));
  require(o.tink_radius_m > 0 && o.tink_neighbours > 0 && o.tink_elasticity_range_m > 0,
          "tink_contact: radius, neighbours and elasticity range must be positive");
  for (int reg : hand_regions)
    require(reg >= 0 && reg < hand::kNumRegions, "tink_contact: hand region id out of 0..16: " + std::to_string(reg));
  check_points(points, "object points");
  check_points(hand_verts, "hand vertices");
  check_points(anchors, "anchors");
  ContactMap m = empty_map(int(points.rows()));
  if (points.rows() == 0 || hand_verts.rows() == 0) return m;
  const geom::KdTree tree(hand_verts);
  const double r = o.tink_radius_m;
  const double cos_cone = std::cos(o.tink_cone_deg * std::numbers::pi / 180.0);
  const auto& anchors_of = hand::region_anchors();
  std::vector<int> idx;
  std::vector<std::pair<double, int>> kept;
  for (int p = 0; p < points.rows(); ++p) {
    const geom::Vec3 x = points.row(p).transpose();
    tree.radius(x, r, idx);
    kept.clear();
    for (int h : idx) {
      const geom::Vec3 v = x - hand_verts.row(h).transpose();
      const double d = v.norm();
      if (d >= r) continue;
      // The point must lie in the cone around the hand vertex's outward normal.
      if (d > 0 && v.dot(hand_normals.row(h).transpose()) < cos_cone * d) continue;
      kept.emplace_back(d, h);
    }
    if (kept.empty()) continue;
    std::sort(kept.begin(), kept.end());
    if (int(kept.size()) > o.tink_neighbours) kept.resize(size_t(o.tink_neighbours));
    std::array<double, hand::kNumRegions> weight{};
    for (const auto& [d, h] : kept) weight[size_t(hand_regions[size_t(h)])] += r - d;
    const int region = int(std::max_element(weight.begin(), weight.end()) - weight.begin());
    int best_anchor = -1;
    double d_anchor = kInf;
    for (int a : anchors_of[size_t(region)]) {
      const double d = (x - anchors.row(a).transpose()).norm();
      if (d < d_anchor) d_anchor = d, best_anchor = a;
    }
    const double dc = std::min(d_anchor, o.tink_elasticity_range_m);
    const double e = 0.5 * std::cos(std::numbers::pi * dc / o.tink_elasticity_range_m) + 0.5;
    m.region[size_t(p)] = region;
    m.contactness[size_t(p)] = std::clamp(std::max(e, o.tink_elasticity_floor), 0.0, 1.0);
    m.anchor[size_t(p)] = best_anchor;
    m.anchor_distance_m[size_t(p)] = d_anchor;
  }
  return m;
}

ContactMap compute_contact(const hand::HandModel& model, const hand::RowMatXd& hand_verts, const geom::MatX3d& points,
                           const ContactOptions& options) {
  require(hand_verts.rows() == model.num_vertices() && hand_verts.cols() == 3,
          "compute_contact: hand vertices do not match the model (#V x 3)");
  require(int(model.anchor_vertices.size()) == hand::kNumAnchors,
          "compute_contact: the hand model has no 32 anchors (load the region assets)");
  const geom::MatX3d anchors = hand::anchor_positions(model, hand_verts);
  if (options.method == ContactMethod::Paper) return paper_contact(points, anchors, options);
  require(int(model.vertex_regions.size()) == model.num_vertices(),
          "compute_contact: Tink's contact needs the model's vertex regions (load the region assets)");
  geom::Mesh mesh;
  mesh.V = hand_verts;
  mesh.F = model.faces;
  const geom::MatX3d normals = geom::vertex_normals(mesh);
  if (options.tink_hand_vertices.empty())
    return tink_contact(points, mesh.V, normals, model.vertex_regions, anchors, options);
  const auto& sel = options.tink_hand_vertices;
  geom::MatX3d V(sel.size(), 3), N(sel.size(), 3);
  std::vector<int> regions(sel.size());
  for (size_t k = 0; k < sel.size(); ++k) {
    require(sel[k] >= 0 && sel[k] < model.num_vertices(),
            "compute_contact: tink_hand_vertices holds vertex " + std::to_string(sel[k]) + ", outside 0.." +
                std::to_string(model.num_vertices() - 1));
    V.row(Eigen::Index(k)) = mesh.V.row(sel[k]);
    N.row(Eigen::Index(k)) = normals.row(sel[k]);
    regions[k] = model.vertex_regions[size_t(sel[k])];
  }
  return tink_contact(points, V, N, regions, anchors, options);
}

ContactMap interaction_contact(const HandLayers& layers, const Interaction& interaction, const geom::Mesh& object,
                               const ContactOptions& options) {
  const hand::HandLayer& layer = layers.get(interaction.hand.side);
  const hand::HandOutput out = pose_hand(layer, interaction.hand);
  return compute_contact(layer.model(), out.verts, object.V, options);
}

}  // namespace oakink::ink
