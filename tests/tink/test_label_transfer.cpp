// Label transfer (issue 18, part 3): part labels of a category's labelled objects carried to a
// new mesh along the learned shape path. A tiny DeepSdf is trained in-test on a few procedural
// mugs (seconds); one more mug is held out (its code fitted) and labelled from the others.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/learn/learn.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/tink/label_transfer.hpp"
#include "tiny_deepsdf.hpp"

namespace oakink::tink {
namespace {

struct MugCategory {
  std::vector<oak::Object> objects;  // 0..3 trained, 4 held out
  std::unique_ptr<learn::DeepSdf> model;
  std::vector<LabelledSource> sources;  // the trained ones with their codes
};

const MugCategory& mugs() {
  static const MugCategory c = [] {
    MugCategory m;
    oak::GenerateOptions g;
    g.target_vertices = 1500;
    for (int i = 0; i < 5; ++i) m.objects.push_back(oak::generate_object("mug", 11 + std::uint64_t(i), g));
    std::vector<const geom::Mesh*> meshes;
    for (int i = 0; i < 4; ++i) meshes.push_back(&m.objects[std::size_t(i)].mesh);
    const learn::Normalization norm = learn::category_normalization(meshes);
    std::vector<learn::SdfSamples> samples;
    for (int i = 0; i < 4; ++i) {
      learn::SampleOptions so;
      so.count = 8000;
      so.seed = std::uint64_t(i) + 1;
      samples.push_back(learn::sample_sdf(m.objects[std::size_t(i)].mesh, norm, so, m.objects[std::size_t(i)].id));
    }
    m.model = std::make_unique<learn::DeepSdf>(testing::tiny_decoder(), 3);
    m.model->train(samples, norm, testing::tiny_training());
    for (int i = 0; i < 4; ++i) m.sources.push_back(labelled_source(m.objects[std::size_t(i)], m.model->code(i)));
    return m;
  }();
  return c;
}

LabelTransferOptions fast_options() {
  LabelTransferOptions o;
  o.fit.iterations = 80;
  o.fit.samples_per_iteration = 2000;
  o.fit_samples = 10000;
  o.path.count = 2;
  o.path.reconstruct.resolution = 24;
  o.mapping.surface_samples = 1500;
  o.source_samples = 3000;
  return o;
}

std::vector<PartLabel> part_labels(const oak::Object& o) {
  std::vector<PartLabel> p;
  for (const auto& q : o.parts) p.push_back({q.name, q.phrases});
  return p;
}

TEST(LabelTransfer, IdentityRecoversTheSourceLabels) {
  const MugCategory& c = mugs();
  const LabelledSource& s = c.sources[0];
  // Without intermediate shapes the samples go straight back onto the source itself: nearly
  // exact up to the part boundaries, where the k-NN vote and the smoothing blur a ring of
  // vertices (measured: body 0.989, handle 0.957 IoU on this 1,500-vertex mug).
  LabelTransferOptions direct = fast_options();
  direct.path.count = 0;
  const LabelTransferResult r0 = transfer_labels(*c.model, {s}, s.mesh, direct, s.code);
  const std::vector<PartIou> iou0 = part_iou(r0.labels, r0.parts, s.labels, s.parts);
  for (const auto& p : iou0) std::printf("  identity (no path) IoU %-8s %.3f\n", p.name.c_str(), p.iou);
  for (const auto& p : iou0) EXPECT_GT(p.iou, 0.9) << p.name;

  // Through the learned path (every shape decoded from the source's own code) the samples
  // visit the tiny model's imperfect reconstruction and come back: still close (measured:
  // body 0.983, handle 0.937).
  const LabelTransferResult r = transfer_labels(*c.model, {s}, s.mesh, fast_options(), s.code);
  ASSERT_EQ(r.labels.size(), s.labels.size());
  EXPECT_FALSE(r.report.code_fitted);
  const std::vector<PartIou> iou = part_iou(r.labels, r.parts, s.labels, s.parts);
  std::printf("identity: %s\n", r.report.summary().c_str());
  for (const auto& p : iou) std::printf("  identity IoU %-8s %.3f\n", p.name.c_str(), p.iou);
  for (const auto& p : iou) EXPECT_GT(p.iou, 0.85) << p.name;
  ASSERT_EQ(r.parts.size(), 2u);
  EXPECT_EQ(r.parts[1].name, "handle");
  EXPECT_EQ(r.parts[1].phrases, s.parts[1].phrases);
  ASSERT_EQ(r.report.sources.size(), 1u);
  EXPECT_GT(r.report.sources[0].agreement, 0.95);
}

TEST(LabelTransfer, HeldOutMugGetsBodyAndHandle) {
  const MugCategory& c = mugs();
  const oak::Object& held = c.objects[4];
  geom::Mesh target = held.mesh;
  target.labels.clear();  // the transfer must not see them
  const LabelTransferResult r = transfer_labels(*c.model, c.sources, target, fast_options());
  EXPECT_TRUE(r.report.code_fitted);
  ASSERT_EQ(r.report.sources.size(), 4u);
  const std::vector<PartIou> iou = part_iou(r.labels, r.parts, held.mesh.labels, part_labels(held));
  std::printf("held out: %s\n", r.report.summary().c_str());
  for (const auto& p : iou) std::printf("  held-out IoU %-8s %.3f\n", p.name.c_str(), p.iou);
  std::printf("  held-out mean IoU %.3f\n", mean_iou(iou));
  ASSERT_EQ(iou.size(), 2u);
  // measured: body 0.962, handle 0.892 (mean 0.927)
  EXPECT_GT(iou[0].iou, 0.85);  // body
  EXPECT_GT(iou[1].iou, 0.7);   // handle
  const std::vector<oak::Part> parts = to_oak_parts(r);
  ASSERT_EQ(parts.size(), r.parts.size());
  int total = 0;
  for (const auto& p : parts) total += p.vertex_count;
  EXPECT_EQ(total, target.num_vertices());
}

TEST(LabelTransfer, SmoothingRemovesAnIsland) {
  geom::Mesh m = geom::shapes::make_uv_sphere(geom::Vec3::Zero(), 0.05, 16, 32);
  std::vector<int> labels(std::size_t(m.num_vertices()));
  for (int v = 0; v < m.num_vertices(); ++v) labels[std::size_t(v)] = m.V(v, 2) > 0 ? 1 : 0;
  // a small island of 1 in the lower half, an unlabelled vertex in the upper half
  int island = -1, hole = -1;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (island < 0 && m.V(v, 2) < -0.03 && std::abs(m.V(v, 2)) < 0.045) island = v;
    if (hole < 0 && m.V(v, 2) > 0.03 && std::abs(m.V(v, 2)) < 0.045) hole = v;
  }
  ASSERT_GE(island, 0);
  ASSERT_GE(hole, 0);
  labels[std::size_t(island)] = 1;
  labels[std::size_t(hole)] = -1;
  int islands = 0, vertices = 0;
  smooth_labels(m, labels, 0, 0.01, &islands, &vertices);
  EXPECT_EQ(labels[std::size_t(island)], 0);
  EXPECT_EQ(labels[std::size_t(hole)], 1);
  EXPECT_EQ(islands, 1);
  EXPECT_EQ(vertices, 1);
}

TEST(LabelTransfer, PartIouMatchesByName) {
  const std::vector<PartLabel> a = {{"body", {"x"}}, {"handle", {"y"}}};
  const std::vector<PartLabel> b = {{"handle", {"y"}}, {"body", {"x"}}};
  const std::vector<int> pa = {0, 0, 1, 1};
  const std::vector<int> pb = {1, 1, 0, 1};  // body, body, handle, body
  const auto iou = part_iou(pa, a, pb, b);
  ASSERT_EQ(iou.size(), 2u);
  EXPECT_EQ(iou[0].name, "handle");
  EXPECT_DOUBLE_EQ(iou[0].iou, 0.5);       // {2} vs {2,3}
  EXPECT_DOUBLE_EQ(iou[1].iou, 2.0 / 3.0);  // {0,1,3} vs {0,1}
  EXPECT_THROW(part_iou({0}, a, pb, b), InvalidInputError);
}

TEST(LabelTransfer, BadInputIsRejected) {
  const MugCategory& c = mugs();
  const learn::DeepSdf& model = *c.model;
  const LabelledSource& s = c.sources[0];
  const geom::Mesh& target = c.objects[4].mesh;
  const LabelTransferOptions o = fast_options();
  EXPECT_THROW(transfer_labels(model, {}, target, o), InvalidInputError);
  EXPECT_THROW(transfer_labels(model, {s}, geom::Mesh{}, o), InvalidInputError);
  LabelledSource bad = s;
  bad.labels.pop_back();
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  bad = s;
  bad.labels[0] = 7;
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  bad = s;
  bad.code.pop_back();
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  bad = s;
  bad.parts[1].name = bad.parts[0].name;
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  bad = s;
  bad.parts.clear();
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  bad = s;
  bad.mesh = geom::Mesh{};
  EXPECT_THROW(transfer_labels(model, {bad}, target, o, s.code), InvalidInputError);
  EXPECT_THROW(transfer_labels(model, {s}, target, o, {1.f, 2.f}), InvalidInputError);
  LabelTransferOptions wrong = o;
  wrong.vote_neighbours = 0;
  EXPECT_THROW(transfer_labels(model, {s}, target, wrong, s.code), InvalidInputError);
  wrong = o;
  wrong.min_island_fraction = 1.5;
  EXPECT_THROW(transfer_labels(model, {s}, target, wrong, s.code), InvalidInputError);
  // an open target cannot be sampled for its code
  geom::Mesh open = target;
  open.F.conservativeResize(open.F.rows() / 2, 3);
  EXPECT_THROW(transfer_labels(model, {s}, open, o), InvalidInputError);
}

}  // namespace
}  // namespace oakink::tink
