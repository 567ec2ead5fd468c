// The training dataset (split law, digest, contents, bad input) and the trainer of CoarseNet
// and RefineNet on a tiny synthetic problem: a few boxes and spheres, a few poses of a small
// open hand (the cage of the open hand, no subdivision), batch 4, a few epochs. Checks that
// the training loss falls on a fixed small set, that a run resumed from a checkpoint ends
// with exactly the weights of an uninterrupted run, determinism by seed and the errors.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>

#include "geom/shapes.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/distances.hpp"
#include "oakink/gen/trainer.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

// Python: int(hashlib.md5(id.encode()).hexdigest(), 16) % 10 for these ids.
//   obj-0 8, obj-1 0, obj-2 5, obj-3 5, obj-7 1, obj-10 8, obj-18 9, obj-37 9


// A UV sphere (closed, outward).
geom::Mesh sphere(const geom::Vec3& c, double r, int n = 8) {
  geom::Mesh m;
  const int rings = n, segs = 2 * n;
  m.V.resize(2 + (rings - 1) * segs, 3);
  m.V.row(0) = (c + geom::Vec3(0, 0, r)).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segs;
      m.V.row(1 + (i - 1) * segs + j) = (c + r * geom::Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th))).transpose();
    }
  const int south = int(m.V.rows()) - 1;
  m.V.row(south) = (c - geom::Vec3(0, 0, r)).transpose();
  std::vector<Eigen::Vector3i> f;
  auto at = [&](int i, int j) { return 1 + (i - 1) * segs + (j % segs); };
  for (int j = 0; j < segs; ++j) f.emplace_back(0, at(1, j), at(1, j + 1));
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      f.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      f.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  for (int j = 0; j < segs; ++j) f.emplace_back(south, at(rings - 1, j + 1), at(rings - 1, j));
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t k = 0; k < f.size(); ++k) m.F.row(Eigen::Index(k)) = f[k].transpose();
  return m;
}

// The open hand's cage (no subdivision): a small hand with MANO's structure.
const hand::HandModel& small_hand() {
  static const hand::HandModel m = hand::build_open_hand({.subdivisions = 0, .pca_samples = 60});
  return m;
}

struct Problem {
  std::vector<DatasetObject> objects;
  std::vector<DatasetGrasp> grasps;
};

// Train: obj-1 (box), obj-2 (sphere), obj-3 (box), 8 grasps; val: obj-0 (sphere), 2 grasps;
// test: obj-18 (box), 1 grasp. Objects are off the origin (the dataset centres them); hands
// have a random root rotation, slightly bent fingers and the middle-finger knuckle (joint 4)
// 1 cm outside the object's bounding sphere (raw transl = that point - J_4).
Problem tiny_problem() {
  const hand::HandLayer layer(small_hand());
  hand::HandOutput out = layer.make_output();
  Problem p;
  p.objects.push_back({"obj-1", geom::shapes::make_box({0.10, 0.00, 0.00}, {0.16, 0.05, 0.08})});
  p.objects.push_back({"obj-2", sphere({-0.05, 0.02, 0.01}, 0.04)});
  p.objects.push_back({"obj-3", geom::shapes::make_box({0.00, -0.03, 0.02}, {0.04, 0.03, 0.12})});
  p.objects.push_back({"obj-0", sphere({0.0, 0.0, 0.0}, 0.035)});
  p.objects.push_back({"obj-18", geom::shapes::make_box({-0.02, -0.02, -0.02}, {0.03, 0.02, 0.05})});
  const int per_object[] = {3, 3, 2, 2, 1};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int o = 0; o < 5; ++o) {
    const geom::Mesh& mesh = p.objects[std::size_t(o)].mesh;
    const geom::Vec3 c = 0.5 * (mesh.V.colwise().minCoeff() + mesh.V.colwise().maxCoeff()).transpose();
    const double half = 0.5 * (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).maxCoeff();
    for (int k = 0; k < per_object[o]; ++k) {
      DatasetGrasp g;
      g.object = o;
      g.intent = (o + k) % 2;  // use / hold
      for (int j = 0; j < 3; ++j) g.pose[j] = 1.2 * U(rng);
      for (int j = 3; j < 48; ++j) g.pose[j] = 0.15 * U(rng);
      geom::Vec3 dir(U(rng), U(rng), U(rng));
      dir.normalize();
      layer.forward(g.pose.data(), nullptr, nullptr, out);
      g.transl = c + (half + 0.01) * dir - out.joints.row(4).transpose();
      p.grasps.push_back(g);
    }
  }
  return p;
}

DatasetOptions tiny_options() {
  DatasetOptions o;
  o.num_points = 96;
  o.seed = 3;
  return o;
}

const GraspDataset& tiny_dataset() {
  static const GraspDataset ds = [] {
    const Problem p = tiny_problem();
    return build_grasp_dataset(p.objects, p.grasps, small_hand(), tiny_options());
  }();
  return ds;
}

TrainerOptions tiny_trainer_options() {
  TrainerOptions o;
  o.batch_size = 4;
  o.epochs = 4;
  o.seed = 11;
  return o;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "(no InvalidInputError)";
}

// ------------------------------------------------------------------------------ dataset

TEST(GenDataset, Md5AndTheSplitLaw) {
  // int(md5(id), 16) % 10 from Python (top of this file): 0..7 train, 8 val, 9 test.
  EXPECT_EQ(object_split("obj-1"), Split::Train);
  EXPECT_EQ(object_split("obj-2"), Split::Train);
  EXPECT_EQ(object_split("obj-7"), Split::Train);
  EXPECT_EQ(object_split("obj-0"), Split::Val);
  EXPECT_EQ(object_split("obj-10"), Split::Val);
  EXPECT_EQ(object_split("obj-18"), Split::Test);
  EXPECT_EQ(object_split("obj-37"), Split::Test);
}

TEST(GenDataset, SplitsAreDisjointByObjectAndTheirDigestIsStable) {
  const GraspDataset& ds = tiny_dataset();
  ASSERT_EQ(ds.samples.size(), 11u);
  const std::vector<int> tr = ds.split_indices(Split::Train), va = ds.split_indices(Split::Val),
                         te = ds.split_indices(Split::Test);
  EXPECT_EQ(tr.size(), 8u);
  EXPECT_EQ(va.size(), 2u);
  EXPECT_EQ(te.size(), 1u);
  std::set<int> all(tr.begin(), tr.end());
  all.insert(va.begin(), va.end());
  all.insert(te.begin(), te.end());
  EXPECT_EQ(all.size(), ds.samples.size());  // disjoint and covering
  std::set<int> train_objects, other_objects;
  for (int i : tr) train_objects.insert(ds.samples[std::size_t(i)].object);
  for (int i : va) other_objects.insert(ds.samples[std::size_t(i)].object);
  for (int i : te) other_objects.insert(ds.samples[std::size_t(i)].object);
  for (int o : train_objects) EXPECT_EQ(other_objects.count(o), 0u) << "object " << o << " on both sides";
  // Grasp ids default to <object id>#k; the digest is the md5 of the sorted lines.
  EXPECT_EQ(ds.samples[0].id, "obj-1#0");
  EXPECT_EQ(ds.samples[2].id, "obj-1#2");
  EXPECT_EQ(ds.split_digest(Split::Val), md5_hex("obj-0\tobj-0#0\nobj-0\tobj-0#1\n"));
  EXPECT_EQ(ds.split_digest(Split::Test), md5_hex("obj-18\tobj-18#0\n"));
  // Same inputs, same digests; the order of the grasps does not matter (ids given), removing
  // one changes the digest of its split only.
  Problem p = tiny_problem();
  for (std::size_t g = 0; g < p.grasps.size(); ++g) p.grasps[g].id = ds.samples[g].id;
  std::reverse(p.grasps.begin(), p.grasps.end());
  const GraspDataset again = build_grasp_dataset(p.objects, p.grasps, small_hand(), tiny_options());
  for (Split s : {Split::Train, Split::Val, Split::Test}) EXPECT_EQ(again.split_digest(s), ds.split_digest(s));
  p.grasps.erase(p.grasps.begin());  // the last one originally: obj-18's
  const GraspDataset fewer = build_grasp_dataset(p.objects, p.grasps, small_hand(), tiny_options());
  EXPECT_EQ(fewer.split_digest(Split::Train), ds.split_digest(Split::Train));
  EXPECT_NE(fewer.split_digest(Split::Test), ds.split_digest(Split::Test));
  const SplitSummary s = ds.split_summary(Split::Train);
  EXPECT_EQ(s.grasps, 8);
  EXPECT_EQ(s.objects, 3);
  EXPECT_NE(ds.summary().find("train 8 grasps on 3 objects (md5 " + s.digest + ")"), std::string::npos) << ds.summary();
}

TEST(GenDataset, SamplesHoldTheCentredObjectTheHandAndItsDistances) {
  const GraspDataset& ds = tiny_dataset();
  const Problem p = tiny_problem();
  const hand::HandLayer layer(small_hand());
  EXPECT_EQ(ds.num_vertices, layer.num_vertices());
  EXPECT_EQ(ds.num_points, 96);
  EXPECT_EQ(ds.basis_fingerprint, bps_fingerprint(default_bps_basis()));
  for (std::size_t g = 0; g < ds.samples.size(); ++g) {
    const GraspSample& s = ds.samples[g];
    const DatasetGrasp& in = p.grasps[g];
    const ObjectData& o = ds.objects[std::size_t(s.object)];
    const geom::Mesh& mesh = p.objects[std::size_t(s.object)].mesh;
    const geom::Vec3 c = 0.5 * (mesh.V.colwise().minCoeff() + mesh.V.colwise().maxCoeff()).transpose();
    EXPECT_LT((o.center_m - c).norm(), 1e-12);
    // The networks' transl (OakInk convention): joint 4 of the posed hand, centred frame.
    hand::HandOutput posed = layer.make_output();
    layer.forward(in.pose.data(), nullptr, in.transl.data(), posed);
    EXPECT_LT((s.transl - (posed.joints.row(4).transpose() - c)).norm(), 1e-12);
    geom::MatX3d raw_verts = posed.verts;
    raw_verts.rowwise() -= c.transpose();
    EXPECT_LT((s.verts - raw_verts).cwiseAbs().maxCoeff(), 1e-12);
    // The points lie in the centred bounding box; the BPS is theirs.
    const geom::Vec3 half = 0.5 * (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).transpose();
    EXPECT_TRUE((o.points.cwiseAbs().colwise().maxCoeff().transpose().array() <= half.array() + 1e-9).all());
    EXPECT_LT((o.bps - bps_distances(default_bps_basis(), o.points)).cwiseAbs().maxCoeff(), 1e-12);
    // The same vertices from the networks' transl (as MeshHandDistances poses them).
    const MeshHandDistances dist(layer, o.points, TranslConvention::OakInk);
    HandParams hp;
    hp.pose = in.pose;
    hp.transl = s.transl;
    EXPECT_LT((s.verts - dist.vertices(hp)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((s.global_rotation - hand::rodrigues(in.pose.head<3>())).norm(), 1e-12);
    // h2o (float32 inside) against the k-d tree's distances; o2h's magnitude is the distance
    // from each object point to the nearest hand vertex; the surface is never farther than the
    // nearest surface sample.
    EXPECT_LT((s.h2o - dist(0, hp).to_object).cwiseAbs().maxCoeff(), 2e-6);
    const geom::KdTree hand_tree(s.verts);
    for (Eigen::Index n = 0; n < o.points.rows(); ++n) {
      double sq = 0;
      hand_tree.nearest(o.points.row(n).transpose(), &sq);
      ASSERT_NEAR(std::abs(s.o2h[n]), std::sqrt(sq), 2e-6);
    }
    EXPECT_TRUE((s.surface_distance.array() <= s.h2o.array() + 1e-6).all());
    EXPECT_TRUE((s.surface_distance.array() >= 0).all());
    EXPECT_EQ(s.intent, in.intent);
  }
  // Some vertices touch (within 5 mm), not all: the contact weights are informative.
  const ContactWeights w = ds.contact_weights(Split::Train);
  EXPECT_EQ(w.grasps, 8);
  EXPECT_EQ(w.weights.maxCoeff(), 1.0);
  EXPECT_EQ(w.weights.minCoeff(), 0.0);
}

TEST(GenDataset, RotatedSamplesStayConsistent) {
  // For both conventions: the hand layer poses the rotated parameters onto the rotated
  // vertices, the BPS is the rotated points', the distances are those of the rotated pair.
  const Problem p = tiny_problem();
  const hand::HandLayer layer(small_hand());
  for (TranslConvention conv : {TranslConvention::OakInk, TranslConvention::GrabNet}) {
    DatasetOptions opt = tiny_options();
    opt.convention = conv;
    const GraspDataset ds = build_grasp_dataset(p.objects, p.grasps, small_hand(), opt);
    const Eigen::Matrix3d R = euler_xyz({0.7, -1.1, 2.4});
    EXPECT_LT((euler_xyz({0.7, 0, 0}) - hand::rodrigues({0.7, 0, 0})).norm(), 1e-12);
    EXPECT_LT((R - hand::rodrigues({0, 0, 2.4}) * hand::rodrigues({0, -1.1, 0}) * hand::rodrigues({0.7, 0, 0})).norm(), 1e-12);
    for (int i : {0, 4, 9}) {
      const RotatedSample r = rotate_sample(ds, i, R);
      const GraspSample& s = r.sample;
      EXPECT_LT((r.points - ds.objects[std::size_t(s.object)].points * R.transpose()).cwiseAbs().maxCoeff(), 1e-15);
      EXPECT_LT((r.bps - bps_distances(default_bps_basis(), r.points)).cwiseAbs().maxCoeff(), 1e-15);
      EXPECT_LT((s.global_rotation - hand::rodrigues(s.pose.head<3>())).norm(), 1e-9);
      const MeshHandDistances dist(layer, r.points, conv);
      HandParams hp;
      hp.pose = s.pose;
      hp.transl = s.transl;
      const geom::MatX3d v = dist.vertices(hp);
      EXPECT_LT((v - s.verts).cwiseAbs().maxCoeff(), 1e-9) << "sample " << i;
      EXPECT_LT((v - ds.samples[std::size_t(i)].verts * R.transpose()).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((dist(0, hp).to_object - s.h2o).cwiseAbs().maxCoeff(), 2e-6);
      EXPECT_EQ(rotate_sample(ds, i, R, false).bps.size(), 0);
    }
    EXPECT_THROW(rotate_sample(ds, 99, R), InvalidInputError);
    EXPECT_THROW(rotate_sample(ds, 0, 2 * R), InvalidInputError);
  }
}

TEST(GenDataset, BadInputIsRefusedWithTheReason) {
  const Problem p = tiny_problem();
  const hand::HandModel& m = small_hand();
  EXPECT_NE(message_of([&] { build_grasp_dataset({}, p.grasps, m); }).find("no objects"), std::string::npos);
  EXPECT_NE(message_of([&] { build_grasp_dataset(p.objects, {}, m); }).find("no grasps"), std::string::npos);
  Problem q = p;
  q.grasps[3].object = 9;
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("grasp 3 names object 9"),
            std::string::npos);
  q = p;
  q.objects[2].id = "obj-1";
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("also object 0"), std::string::npos);
  q = p;
  q.objects[1].id.clear();
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("no id"), std::string::npos);
  q = p;
  q.grasps[0].intent = 4;
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("intent 4"), std::string::npos);
  q = p;
  q.grasps[1].shape = Eigen::VectorXd::Zero(11);
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("11 shape coefficients"),
            std::string::npos);
  q = p;
  q.grasps[2].pose[5] = std::nan("");
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("non-finite"), std::string::npos);
  q = p;
  q.objects[0].mesh.F.resize(0, 3);
  EXPECT_NE(message_of([&] { build_grasp_dataset(q.objects, q.grasps, m); }).find("no faces"), std::string::npos);
  DatasetOptions o;
  o.basis = geom::MatX3d::Zero(10, 3);
  EXPECT_NE(message_of([&] { build_grasp_dataset(p.objects, p.grasps, m, o); }).find("4096 x 3"), std::string::npos);
}

// ------------------------------------------------------------------------------ trainer

bool same_state(const StateDict& a, const StateDict& b, std::string* first_difference) {
  if (a.size() != b.size()) return false;
  for (const auto& [name, t] : a) {
    const auto it = b.find(name);
    if (it == b.end() || it->second.shape != t.shape || it->second.values != t.values) {
      *first_difference = name;
      return false;
    }
  }
  return true;
}

TEST(GenTrainer, BadInputIsRefusedWithTheReason) {
  const GraspDataset& ds = tiny_dataset();
  const TrainerOptions o = tiny_trainer_options();
  EXPECT_NE(message_of([&] { Trainer(GraspDataset{}, small_hand(), o); }).find("dataset is empty"), std::string::npos);
  // A hand model with another vertex count than the dataset's.
  const std::string other = message_of([&] { Trainer(ds, hand::open_hand(), o); });
  EXPECT_NE(other.find("vertices"), std::string::npos) << other;
  EXPECT_NE(other.find(std::to_string(ds.num_vertices)), std::string::npos) << other;
  // A sample whose vertices do not match the model's count.
  GraspDataset broken = ds;
  broken.samples[5].verts.conservativeResize(10, 3);
  const std::string mismatch = message_of([&] { Trainer(broken, small_hand(), o); });
  EXPECT_NE(mismatch.find("sample 5"), std::string::npos) << mismatch;
  EXPECT_NE(mismatch.find("mismatched vertex counts"), std::string::npos) << mismatch;
  TrainerOptions b = o;
  b.batch_size = 9;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), b); }).find("fewer than batch_size 9"), std::string::npos);
  b.batch_size = 1;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), b); }).find("batch_size must be >= 2"), std::string::npos);
  b = o;
  b.variant = Variant::HoverGen;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), b); }).find("HoverGen"), std::string::npos);
  b = o;
  b.variant = Variant::IntGen;
  b.num_intents = 1;  // the tiny problem has intents 0 and 1
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), b); }).find("intent 1"), std::string::npos);
  b = o;
  b.train_coarse = b.train_refine = false;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), b); }).find("nothing to train"), std::string::npos);
  GraspDataset no_val = ds;
  for (ObjectData& od : no_val.objects)
    if (od.split == Split::Val) od.split = Split::Test;
  b = TrainerOptions::grabnet();
  b.batch_size = 4;
  EXPECT_NE(message_of([&] { Trainer(no_val, small_hand(), b); }).find("val split is empty"), std::string::npos);
}

// The mean of a loss over epochs [from, to) of a run.
LossTerms epoch_mean(const TrainReport& r, bool refine, int from, int to) {
  LossTerms m;
  for (int e = from; e < to; ++e) m += (refine ? r.history[std::size_t(e)].refine_train : r.history[std::size_t(e)].coarse_train) * (1.0 / (to - from));
  return m;
}

TEST(GenTrainer, LossFallsWhenOverfittingASmallSet) {
  // The 8 train grasps in one batch (BatchNorm sees the same samples every step), no
  // augmentation, lr 1e-4, each network alone. CoarseNet, 15 steps: the first epoch's loss is the untrained network's (one
  // step, before the update), compared with the mean of the last 5 epochs. (At OakInk's 5e-4,
  // Adam's first steps, which move every weight by about lr at once, first raise the loss of
  // this tiny problem several times over; it falls below the start only after ~15 steps.)
  // RefineNet, 40 steps: its loss is noisy (every step draws a new perturbation, 0.2 rad per
  // finger component, and dropout) and falls slowly at first (in training mode its BatchNorms
  // make the untrained residuals large; it first has to learn to leave the hand alone), so the
  // means of the first and the last 10 epochs are compared.
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.batch_size = 8;
  o.lr = 1e-4;
  o.epochs = 15;
  o.augment_coarse_deg = o.augment_refine_deg = 0;  // a fixed set
  o.train_refine = false;
  std::vector<std::string> lines;
  o.on_progress = [&](const std::string& l) { lines.push_back(l); };
  o.progress_interval_s = 1e9;  // only the first line and the forced final one
  Trainer coarse(ds, small_hand(), o);
  const TrainReport rc = coarse.train();
  ASSERT_EQ(rc.history.size(), 15u);
  EXPECT_EQ(rc.epochs_done, 15);
  EXPECT_EQ(rc.steps_done, 15);
  const LossTerms c0 = rc.history.front().coarse_train, c1 = epoch_mean(rc, false, 10, 15);
  o.epochs = 40;
  o.train_refine = true;
  o.train_coarse = false;
  o.on_progress = nullptr;
  Trainer refine(ds, small_hand(), o);
  const TrainReport rr = refine.train();
  ASSERT_EQ(rr.history.size(), 40u);
  const LossTerms r0 = epoch_mean(rr, true, 0, 10), r1 = epoch_mean(rr, true, 30, 40);
  std::printf("[ losses ] coarse %.3f -> %.3f (vertex %.3f -> %.3f) in %.2f s; refine %.3f -> %.3f (vertex %.3f -> %.3f) in %.2f s\n",
              c0.total, c1.total, c0.vertex, c1.vertex, rc.seconds, r0.total, r1.total, r0.vertex, r1.vertex, rr.seconds);
  EXPECT_LT(c1.total, 0.25 * c0.total);
  EXPECT_LT(c1.vertex, 0.25 * c0.vertex);
  EXPECT_LT(r1.total, 0.8 * r0.total);
  EXPECT_LT(r1.vertex, 0.8 * r0.vertex);
  EXPECT_TRUE(rc.history.back().has_val);
  EXPECT_GT(rc.history.back().coarse_val.total, 0);
  EXPECT_EQ(rc.history.back().refine_train.total, 0);  // not trained
  EXPECT_EQ(rc.train_digest, ds.split_digest(Split::Train));
  EXPECT_EQ(rc.train_grasps, 8);
  EXPECT_EQ(rc.val_grasps, 2);
  ASSERT_EQ(lines.size(), 2u);  // at most one line per progress_interval_s, plus the final one
  EXPECT_NE(lines.back().find("epoch 15"), std::string::npos) << lines.back();
  EXPECT_NE(rc.summary().find("15 epochs"), std::string::npos) << rc.summary();
}

TEST(GenTrainer, ResumedRunEqualsTheUninterruptedOne) {
  // 3 epochs of 2 steps with OGG's augmentation (the default), the lr halved from epoch 2 on (a
  // milestone after the resume point).
  const GraspDataset& ds = tiny_dataset();
  const std::string dir = testing::temp_dir();
  TrainerOptions o = tiny_trainer_options();
  o.epochs = 3;
  o.lr_milestones = {2};
  o.lr_gamma = 0.5;
  Trainer straight(ds, small_hand(), o);
  const TrainReport ra = straight.train();
  ASSERT_EQ(ra.epochs_done, 3);
  EXPECT_EQ(ra.history[1].coarse_lr, o.lr);
  EXPECT_EQ(ra.history[2].coarse_lr, 0.5 * o.lr);

  // Stopped after epoch 1 (checkpoint written), then a new trainer resumes from the file.
  TrainerOptions c = o;
  c.checkpoint_path = dir + "/run.ckpt";
  c.checkpoint_every = 100;  // written only when stopped and after the last epoch (about 200 MB each)
  {
    Trainer first(ds, small_hand(), c);
    const TrainReport r1 = first.train([](const EpochReport& e) { return e.epoch < 1; });
    EXPECT_EQ(r1.epochs_done, 1);
    EXPECT_NE(r1.termination.find("stopped by the caller"), std::string::npos) << r1.termination;
  }
  Trainer resumed(ds, small_hand(), c);
  const TrainReport rb = resumed.train();
  EXPECT_EQ(rb.resumed_from_epoch, 1);
  EXPECT_EQ(rb.epochs_done, 3);
  EXPECT_EQ(rb.steps_done, ra.steps_done);
  std::string diff;
  EXPECT_TRUE(same_state(straight.coarse().state_dict(), resumed.coarse().state_dict(), &diff)) << diff;
  EXPECT_TRUE(same_state(straight.refine().state_dict(), resumed.refine().state_dict(), &diff)) << diff;
  ASSERT_EQ(rb.history.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(rb.history[e].coarse_train.total, ra.history[e].coarse_train.total) << e;
    EXPECT_EQ(rb.history[e].refine_val.total, ra.history[e].refine_val.total) << e;
  }

  // Explicit save / load: 2 epochs, save, load into a trainer asked for 3, 1 more.
  TrainerOptions two = o;
  two.epochs = 2;
  Trainer k(ds, small_hand(), two);
  k.train();
  k.save_checkpoint(dir + "/two.ckpt");
  std::printf("[ size   ] checkpoint %.1f MB\n", double(std::filesystem::file_size(dir + "/two.ckpt")) / 1e6);
  Trainer rest(ds, small_hand(), o);
  rest.load_checkpoint(dir + "/two.ckpt");
  EXPECT_EQ(rest.epochs_done(), 2);
  rest.train();
  EXPECT_TRUE(same_state(straight.coarse().state_dict(), rest.coarse().state_dict(), &diff)) << diff;
  EXPECT_TRUE(same_state(straight.refine().state_dict(), rest.refine().state_dict(), &diff)) << diff;

  // A checkpoint of another run (another seed) is refused, naming what differs.
  TrainerOptions other = o;
  other.seed = 12;
  Trainer wrong(ds, small_hand(), other);
  const std::string m = message_of([&] { wrong.load_checkpoint(dir + "/two.ckpt"); });
  EXPECT_NE(m.find("another run"), std::string::npos) << m;
  EXPECT_NE(m.find("seed"), std::string::npos) << m;
  EXPECT_THROW(wrong.load_checkpoint(dir + "/missing.ckpt"), IOError);
  std::filesystem::remove_all(dir);
}

TEST(GenTrainer, TheSeedDecides) {
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.epochs = 1;
  o.train_refine = false;
  Trainer a(ds, small_hand(), o), b(ds, small_hand(), o);
  a.train();
  b.train();
  std::string diff;
  EXPECT_TRUE(same_state(a.coarse().state_dict(), b.coarse().state_dict(), &diff)) << diff;
  o.seed = 12;
  Trainer c(ds, small_hand(), o);
  c.train();
  EXPECT_FALSE(same_state(a.coarse().state_dict(), c.coarse().state_dict(), &diff));
  // The augmentation (on by default) changes the samples, hence the weights.
  o.seed = 11;
  o.augment_coarse_deg = 0;
  Trainer d(ds, small_hand(), o);
  d.train();
  EXPECT_FALSE(same_state(a.coarse().state_dict(), d.coarse().state_dict(), &diff));
  // Not trained: RefineNet keeps its initial weights.
  Trainer fresh(ds, small_hand(), tiny_trainer_options());
  EXPECT_TRUE(same_state(a.refine().state_dict(), fresh.refine().state_dict(), &diff)) << diff;
}

// The KL warm-up: no KL in the first epoch's training loss, half of it in the second (of a
// 2-epoch warm-up), the full weight in validation throughout; and another run than without it.
TEST(GenTrainer, KlWarmupRaisesTheTrainingKlWeightFromZero) {
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.epochs = 2;
  o.train_refine = false;
  o.kl_warmup_epochs = 2;
  Trainer t(ds, small_hand(), o);
  const TrainReport r = t.train();
  ASSERT_EQ(r.history.size(), 2u);
  EXPECT_EQ(r.history[0].coarse_train.kl, 0.0);
  EXPECT_GT(r.history[1].coarse_train.kl, 0.0);
  EXPECT_GT(r.history[0].coarse_val.kl, 0.0);
  o.kl_warmup_epochs = 0;
  Trainer plain(ds, small_hand(), o);
  const TrainReport p = plain.train();
  EXPECT_GT(p.history[0].coarse_train.kl, 0.0);
  std::string diff;
  EXPECT_FALSE(same_state(t.coarse().state_dict(), plain.coarse().state_dict(), &diff));
  o.kl_warmup_epochs = -1;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), o); }).find("kl_warmup_epochs"), std::string::npos);
}

TEST(GenTrainer, IntGenTrainsTheIntentEmbedding) {
  // CoarseIntentNet with the tiny problem's 2 intents (use, hold), with GraspGen's RefineNet.
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.variant = Variant::IntGen;
  o.num_intents = 2;
  o.epochs = 1;
  o.train_refine = false;
  Trainer t(ds, small_hand(), o);
  const StateDict before = t.coarse().state_dict();
  ASSERT_EQ(before.count("intent_embed.weight"), 1u);
  const TrainReport r = t.train();
  EXPECT_EQ(r.steps_done, 2);
  EXPECT_TRUE(std::isfinite(r.history.back().coarse_train.total));
  EXPECT_EQ(t.coarse().config().variant, Variant::IntGen);
  EXPECT_NE(t.coarse().state_dict().at("intent_embed.weight").values, before.at("intent_embed.weight").values);
  EXPECT_GT(t.evaluate_coarse(Split::Val).total, 0);
}

}  // namespace
}  // namespace oakink::gen

// ------------------------------------------------------------------------------ HoverGen

namespace oakink::gen {
namespace {

// The tiny problem as handovers: every grasp receives from a giver whose hand is the grasp's
// mirror through the object's centre (another pose, on the far side), so giver and receiver
// never coincide.
Problem tiny_handover_problem() {
  Problem p = tiny_problem();
  const hand::HandLayer layer(small_hand());
  hand::HandOutput out = layer.make_output();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (DatasetGrasp& g : p.grasps) {
    const geom::Mesh& mesh = p.objects[std::size_t(g.object)].mesh;
    const geom::Vec3 c = 0.5 * (mesh.V.colwise().minCoeff() + mesh.V.colwise().maxCoeff()).transpose();
    layer.forward(g.pose.data(), nullptr, g.transl.data(), out);
    const geom::Vec3 knuckle = out.joints.row(4).transpose();
    GiverHand giver;
    for (int j = 0; j < 3; ++j) giver.pose[j] = 1.2 * U(rng);
    for (int j = 3; j < 48; ++j) giver.pose[j] = 0.15 * U(rng);
    layer.forward(giver.pose.data(), nullptr, nullptr, out);
    giver.transl = 2 * c - knuckle - out.joints.row(4).transpose();  // its knuckle opposite the receiver's
    g.giver = giver;
  }
  return p;
}

const GraspDataset& tiny_handover_dataset() {
  static const GraspDataset ds = [] {
    const Problem p = tiny_handover_problem();
    return build_grasp_dataset(p.objects, p.grasps, small_hand(), tiny_options());
  }();
  return ds;
}

TrainerOptions tiny_hovergen_options() {
  TrainerOptions o = TrainerOptions::hovergen();
  o.batch_size = 4;
  o.epochs = 1;
  o.seed = 11;
  return o;
}

TEST(GenDataset, GiverHandsAreCarriedRotatedAndMeasured) {
  const Problem p = tiny_handover_problem();
  const hand::HandLayer layer(small_hand());
  for (TranslConvention conv : {TranslConvention::OakInk, TranslConvention::GrabNet}) {
    DatasetOptions opt = tiny_options();
    opt.convention = conv;
    const GraspDataset ds = build_grasp_dataset(p.objects, p.grasps, small_hand(), opt);
    for (std::size_t g = 0; g < ds.samples.size(); ++g) {
      const GraspSample& s = ds.samples[g];
      const GiverHand& in = *p.grasps[g].giver;
      ASSERT_TRUE(s.has_giver);
      const geom::Vec3 c = ds.objects[std::size_t(s.object)].center_m;
      hand::HandOutput posed = layer.make_output();
      layer.forward(in.pose.data(), nullptr, in.transl.data(), posed);
      geom::MatX3d v = posed.verts;
      v.rowwise() -= c.transpose();
      EXPECT_LT((s.giver_verts - v).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((s.giver_rotation - hand::rodrigues(in.pose.head<3>())).norm(), 1e-12);
      const geom::Vec3 want = conv == TranslConvention::OakInk ? geom::Vec3(posed.joints.row(4).transpose() - c)
                                                               : geom::Vec3(in.transl - c);
      EXPECT_LT((s.giver_transl - want).norm(), 1e-12);
      // h2h: every receiver vertex to its nearest giver vertex (float32 inside).
      const geom::KdTree giver_tree(s.giver_verts);
      ASSERT_EQ(s.h2h.size(), s.verts.rows());
      for (Eigen::Index k = 0; k < s.verts.rows(); ++k) {
        double sq = 0;
        giver_tree.nearest(s.verts.row(k).transpose(), &sq);
        ASSERT_NEAR(s.h2h[k], std::sqrt(sq), 2e-6) << "sample " << g << " vertex " << k;
      }
      EXPECT_GT(s.h2h.maxCoeff(), 0.02);  // the giver is on the object's far side
      // The giver rotates with object and hand: the layer poses the rotated giver's parameters
      // (under the convention) onto the rotated vertices; h2h is unchanged.
      const Eigen::Matrix3d R = euler_xyz({0.4, 0.9, -1.3});
      const RotatedSample r = rotate_sample(ds, int(g), R, false);
      EXPECT_LT((r.sample.giver_verts - s.giver_verts * R.transpose()).cwiseAbs().maxCoeff(), 1e-12);
      const MeshHandDistances dist(layer, r.points, conv);
      HandParams hp;
      hp.pose = in.pose;
      hp.pose.head<3>() = hand::axis_angle(r.sample.giver_rotation);
      hp.transl = r.sample.giver_transl;
      EXPECT_LT((dist.vertices(hp) - r.sample.giver_verts).cwiseAbs().maxCoeff(), 1e-9) << "sample " << g;
      EXPECT_EQ(r.sample.h2h, s.h2h);
    }
  }
  EXPECT_FALSE(tiny_dataset().samples[0].has_giver);
  EXPECT_EQ(tiny_dataset().samples[0].h2h.size(), 0);
  Problem bad = p;
  bad.grasps[1].giver->transl[0] = std::nan("");
  EXPECT_NE(message_of([&] { build_grasp_dataset(bad.objects, bad.grasps, small_hand()); }).find("giver"),
            std::string::npos);
}

TEST(GenTrainer, HoverGenTrainsTheHandoverNetworksOnTheGiversHand) {
  const GraspDataset& ds = tiny_handover_dataset();
  const TrainerOptions o = tiny_hovergen_options();
  EXPECT_EQ(o.refine_loss.h2h, 35);
  EXPECT_EQ(o.refine_loss.vertex, 20);
  EXPECT_TRUE(o.refine_loss.h2o_raw_weights);
  Trainer t(ds, small_hand(), o);
  EXPECT_EQ(t.coarse().config().variant, Variant::HoverGen);
  EXPECT_EQ(t.refine().config().variant, Variant::HoverGen);
  const StateDict c0 = t.coarse().state_dict(), r0 = t.refine().state_dict();
  const TrainReport r = t.train();
  EXPECT_EQ(r.steps_done, 2);
  const EpochReport& e = r.history.back();
  EXPECT_TRUE(std::isfinite(e.coarse_train.total) && std::isfinite(e.refine_train.total));
  // RefineHandoverNet's loss has the giver term, CoarseHandoverNet's does not.
  EXPECT_GT(e.refine_train.h2h, 0);
  EXPECT_EQ(e.coarse_train.h2h, 0);
  EXPECT_NEAR(e.refine_val.total, e.refine_val.h2o + e.refine_val.h2h + e.refine_val.vertex + e.refine_val.edge,
              1e-5 * e.refine_val.total);
  std::string diff;
  EXPECT_FALSE(same_state(c0, t.coarse().state_dict(), &diff));
  EXPECT_FALSE(same_state(r0, t.refine().state_dict(), &diff));
  // The giver is an input: moving every giver changes CoarseHandoverNet's validation loss.
  GraspDataset moved = ds;
  for (GraspSample& s : moved.samples) s.giver_transl += Eigen::Vector3d(0.3, -0.2, 0.1);
  Trainer same(moved, small_hand(), o);
  same.load_checkpoint([&] {
    const std::string dir = testing::temp_dir();
    t.save_checkpoint(dir + "/h.ckpt");
    return dir + "/h.ckpt";
  }());
  EXPECT_NE(same.evaluate_coarse(Split::Val).total, t.evaluate_coarse(Split::Val).total);
}

TEST(GenTrainer, HoverGenAndItsDataAreRefusedElsewhere) {
  TrainerOptions o = tiny_hovergen_options();
  // HoverGen needs givers; the others refuse them; the h2h weight belongs to HoverGen.
  std::string m = message_of([&] { Trainer(tiny_dataset(), small_hand(), o); });
  EXPECT_NE(m.find("no giver"), std::string::npos) << m;
  TrainerOptions g = tiny_trainer_options();
  m = message_of([&] { Trainer(tiny_handover_dataset(), small_hand(), g); });
  EXPECT_NE(m.find("has a giver"), std::string::npos) << m;
  g.refine_loss.h2h = 35;
  m = message_of([&] { Trainer(tiny_dataset(), small_hand(), g); });
  EXPECT_NE(m.find("h2h"), std::string::npos) << m;
  o.refine_loss = RefineLossWeights{};
  m = message_of([&] { Trainer(tiny_handover_dataset(), small_hand(), o); });
  EXPECT_NE(m.find("handover()"), std::string::npos) << m;
}

}  // namespace
}  // namespace oakink::gen

namespace oakink::gen {
namespace {

// refine_from_coarse: RefineNet's starts from CoarseNet's samples change what RefineNet learns,
// leave CoarseNet untouched (its decode runs in eval mode: no BatchNorm statistics move), are
// part of the run's signature, and work with the augmentation (the BPS of rotated samples).
TEST(GenTrainer, RefineNetCanStartFromCoarseNetsSamples) {
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.epochs = 1;
  o.train_coarse = false;
  Trainer plain(ds, small_hand(), o);
  plain.train();
  o.refine_from_coarse = 1;
  Trainer from_coarse(ds, small_hand(), o);
  const StateDict coarse_before = from_coarse.coarse().state_dict();
  const TrainReport r = from_coarse.train();
  EXPECT_TRUE(std::isfinite(r.history.back().refine_train.total));
  std::string diff;
  EXPECT_TRUE(same_state(coarse_before, from_coarse.coarse().state_dict(), &diff)) << diff;
  EXPECT_FALSE(same_state(plain.refine().state_dict(), from_coarse.refine().state_dict(), &diff));
  EXPECT_NE(from_coarse.signature().find("refine_from_coarse"), std::string::npos);
  EXPECT_EQ(plain.signature().find("refine_from_coarse"), std::string::npos);  // earlier runs' signatures stay
  o.refine_from_coarse = 1.5;
  EXPECT_NE(message_of([&] { Trainer(ds, small_hand(), o); }).find("refine_from_coarse"), std::string::npos);
}

}  // namespace
}  // namespace oakink::gen

namespace oakink::gen {
namespace {

// zero_init_refine_heads: a fresh RefineNet with zero correction heads is the identity (the
// start comes back, through the 6D round trip), and it is part of the run's signature.
TEST(GenTrainer, ZeroInitialisedRefineHeadsLeaveTheHandAlone) {
  const GraspDataset& ds = tiny_dataset();
  TrainerOptions o = tiny_trainer_options();
  o.zero_init_refine_heads = true;
  const Trainer t(ds, small_hand(), o);
  const StateDict sd = t.refine().state_dict();
  for (const char* k : {"out_p.weight", "out_p.bias", "out_t.weight", "out_t.bias"})
    for (double v : sd.at(k).values) ASSERT_EQ(v, 0.0) << k;
  EXPECT_NE(t.signature().find("zero_init_refine_heads"), std::string::npos);
  const hand::HandLayer layer(small_hand());
  const ObjectData& od = ds.objects[0];
  const MeshHandDistances dist(layer, od.points, TranslConvention::OakInk);
  HandParams start;
  start.pose = ds.samples[0].pose;
  start.transl = ds.samples[0].transl;
  const std::vector<HandParams> out = t.refine().refine({start}, dist);
  EXPECT_LT((out[0].transl - start.transl).norm(), 1e-6);
  EXPECT_LT((out[0].pose - start.pose).cwiseAbs().maxCoeff(), 1e-5);
  // The references' initialisation moves it.
  o.zero_init_refine_heads = false;
  const Trainer r(ds, small_hand(), o);
  EXPECT_GT((r.refine().refine({start}, dist)[0].transl - start.transl).norm(), 1e-3);
}

}  // namespace
}  // namespace oakink::gen
