// `oakink image export`: a repository's grasps rendered in the OakInk-Image layout. The
// pictures, masks and depth agree with the annotations; the annotations agree with each
// other (general_info's world-frame hand through the hand layer and cam_extr gives hand_j);
// the reader and the evaluators read the export; a resumed export redoes only what is missing,
// byte for byte.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "oakink/annotate/capture.hpp"
#include "oakink/annotate/layout.hpp"
#include "oakink/annotate/simulate.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/image/export.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/render/image.hpp"
#include "oakink/repo/store.hpp"
#include "repo/repo_testing.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace oakink;
using oakink::testing::run_oakink;

namespace {

// A repository with one 5 cm box ("mug" category) and two accepted right-hand grasps.
std::string make_repo(const std::string& dir) {
  const std::string path = dir + "/repo";
  auto r = repo::Repository::open(path, repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("box_1", "mug"));  // an underscore: the exported id must drop it
  for (int k = 0; k < 2; ++k) {
    ink::Interaction x;
    x.id = "box_1/grasp-" + std::to_string(k);
    x.object_id = "box_1";
    x.category = "mug";
    x.intent = k == 0 ? ink::Intent::Hold : ink::Intent::Use;
    x.hand.pose.segment<3>(0) << 0.2, 1.4 + 0.3 * k, 0.1;
    for (int j = 1; j < 16; ++j) x.hand.pose(3 * j + 2) = 0.3;
    x.hand.tsl << 0.06, 0.03, 0.02;
    x.provenance.kind = ink::ProvenanceKind::Synthesised;
    x.review.status = ink::ReviewStatus::Accepted;
    r.add_interaction(x);
  }
  return path;
}

struct Exported {
  std::string dir, repo, out;
  image::ExportReport report;
};

const hand::HandLayer& right_layer() {
  static const ink::OwnedHandLayers layers = ink::hand_layers_from_spec("open");
  return *layers.right;
}

image::ExportOptions small_options() {
  image::ExportOptions o;
  o.frames = 4;
  o.views = 2;
  o.seed = 5;
  o.threads = 2;
  return o;
}

const Exported& exported() {
  static const Exported e = [] {
    Exported x;
    x.dir = oakink::testing::process_temp_dir("image_export");
    x.repo = make_repo(x.dir);
    x.out = x.dir + "/export";
    const auto r = repo::Repository::open(x.repo);
    x.report = image::export_dataset(right_layer(), annotate::grasps_for_simulation(r, 2), {}, x.out, small_options());
    return x;
  }();
  return e;
}

std::vector<image::SampleKey> all_samples(const Exported& e) {
  std::vector<image::SampleKey> keys;
  for (const auto& seq : e.report.sequence_ids)
    for (int f = 0; f < 4; ++f)
      for (int c = 0; c < 2; ++c) keys.push_back({seq + "/2026-12-24-00-00-00", 0, f, c});
  return keys;
}

TEST(ImageExport, PicturesMasksAndDepthAgreeWithTheAnnotations) {
  const Exported& e = exported();
  EXPECT_EQ(e.report.sequences, 2);
  EXPECT_EQ(e.report.samples, 16);
  EXPECT_EQ(e.report.written, 16);
  EXPECT_EQ(e.report.kept, 0);
  EXPECT_GT(e.report.bytes, 0u);
  const image::Dataset data(e.out);
  for (const auto& id : e.report.sequence_ids) {
    const image::SequenceId s = image::SequenceId::parse(id);  // <object>_<intent>_<subject>
    EXPECT_EQ(s.object, "box-1");
    EXPECT_EQ(data.object_category(s.object), "mug");
  }
  const geom::Mesh& mesh = data.object_mesh("box-1");
  geom::AABB box;
  for (int v = 0; v < mesh.num_vertices(); ++v) box.extend(mesh.vertex(v));
  for (const image::SampleKey& k : all_samples(e)) {
    SCOPED_TRACE(k.stem());
    const render::Image colour = render::read_png(data.image_path(k));
    EXPECT_EQ(colour.width, 848);
    EXPECT_EQ(colour.height, 480);
    EXPECT_EQ(colour.channels, 3);
    const std::string rel = k.seq_id() + "/" + k.timestamp() + "/" +
                            annotate::kOakInkCameras[std::size_t(k.camera)] + "_" + std::to_string(k.frame) + ".png";
    const render::Image mask = render::read_png(data.image_root() + "/stream_mask/" + rel);
    const render::DepthMap depth = render::read_depth_mm_png(data.image_root() + "/stream_depth/" + rel);
    ASSERT_EQ(mask.channels, 1);
    const Eigen::Matrix3d K = data.intrinsics(k);
    auto pixel = [&](const Eigen::Vector3d& X, int& u, int& v) {
      const Eigen::Vector3d p = K * X;
      u = int(std::floor(p.x() / p.z()));
      v = int(std::floor(p.y() / p.z()));
      return p.z() > 0 && u >= 0 && v >= 0 && u < 848 && v < 480;
    };
    // Hand vertices: where the mask says hand, the surface seen is not behind the vertex
    // (but at a silhouette's edge, where the pixel centre may see the palm behind a finger),
    // and the visible ones have the depth of the vertex (to the millimetre of the PNG).
    const image::Points V = data.hand_verts(k);
    ASSERT_EQ(V.rows(), right_layer().num_vertices());
    int on_hand = 0, in_image = 0, same_depth = 0, behind = 0;
    for (int i = 0; i < V.rows(); ++i) {
      int u, v;
      if (!pixel(V.row(i).transpose(), u, v)) continue;
      ++in_image;
      if (mask.data[std::size_t(v) * 848 + u] != 255) continue;
      ++on_hand;
      const double z = depth.at(u, v);
      if (z > V(i, 2) + 0.004) ++behind;
      if (std::abs(z - V(i, 2)) < 0.003) ++same_depth;
    }
    ASSERT_GT(in_image, 100);
    EXPECT_GT(on_hand, in_image / 3);
    EXPECT_LT(behind, on_hand / 10);
    EXPECT_GT(same_depth, on_hand / 4);
    // The object under obj_transf (the mesh re-centred on its box, as the toolkit loads it)
    // falls on object or hand pixels.
    const Eigen::Matrix4d T = data.object_transform(k);
    int obj_in = 0, obj_on = 0;
    for (int i = 0; i < mesh.num_vertices(); ++i) {
      const Eigen::Vector3d X = T.topLeftCorner<3, 3>() * (mesh.vertex(i) - box.center()) + T.topRightCorner<3, 1>();
      int u, v;
      if (!pixel(X, u, v)) continue;
      ++obj_in;
      // A vertex on the silhouette's edge may fall a pixel outside: look at the 3 x 3 block.
      bool hit = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, 847), vv = std::clamp(v + dv, 0, 479);
          hit = hit || mask.data[std::size_t(vv) * 848 + uu] != 0;
        }
      obj_on += hit;
    }
    ASSERT_GT(obj_in, 0);
    EXPECT_EQ(obj_on, obj_in);
  }
}

TEST(ImageExport, GeneralInfoGivesTheCameraFrameHandThroughTheLayer) {
  const Exported& e = exported();
  const image::Dataset data(e.out);
  const hand::HandLayer& layer = right_layer();
  for (const image::SampleKey& k : all_samples(e)) {
    SCOPED_TRACE(k.stem());
    const annotate::ImageSampleAnno a = annotate::read_image_anno(data.image_root() + "/anno", k.stem());
    // World-frame pose from the quaternions (w, x, y, z), world-frame translation, shape.
    hand::Pose48 pose;
    for (int j = 0; j < 16; ++j) {
      const Eigen::Quaterniond q(a.hand_pose_quat(j, 0), a.hand_pose_quat(j, 1), a.hand_pose_quat(j, 2), a.hand_pose_quat(j, 3));
      const Eigen::AngleAxisd aa(q);
      pose.segment<3>(3 * j) = aa.angle() * aa.axis();
    }
    Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.num_shape());
    for (int i = 0; i < std::min(10, layer.num_shape()); ++i) shape(i) = a.hand_shape(i);
    hand::HandOutput out = layer.make_output(false);
    layer.forward(pose.data(), shape.data(), a.hand_tsl.data(), out);
    const Eigen::Matrix3d R = a.T_cam_world.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = a.T_cam_world.topRightCorner<3, 1>();
    const hand::Mat21x3 joints_cam = (out.keypoints * R.transpose()).rowwise() + t.transpose();
    EXPECT_LT((joints_cam - a.joints_cam).cwiseAbs().maxCoeff(), 1e-9);
    const hand::RowMatXd verts_cam = (out.verts * R.transpose()).rowwise() + t.transpose();
    EXPECT_LT((verts_cam - a.verts_cam).cwiseAbs().maxCoeff(), 1e-9);
    // The camera-frame annotations are those of the reader.
    EXPECT_LT((data.hand_joints(k) - a.joints_cam).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((data.intrinsics(k) - a.K).cwiseAbs().maxCoeff(), 1e-12);
    // The reader's general_info, and its pose in the camera frame: the same hand about its
    // root as the camera-frame joints.
    const image::GeneralInfo g = data.general_info(k);
    EXPECT_EQ(g.hand_pose_quat, a.hand_pose_quat);
    EXPECT_EQ(g.T_cam_world, a.T_cam_world);
    const auto pc = g.pose_camera();
    layer.forward(pc.data(), shape.data(), nullptr, out);
    const hand::Mat21x3 rel = out.keypoints.rowwise() - out.keypoints.row(0);
    const hand::Mat21x3 rel_truth = a.joints_cam.rowwise() - a.joints_cam.row(0);
    EXPECT_LT((rel - rel_truth).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// The release's general_info holds torch tensors: the same sample pickled that way (by
// python3-torch) reads the same.
TEST(ImageExport, GeneralInfoOfTorchTensorsReadsAsTheNumpyOne) {
  const Exported& e = exported();
  const std::string copy = oakink::testing::temp_dir() + "/torch";
  fs::copy(e.out, copy, fs::copy_options::recursive);
  const image::Dataset data(copy);
  const image::SampleKey k = all_samples(e)[2];
  const image::GeneralInfo numpy = data.general_info(k);
  const std::string pkl = data.image_root() + "/anno/general_info/" + k.stem() + ".pkl";
  const std::string cmd = "/usr/bin/python3 -c \"import pickle, torch, sys; p = sys.argv[1]; d = pickle.load(open(p, 'rb')); "
                          "t = lambda x: torch.from_numpy(x).float() if x.shape == (16, 4) else torch.from_numpy(x); "
                          "d['hand_anno'] = {k: t(v) for k, v in d['hand_anno'].items()}; "
                          "d.update({k: t(d[k]) for k in ('cam_extr', 'cam_intr', 'obj_anno')}); "
                          "pickle.dump(d, open(p, 'wb'))\" " + pkl + " 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "python3-torch is needed to write a torch general_info";
  ASSERT_NE(oakink::testing::read_text(pkl).find("_rebuild_tensor_v2"), std::string::npos);
  const image::GeneralInfo torch = data.general_info(k);
  EXPECT_LT((torch.hand_pose_quat - numpy.hand_pose_quat).cwiseAbs().maxCoeff(), 1e-7);  // float32 there
  EXPECT_EQ(torch.hand_shape, numpy.hand_shape);
  EXPECT_EQ(torch.T_cam_world, numpy.T_cam_world);
  EXPECT_EQ(torch.T_world_object, numpy.T_world_object);
}

TEST(ImageExport, AResumedExportRedoesOnlyWhatIsMissingByteForByte) {
  const Exported& e = exported();
  const std::string copy = oakink::testing::temp_dir() + "/resumed";
  fs::copy(e.out, copy, fs::copy_options::recursive);
  const image::SampleKey k = all_samples(e)[5];
  const image::Dataset data(copy);
  const std::string img = data.image_path(k);
  const std::string before = oakink::testing::read_text(img);
  fs::remove(img);
  fs::remove(data.image_root() + "/anno_json/" + k.stem() + ".json");
  const auto r = repo::Repository::open(e.repo);
  image::ExportOptions o = small_options();
  o.threads = 1;  // another thread count: the same bytes
  const image::ExportReport rep = image::export_dataset(right_layer(), annotate::grasps_for_simulation(r, 2), {}, copy, o);
  EXPECT_EQ(rep.written, 1);
  EXPECT_EQ(rep.kept, 15);
  EXPECT_EQ(oakink::testing::read_text(img), before);
  EXPECT_TRUE(fs::exists(data.image_root() + "/anno_json/" + k.stem() + ".json"));
}

TEST(ImageExport, BadOptionsAreRefused) {
  const Exported& e = exported();
  const auto r = repo::Repository::open(e.repo);
  const auto grasps = annotate::grasps_for_simulation(r, 1);
  const std::string out = oakink::testing::temp_dir() + "/refused";
  for (const auto& [views, frames] : std::vector<std::pair<int, int>>{{0, 4}, {5, 4}, {2, 2}}) {
    image::ExportOptions o = small_options();
    o.views = views;
    o.frames = frames;
    EXPECT_THROW(image::export_dataset(right_layer(), grasps, {}, out, o), InvalidInputError);
  }
  const ink::OwnedHandLayers left = ink::hand_layers_from_spec("open");
  EXPECT_THROW(image::export_dataset(*left.left, grasps, {}, out, small_options()), InvalidInputError);
  EXPECT_FALSE(fs::exists(out));
}

// The command line: export, split, and the evaluator fed the truth itself (as an annotation
// folder and as an .npz) scores zero; an .npz of the wrong shape is one sentence.
TEST(ImageExport, ExportSplitAndBenchEndToEnd) {
  const Exported& e = exported();
  const std::string out = oakink::testing::temp_dir() + "/cli";
  auto run = run_oakink("image export --repo " + e.repo + " --out " + out +
                        " --sequences 2 --frames 4 --views 2 --seed 5 --no-progress --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const json rep = json::parse(run.out);
  EXPECT_EQ(rep["samples"], 16);
  EXPECT_GT(rep["images_per_second"].get<double>(), 0);
  // The same pictures as the library's export with the same options.
  const image::SampleKey k = all_samples(e)[3];
  EXPECT_EQ(oakink::testing::read_text(image::Dataset(out).image_path(k)),
            oakink::testing::read_text(image::Dataset(e.out).image_path(k)));
  run = run_oakink("image split --data " + out + " --protocol SP0");
  ASSERT_EQ(run.code, 0) << run.err;
  // The picture of 3 samples: two columns of half-size frames, the joints drawn in green.
  run = run_oakink("image show " + out + " --out " + out + "/sheet.png --samples 3");
  ASSERT_EQ(run.code, 0) << run.err;
  const render::Image sheet = render::read_png(out + "/sheet.png", 3);
  EXPECT_EQ(sheet.width, 848);
  EXPECT_EQ(sheet.height, 480);
  int green = 0, white = 0;
  for (int v = 0; v < sheet.height; ++v)
    for (int u = 0; u < sheet.width; ++u) {
      const std::uint8_t* p = sheet.pixel(u, v);
      green += p[1] > 150 && p[0] < 80 && p[2] < 120;
      white += p[0] > 250 && p[1] > 250 && p[2] > 250;
    }
  EXPECT_GT(green, 50);  // the skeletons
  EXPECT_GT(white, 50);  // the hand outlines and captions
  run = run_oakink("bench hmr --data " + out + " --split SP0 --pred " + out + "/image --json --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  const json s = json::parse(run.out);
  EXPECT_NEAR(s["mpjpe_mm"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(s["mpvpe_mm"].get<double>(), 0.0, 1e-9);
  // The truth as an .npz in the order of the test list.
  const image::Dataset data(out);
  const auto test = data.split("SP0", "test");
  std::vector<double> joints;
  for (const auto& t : test) {
    const image::Joints21 j = data.hand_joints(t);
    joints.insert(joints.end(), j.data(), j.data() + 63);
  }
  const std::string npz = out + "/pred.npz";
  write_npz(npz, {{"joints", {{std::int64_t(test.size()), 21, 3}, joints}}});
  run = run_oakink("bench hmr --data " + out + " --split SP0 --pred " + npz + " --json --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NEAR(json::parse(run.out)["mpjpe_mm"].get<double>(), 0.0, 1e-9);
  // One row short.
  joints.resize(joints.size() - 63);
  write_npz(npz, {{"joints", {{std::int64_t(test.size()) - 1, 21, 3}, joints}}});
  run = run_oakink("bench hmr --data " + out + " --split SP0 --pred " + npz + " --no-progress");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("\"joints\" has shape (" + std::to_string(test.size() - 1) + ", 21, 3)"), std::string::npos)
      << run.err;
}

// A handover: one recording with two hands in every picture (the giver's mask 255, the
// receiver's 192), an annotation per hand (sbj_flag 0 / 1) under seq id
// <object>_0004_<giver>_<receiver>. The giver holds the object rigidly at the start, the
// receiver at the end, each as its grasp in the repository says; the giver has let go and
// left by then. The lab inputs fit back (annotate fit --capture, one folder per hand) and
// score as predictions of both hands.
TEST(ImageExport, AHandoverHasTwoHandsAndAnAnnotationPerHand) {
  const std::string dir = oakink::testing::temp_dir();
  auto r = repo::Repository::open(dir + "/repo", repo::OpenMode::Create);
  r.add_object(repo_testing::box_object("box-h", "mug"));
  const hand::HandLayer& layer = right_layer();
  ink::Interaction give;
  give.id = "box-h/give";
  give.object_id = "box-h";
  give.category = "mug";
  give.intent = ink::Intent::HandOut;
  give.hand.pose.segment<3>(0) << 0.2, 1.4, 0.1;
  for (int j = 1; j < 16; ++j) give.hand.pose(3 * j + 2) = 0.3;
  give.hand.tsl << 0.06, 0.03, 0.02;
  give.provenance.kind = ink::ProvenanceKind::Synthesised;
  // The receiver: the same grasp turned half-way about the object's vertical axis.
  ink::Interaction receive = give;
  receive.id = "box-h/receive";
  receive.intent = ink::Intent::Receive;
  Eigen::Matrix4d half = Eigen::Matrix4d::Identity();
  half.topLeftCorner<3, 3>() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  hand::Pose48 pose;
  Eigen::Vector3d tsl;
  annotate::hand_to_world(layer, half, give.hand.pose, Eigen::VectorXd::Zero(layer.num_shape()), give.hand.tsl, pose, tsl);
  receive.hand.pose = pose;
  receive.hand.tsl = tsl;
  r.add_interaction(give);
  r.add_interaction(receive);
  r.add_handover_pair({give.id, receive.id});
  const auto handovers = annotate::handovers_for_simulation(r, 5);
  ASSERT_EQ(handovers.size(), 1u);
  EXPECT_EQ(handovers[0].giver.interaction_id, give.id);
  EXPECT_EQ(handovers[0].receiver.interaction_id, receive.id);
  // The halves of a handover are not single grasps.
  EXPECT_THROW(annotate::grasps_for_simulation(r, 5), InvalidInputError);

  image::ExportOptions o = small_options();
  o.capture = true;
  const std::string out = dir + "/export";
  const image::ExportReport rep = image::export_dataset(layer, {}, handovers, out, o);
  EXPECT_EQ(rep.sequences, 1);
  EXPECT_EQ(rep.handovers, 1);
  EXPECT_EQ(rep.samples, 8);       // 4 frames x 2 views
  EXPECT_EQ(rep.annotations, 16);  // two hands each
  const image::SequenceId id = image::SequenceId::parse(rep.sequence_ids.at(0));
  EXPECT_EQ(id.object, "box-h");
  EXPECT_EQ(id.intent_code, "0004");
  EXPECT_FALSE(id.receiver.empty());
  EXPECT_NE(id.subject, id.receiver);

  const image::Dataset data(out);
  EXPECT_EQ(data.samples().size(), 16u);
  const geom::Mesh& mesh = data.object_mesh("box-h");
  geom::AABB box;
  for (int v = 0; v < mesh.num_vertices(); ++v) box.extend(mesh.vertex(v));
  // A hand's vertices in the object's frame (the mesh frame, through obj_transf).
  auto in_object = [&](const image::SampleKey& k) {
    const Eigen::Matrix4d T = data.object_transform(k);  // of the box-centred mesh
    const image::Points V = data.hand_verts(k);
    return image::Points(((V.rowwise() - T.topRightCorner<3, 1>().transpose()) * T.topLeftCorner<3, 3>()).rowwise() +
                         box.center().transpose());
  };
  auto grasp_verts = [&](const ink::Interaction& x) {
    return annotate::world_vertices(layer, x.hand.pose, Eigen::VectorXd::Zero(layer.num_shape()), x.hand.tsl);
  };
  const std::string seq_ts = rep.sequence_ids[0] + "/2026-12-24-00-00-00";
  int checked[2] = {0, 0};  // views where a hand's mask values were checked
  for (int c = 0; c < 2; ++c) {
    SCOPED_TRACE(c);
    // The giver holds it as its grasp says at the start; the receiver at the end.
    EXPECT_LT((in_object({seq_ts, 0, 0, c}) - grasp_verts(give)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((in_object({seq_ts, 1, 3, c}) - grasp_verts(receive)).cwiseAbs().maxCoeff(), 1e-9);
    // By then the giver has let go and withdrawn: every vertex 5 cm or more from the box.
    const image::Points gone = in_object({seq_ts, 0, 3, c});
    double nearest = 1e9;
    for (int i = 0; i < gone.rows(); ++i) {
      const Eigen::Vector3d p = gone.row(i).transpose();
      nearest = std::min(nearest, (p - p.cwiseMax(box.min).cwiseMin(box.max)).norm());
    }
    EXPECT_GT(nearest, 0.05);
    // Both hands are in the mask with their own values where the receiver is near: each
    // hand's visible vertices fall mostly on its own value.
    for (int f : {1, 2}) {
      const std::string rel = seq_ts + "/" + annotate::kOakInkCameras[std::size_t(c)] + "_" + std::to_string(f) + ".png";
      const render::Image mask = render::read_png(data.image_root() + "/stream_mask/" + rel);
      for (int flag : {0, 1}) {
        const image::SampleKey k{seq_ts, flag, f, c};
        const image::Points V = data.hand_verts(k);
        const Eigen::Matrix3d K = data.intrinsics(k);
        int in_image = 0, own = 0;
        for (int i = 0; i < V.rows(); ++i) {
          const Eigen::Vector3d p = K * V.row(i).transpose();
          const int u = int(std::floor(p.x() / p.z())), v = int(std::floor(p.y() / p.z()));
          if (u < 0 || v < 0 || u >= 848 || v >= 480) continue;
          ++in_image;
          own += mask.data[std::size_t(v) * 848 + u] == (flag == 0 ? 255 : 192);
        }
        if (in_image > 100) {
          EXPECT_GT(own, in_image / 3) << "frame " << f << " sbj_flag " << flag;
          ++checked[flag];
        }
      }
    }
  }
  EXPECT_GT(checked[0], 0);
  EXPECT_GT(checked[1], 0);
  // A resumed export redoes a picture whose receiver annotation is missing, and only that.
  const image::SampleKey lost{seq_ts, 1, 2, 1};
  fs::remove(data.image_root() + "/anno_json/" + lost.stem() + ".json");
  o.capture = false;
  const image::ExportReport again = image::export_dataset(layer, {}, handovers, out, o);
  EXPECT_EQ(again.written, 1);
  EXPECT_EQ(again.kept, 7);
  // The lab inputs: a folder per hand, the fit writes each hand's samples, and they score.
  const auto entries = annotate::simulated_sequences(out + "/capture");
  ASSERT_TRUE(entries.has_value());
  ASSERT_EQ(entries->size(), 2u);
  EXPECT_EQ((*entries)[0].seq_id, rep.sequence_ids[0]);
  EXPECT_EQ((*entries)[1].seq_id, rep.sequence_ids[0]);
  EXPECT_EQ((*entries)[0].sbj_flag, 0);
  EXPECT_EQ((*entries)[1].sbj_flag, 1);
  EXPECT_NE((*entries)[0].folder, (*entries)[1].folder);
  auto run = run_oakink("annotate fit --capture " + out + "/capture --timestamp 2026-12-24-00-00-00 --out " + dir +
                        "/fit --no-progress --threads 2");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(fs::exists(dir + "/fit/" + (*entries)[1].folder + "/oakink_image/anno/hand_j/" +
                         image::SampleKey{seq_ts, 1, 0, 0}.stem() + ".pkl"));
  run = run_oakink("image split --data " + out + " --protocol SP0 --seed 3");
  ASSERT_EQ(run.code, 0) << run.err;
  run = run_oakink("bench hmr --data " + out + " --split SP0 --pred " + dir + "/fit --json --no-progress");
  ASSERT_EQ(run.code, 0) << run.err;
  const json s = json::parse(run.out);
  EXPECT_GT(s["mpjpe_mm"].get<double>(), 0.0);
  EXPECT_LT(s["mpjpe_mm"].get<double>(), 30.0);
}

// Animating a handover of two different objects is refused.
TEST(ImageExport, AHandoverOfTwoObjectsIsRefused) {
  annotate::SimHandover h;
  h.giver.object_id = "a";
  h.receiver.object_id = "b";
  h.giver.object = repo_testing::labelled_box();
  h.receiver.object = h.giver.object;
  EXPECT_THROW(annotate::animate_handover(right_layer(), h, annotate::SimulateOptions{}, 1), InvalidInputError);
}

}  // namespace
