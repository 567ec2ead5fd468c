// Contact regions and contactness (paper and Tink definitions) on constructed cases with
// values worked out by hand, the open hand against a plane, and contact heat maps.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/render/render.hpp"
#include "testing/testing.hpp"

using namespace oakink::ink;
using oakink::geom::MatX3d;
using oakink::geom::Mesh;

namespace {

// 32 anchors parked far from everything; tests move the ones they need.
MatX3d far_anchors() {
  MatX3d a(32, 3);
  for (int i = 0; i < 32; ++i) a.row(i) << 10.0 + i, 10.0, 10.0;
  return a;
}

// Points of the plane z = 0 on a grid of `step` (m) over [-half, half]^2; index of (i, j).
MatX3d grid_plane(int n_half, double step) {
  const int n = 2 * n_half + 1;
  MatX3d p(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) p.row(i * n + j) << (i - n_half) * step, (j - n_half) * step, 0.0;
  return p;
}
int grid_index(int n_half, int i, int j) { return (i + n_half) * (2 * n_half + 1) + (j + n_half); }

// A square grid mesh in the plane y = y0 (normal -y), x in [x0, x1], z in [z0, z1].
Mesh plane_mesh_y(double y0, double x0, double x1, double z0, double z1, double step) {
  const int nx = int(std::ceil((x1 - x0) / step)) + 1, nz = int(std::ceil((z1 - z0) / step)) + 1;
  Mesh m;
  m.V.resize(nx * nz, 3);
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) m.V.row(i * nz + k) << x0 + i * step, y0, z0 + k * step;
  m.F.resize(2 * (nx - 1) * (nz - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < nx; ++i)
    for (int k = 0; k + 1 < nz; ++k) {
      const int a = i * nz + k, b = (i + 1) * nz + k, c = (i + 1) * nz + k + 1, d = i * nz + k + 1;
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << a, c, d;
    }
  return m;
}

const oakink::hand::HandLayer& right_layer() {
  static const oakink::hand::HandLayer layer(oakink::hand::open_hand(Side::Right));
  return layer;
}

}  // namespace

TEST(PaperContact, TwoAnchorsOverAPlaneByHand) {
  // Anchor 2 (thumb tip, region 2) 5 mm above the origin; anchor 9 (index tip, region 5)
  // 10 mm above (30 mm, 0). Grid step 10 mm.
  MatX3d anchors = far_anchors();
  anchors.row(2) << 0.0, 0.0, 0.005;
  anchors.row(9) << 0.03, 0.0, 0.010;
  const int H = 5;
  const MatX3d pts = grid_plane(H, 0.01);
  const ContactMap m = paper_contact(pts, anchors);
  ASSERT_EQ(m.size(), pts.rows());
  // Closest points get contactness 1.
  EXPECT_EQ(m.region[grid_index(H, 0, 0)], 2);
  EXPECT_DOUBLE_EQ(m.contactness[grid_index(H, 0, 0)], 1.0);
  EXPECT_EQ(m.anchor[grid_index(H, 0, 0)], 2);
  EXPECT_DOUBLE_EQ(m.anchor_distance_m[grid_index(H, 0, 0)], 0.005);
  EXPECT_EQ(m.region[grid_index(H, 3, 0)], 5);
  EXPECT_DOUBLE_EQ(m.contactness[grid_index(H, 3, 0)], 1.0);
  // (10 mm, 0): d = sqrt(125) mm to anchor 2 -> (25 - 11.1803) / (25 - 5) = 0.690983;
  // anchor 9 gives only (25 - 22.3607) / 15 = 0.175955.
  EXPECT_EQ(m.region[grid_index(H, 1, 0)], 2);
  EXPECT_NEAR(m.contactness[grid_index(H, 1, 0)], 0.690983, 1e-6);
  // (20 mm, 0): anchor 9 at sqrt(200) mm -> (25 - 14.1421) / 15 = 0.723858 beats anchor 2's
  // (25 - 20.6155) / 20 = 0.219224.
  EXPECT_EQ(m.region[grid_index(H, 2, 0)], 5);
  EXPECT_NEAR(m.contactness[grid_index(H, 2, 0)], 0.723858, 1e-6);
  // (-20 mm, -10 mm): sqrt(400 + 100 + 25) = 22.9129 mm from anchor 2 -> 0.104356.
  EXPECT_EQ(m.region[grid_index(H, -2, -1)], 2);
  EXPECT_NEAR(m.contactness[grid_index(H, -2, -1)], 0.104356, 1e-6);
  // (-20 mm, -20 mm): 28.7 mm away -> no contact.
  EXPECT_EQ(m.region[grid_index(H, -2, -2)], -1);
  EXPECT_EQ(m.contactness[grid_index(H, -2, -2)], 0.0);
  EXPECT_TRUE(std::isinf(m.anchor_distance_m[grid_index(H, -2, -2)]));
  // Anchor 2 reaches the 21 points with i^2 + j^2 <= 5 (cm^2); anchor 9 adds those of
  // (i - 3)^2 + j^2 <= 5 (radius sqrt(625 - 100) = 22.9 mm), 21 more, 6 shared with i = 1, 2.
  std::set<int> expect;
  for (int i = -H; i <= H; ++i)
    for (int j = -H; j <= H; ++j)
      if (i * i + j * j <= 5 || (i - 3) * (i - 3) + j * j <= 5) expect.insert(grid_index(H, i, j));
  EXPECT_EQ(m.num_in_contact(), int(expect.size()));
  for (int p : expect) EXPECT_GE(m.region[p], 0) << p;
  EXPECT_EQ(m.regions_in_contact(), (std::vector<int>{2, 5}));
  for (double c : m.contactness) EXPECT_TRUE(c >= 0 && c <= 1);

  // Absolute fall-off: 1 - d / 25 mm; at (10 mm, 0): 1 - 11.1803 / 25 = 0.552786.
  ContactOptions abs_opt;
  abs_opt.relative_to_closest = false;
  const ContactMap a = paper_contact(pts, anchors, abs_opt);
  EXPECT_NEAR(a.contactness[grid_index(H, 1, 0)], 0.552786, 1e-6);
  EXPECT_NEAR(a.contactness[grid_index(H, 0, 0)], 0.8, 1e-12);
}

TEST(PaperContact, FarAnchorsGiveNoContactAndBadInputThrows) {
  const MatX3d pts = grid_plane(3, 0.01);
  const ContactMap m = paper_contact(pts, far_anchors());
  EXPECT_EQ(m.num_in_contact(), 0);
  EXPECT_TRUE(m.regions_in_contact().empty());
  EXPECT_THROW(paper_contact(pts, MatX3d::Zero(5, 3)), oakink::InvalidInputError);
  MatX3d bad = pts;
  bad(0, 0) = std::nan("");
  EXPECT_THROW(paper_contact(bad, far_anchors()), oakink::InvalidInputError);
  EXPECT_EQ(paper_contact(MatX3d(0, 3), far_anchors()).size(), 0);
}

TEST(TinkContact, ConeRadiusWeightedModeAndElasticityByHand) {
  // Hand vertices on z = 0: h0, h1 (region 2) and h3, h4 (region 8) face +z, h2 (region 5) faces -z.
  MatX3d hv(5, 3), hn(5, 3);
  hv << 0, 0, 0, 0.01, 0, 0, 0.003, 0, 0, 0.006, 0, 0, 0.007, 0, 0;
  hn << 0, 0, 1, 0, 0, 1, 0, 0, -1, 0, 0, 1, 0, 0, 1;
  const std::vector<int> hr = {2, 2, 5, 8, 8};
  MatX3d anchors = far_anchors();
  anchors.row(2) << 0, 0, 0.002;       // region 2
  anchors.row(9) << 0.003, 0, -0.05;   // region 5
  anchors.row(15) << 0.006, 0, 0.03;   // region 8
  MatX3d pts(4, 3);
  pts << 0, 0, 0.01,        // above h0 only (h1 at 45 deg, h3 at 31 deg, h4 at 35 deg: outside the cone)
      0.05, 0, 0.005,       // 40 mm from the nearest hand vertex
      0, 0, -0.01,          // below: only h2 (16.7 deg off its normal)
      0.005, 0, 0.012;      // h0, h1 at 13.0 mm (weight 2 x 7), h3, h4 at 12.04, 12.17 mm (weight 15.79)
  const ContactMap m = tink_contact(pts, hv, hn, hr, anchors);
  // p0: region 2, anchor 2 at 8 mm: 0.5 cos(pi 8 / 45) + 0.5 = 0.924024.
  EXPECT_EQ(m.region[0], 2);
  EXPECT_EQ(m.anchor[0], 2);
  EXPECT_NEAR(m.anchor_distance_m[0], 0.008, 1e-12);
  EXPECT_NEAR(m.contactness[0], 0.924024, 1e-6);
  EXPECT_EQ(m.region[1], -1);
  EXPECT_EQ(m.contactness[1], 0.0);
  // p2: region 5, anchor 9 at 40.1 mm: elasticity 0.029, floored at 0.1.
  EXPECT_EQ(m.region[2], 5);
  EXPECT_DOUBLE_EQ(m.contactness[2], 0.1);
  // p3: region 8 wins the weighted vote; anchor 15 at sqrt(1 + 324) mm: 0.653587.
  EXPECT_EQ(m.region[3], 8);
  EXPECT_EQ(m.anchor[3], 15);
  EXPECT_NEAR(m.contactness[3], 0.653587, 1e-6);

  // A wider cone lets h3 and h4 vote for p0 too: weights 2: 10, 8: (20 - 11.66) + (20 - 12.21).
  ContactOptions wide;
  wide.tink_cone_deg = 40;
  EXPECT_EQ(tink_contact(pts, hv, hn, hr, anchors, wide).region[0], 8);
  // Only the nearest neighbour votes: p3's nearest is h3 (region 8).
  ContactOptions one;
  one.tink_neighbours = 1;
  EXPECT_EQ(tink_contact(pts, hv, hn, hr, anchors, one).region[3], 8);
  // A 5 mm radius leaves nothing.
  ContactOptions tight;
  tight.tink_radius_m = 0.005;
  EXPECT_EQ(tink_contact(pts, hv, hn, hr, anchors, tight).num_in_contact(), 0);
  // Inconsistent sizes and bad region ids are errors.
  EXPECT_THROW(tink_contact(pts, hv, hn, {2, 2}, anchors), oakink::InvalidInputError);
  EXPECT_THROW(tink_contact(pts, hv, hn, {2, 2, 5, 8, 17}, anchors), oakink::InvalidInputError);
}

TEST(HandContact, FarHandTouchesNothing) {
  const auto& layer = right_layer();
  const Mesh plane = plane_mesh_y(-0.5, 1.0, 1.2, 1.0, 1.2, 0.02);  // a metre away
  HandParams p;
  const oakink::hand::HandOutput out = pose_hand(layer, p);
  for (ContactMethod method : {ContactMethod::Paper, ContactMethod::Tink}) {
    ContactOptions o;
    o.method = method;
    EXPECT_EQ(compute_contact(layer.model(), out.verts, plane.V, o).num_in_contact(), 0);
  }
}

TEST(HandContact, FlatHandOnAPlaneTouchesTheAnchorsWithin25mm) {
  // The flat open hand's palm faces -y (its thumb hangs lowest). Planes y = y0 just under
  // the lowest anchor and just over the highest one (cutting through the hand: the paper's
  // definition only looks at anchors).
  const auto& layer = right_layer();
  HandParams p;
  const oakink::hand::HandOutput out = pose_hand(layer, p);
  const MatX3d anchors = oakink::hand::anchor_positions(layer.model(), out.verts);
  const Eigen::Vector3d lo = out.verts.colwise().minCoeff(), hi = out.verts.colwise().maxCoeff();
  ContactMap m;
  Mesh plane;
  for (const double side : {-1.0, 1.0}) {
    SCOPED_TRACE(side < 0 ? "plane under the hand" : "plane over the anchors");
    // Expected regions: those with an anchor nearer the plane than 25 mm (the grid is dense
    // enough that a vertex lies within 1.5 mm of the foot of each anchor). The gap (2 mm or
    // more) is chosen so that no anchor is within 1.5 mm of the threshold.
    const double extreme = side < 0 ? anchors.col(1).minCoeff() : anchors.col(1).maxCoeff();
    double y0 = 0;
    bool clear = false;
    for (double gap = 0.002; gap < 0.012 && !clear; gap += 0.0005) {
      y0 = extreme + side * gap;
      clear = true;
      for (int a = 0; a < 32; ++a) {
        const double d = std::abs(anchors(a, 1) - y0);
        if (d >= 0.0235 && d <= 0.025) clear = false;
      }
    }
    ASSERT_TRUE(clear);
    std::set<int> expect;
    for (int a = 0; a < 32; ++a)
      if (std::abs(anchors(a, 1) - y0) < 0.0235) expect.insert(oakink::hand::anchor_region(a));
    ASSERT_GE(expect.size(), 3u);
    plane = plane_mesh_y(y0, lo.x() - 0.03, hi.x() + 0.03, lo.z() - 0.03, hi.z() + 0.03, 0.002);
    m = compute_contact(layer.model(), out.verts, plane.V);
    const std::vector<int> got = m.regions_in_contact();
    EXPECT_EQ(std::set<int>(got.begin(), got.end()), expect);
    EXPECT_DOUBLE_EQ(*std::max_element(m.contactness.begin(), m.contactness.end()), 1.0);
  }
  // The last plane is over the anchors: all five fingers and the palm reach it.
  EXPECT_GE(m.regions_in_contact().size(), 10u);
  plane = plane_mesh_y(anchors.col(1).minCoeff() - 0.002, lo.x() - 0.03, hi.x() + 0.03, lo.z() - 0.03,
                       hi.z() + 0.03, 0.002);
  m = compute_contact(layer.model(), out.verts, plane.V);

  // Tink's variant sees the palm side too (normals point at the plane), values in [0.1, 1].
  ContactOptions tink;
  tink.method = ContactMethod::Tink;
  const ContactMap t = compute_contact(layer.model(), out.verts, plane.V, tink);
  EXPECT_GT(t.num_in_contact(), 0);
  for (int q = 0; q < t.size(); ++q)
    if (t.region[q] >= 0) {
      EXPECT_GE(t.contactness[q], 0.1);
      EXPECT_LE(t.contactness[q], 1.0);
    }
  // Restricted to the palm's vertices (Tink's palmar subset mechanism): only palm regions.
  ContactOptions palm_only = tink;
  for (int v = 0; v < layer.model().num_vertices(); ++v)
    if (layer.model().vertex_regions[size_t(v)] >= 15) palm_only.tink_hand_vertices.push_back(v);
  const ContactMap tp = compute_contact(layer.model(), out.verts, plane.V, palm_only);
  for (int r : tp.regions_in_contact()) EXPECT_GE(r, 15);
  EXPECT_LE(tp.num_in_contact(), t.num_in_contact());
  palm_only.tink_hand_vertices.push_back(100000);
  EXPECT_THROW(compute_contact(layer.model(), out.verts, plane.V, palm_only), oakink::InvalidInputError);
  const std::vector<int> tr = t.regions_in_contact();
  EXPECT_TRUE(std::find(tr.begin(), tr.end(), 15) != tr.end() || std::find(tr.begin(), tr.end(), 16) != tr.end());

  // The same through an interaction; a left hand without a left model is an error.
  Interaction i;
  i.id = "flat";
  i.object_id = "plane";
  HandLayers layers{&layer, nullptr};
  EXPECT_EQ(interaction_contact(layers, i, plane).region, m.region);
  i.hand.side = Side::Left;
  EXPECT_THROW(interaction_contact(layers, i, plane), oakink::InvalidInputError);
}

TEST(Heatmap, FrequencyAndMeanContactnessByHand) {
  auto map = [](std::vector<int> r, std::vector<double> c) {
    ContactMap m;
    m.region = std::move(r);
    m.contactness = std::move(c);
    m.anchor.assign(m.region.size(), -1);
    m.anchor_distance_m.assign(m.region.size(), 0.0);
    return m;
  };
  const std::vector<ContactMap> maps = {map({1, 2, -1, -1}, {1.0, 0.5, 0, 0}), map({1, -1, -1, 16}, {0.4, 0, 0, 0.3}),
                                        map({0, 3, -1, -1}, {0.1, 0.9, 0, 0})};
  const std::vector<double> f = contact_frequency(maps);
  ASSERT_EQ(f.size(), 4u);
  EXPECT_DOUBLE_EQ(f[0], 1.0);
  EXPECT_DOUBLE_EQ(f[1], 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(f[2], 0.0);
  EXPECT_DOUBLE_EQ(f[3], 1.0 / 3.0);
  // Counting only points touched with contactness >= 0.45.
  const std::vector<double> t = contact_frequency(maps, 0.45);
  EXPECT_DOUBLE_EQ(t[0], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(t[1], 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(t[3], 0.0);
  const std::vector<double> c = mean_contactness(maps);
  EXPECT_DOUBLE_EQ(c[0], 0.5);
  EXPECT_DOUBLE_EQ(c[1], 1.4 / 3.0);
  EXPECT_DOUBLE_EQ(c[3], 0.1);
  EXPECT_THROW(contact_frequency({}), oakink::InvalidInputError);
  EXPECT_THROW(contact_frequency({maps[0], map({1}, {1.0})}), oakink::InvalidInputError);
}

TEST(Heatmap, ObjectFrequencyOverInteractions) {
  const auto& layer = right_layer();
  HandParams p;
  const oakink::hand::HandOutput out = pose_hand(layer, p);
  const double y0 = oakink::hand::anchor_positions(layer.model(), out.verts).col(1).minCoeff() - 0.002;
  const Mesh plane = plane_mesh_y(y0, -0.15, 0.25, -0.1, 0.15, 0.005);
  Interaction on, off;
  on.id = "on";
  off.id = "off";
  on.object_id = off.object_id = "plane";
  off.hand.tsl = Eigen::Vector3d(0, 1.0, 0);  // lifted a metre
  HandLayers layers{&layer, nullptr};
  const std::vector<double> f = object_contact_frequency(layers, {on, off, on, on}, plane);
  const ContactMap m = interaction_contact(layers, on, plane);
  for (int q = 0; q < plane.num_vertices(); ++q) EXPECT_DOUBLE_EQ(f[size_t(q)], m.region[size_t(q)] >= 0 ? 0.75 : 0.0);
  Interaction elsewhere = on;
  elsewhere.object_id = "mug";
  EXPECT_THROW(object_contact_frequency(layers, {on, elsewhere}, plane), oakink::InvalidInputError);
}

TEST(Heatmap, RenderedColoursFollowTheContactColormap) {
  // A square facing the camera (-y), left half never touched (0), right half always (1):
  // two separate quads so each has a constant value.
  Mesh quad;
  quad.V.resize(8, 3);
  quad.V << -0.1, 0, -0.05, -0.005, 0, -0.05, -0.005, 0, 0.05, -0.1, 0, 0.05,  //
      0.005, 0, -0.05, 0.1, 0, -0.05, 0.1, 0, 0.05, 0.005, 0, 0.05;
  quad.F.resize(4, 3);
  quad.F << 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7;
  const std::vector<double> values = {0, 0, 0, 0, 1, 1, 1, 1};
  HeatmapRenderOptions o;
  o.views = 1;
  o.elevation_deg = 0;
  o.shading = false;
  o.size_px = 128;
  const oakink::render::Image img = render_heatmap(quad, values, o);
  ASSERT_EQ(img.width, 128);
  ASSERT_EQ(img.height, 128);
  // Azimuth 0 looks from -y with z up: +x is to the right of the image.
  const oakink::render::Color cold = oakink::render::colormap(oakink::render::Colormap::Contact, 0.0);
  const oakink::render::Color hot = oakink::render::colormap(oakink::render::Colormap::Contact, 1.0);
  const oakink::render::Color left = img.get(64 - 30, 64), right = img.get(64 + 30, 64);
  EXPECT_LT((left - cold).cwiseAbs().maxCoeff(), 2.0f / 255) << left.transpose();
  EXPECT_LT((right - hot).cwiseAbs().maxCoeff(), 2.0f / 255) << right.transpose();
  EXPECT_GT((hot - cold).norm(), 0.3f);

  const std::string path = oakink::testing::temp_dir() + "/heat.png";
  o.caption = "mug: 3 grasps";
  write_heatmap_png(path, quad, values, o);
  const oakink::render::Image back = oakink::render::read_png(path, 3);
  EXPECT_EQ(back.width, 128);
  EXPECT_GT(back.height, 128);  // the caption band
  EXPECT_THROW(render_heatmap(quad, {0, 1}, o), oakink::InvalidInputError);
}
