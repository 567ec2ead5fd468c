// The generation networks' training set from a repository (pipeline/gen_data.hpp) and the
// `oakink gen train` command on it: which grasps are kept, the split, a resumed run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "oakink/core/errors.hpp"
#include "testing/npy_fixtures.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/pipeline/gen_data.hpp"
#include "oakink/pipeline/gen_fit.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"
#include "tink_testing.hpp"

namespace oakink::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Objects g1, g2, g4 fall in the train split, g3 in val (md5 law; checked below).
// Per object two right-hand grasps (use, hold), plus one of each kind that is left out or
// kept only on request: a transfer onto g2, a rejected grasp on g1, a left hand on g4, a
// receive on g3.
std::string build(const std::string& dir) {
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  const char* ids[] = {"g1", "g2", "g3", "g4"};
  for (int i = 0; i < 4; ++i) r.add_object(tink_testing::ellipsoid(ids[i], 0.03 + 0.003 * i, 0.035, 0.05));
  int n = 0;
  auto add = [&](const std::string& object, ink::Intent intent, ink::ProvenanceKind kind, hand::Side side) {
    ink::Interaction x;
    x.id = "x" + std::to_string(n++);
    x.category = tink_testing::kCategory;
    x.object_id = object;
    x.intent = intent;
    x.hand.side = side;
    x.hand.pose(3 + n % 40) = 0.2;  // distinct poses
    x.hand.tsl = Eigen::Vector3d(0.06, -0.01 * (n % 3), 0.02);
    x.provenance.kind = kind;
    if (kind == ink::ProvenanceKind::Transferred) x.provenance.source_interaction = "x0";
    return r.add_interaction(x);
  };
  for (const char* o : ids) {
    add(o, ink::Intent::Use, ink::ProvenanceKind::Synthesised, hand::Side::Right);
    add(o, ink::Intent::Hold, ink::ProvenanceKind::Synthesised, hand::Side::Right);
  }
  add("g2", ink::Intent::LiftUp, ink::ProvenanceKind::Transferred, hand::Side::Right);
  const std::string rejected = add("g1", ink::Intent::HandOut, ink::ProvenanceKind::Synthesised, hand::Side::Right);
  ink::Review rev;
  rev.status = ink::ReviewStatus::Rejected;
  rev.reviewer = "ann";
  r.set_review(rejected, rev);
  add("g4", ink::Intent::Hold, ink::ProvenanceKind::Synthesised, hand::Side::Left);
  add("g3", ink::Intent::Receive, ink::ProvenanceKind::Synthesised, hand::Side::Right);
  return dir;
}

TEST(GenData, KeepsTheRightHandGraspsOfTheCategory) {
  ASSERT_EQ(gen::object_split("g1"), gen::Split::Train);
  ASSERT_EQ(gen::object_split("g2"), gen::Split::Train);
  ASSERT_EQ(gen::object_split("g3"), gen::Split::Val);
  ASSERT_EQ(gen::object_split("g4"), gen::Split::Train);
  const std::string dir = build(oakink::testing::temp_dir() + "/repo");
  const auto r = repo::Repository::open(dir);
  GenDataOptions o;
  o.category = "can";
  const GenDataInputs in = gen_dataset_inputs(r, o);
  EXPECT_EQ(in.grasps.size(), 10u);
  EXPECT_EQ(in.source, 9);
  EXPECT_EQ(in.transferred, 1);
  EXPECT_EQ(in.mirrored, 1);  // the left hand on g4
  EXPECT_EQ(in.skipped_rejected, 1);
  EXPECT_EQ(in.skipped_left, 0);
  EXPECT_EQ(in.skipped_receive, 1);
  ASSERT_EQ(in.objects.size(), 5u);
  EXPECT_EQ(in.objects[0].id, "g1");  // id order
  // The left grasp: the right hand's mirror grasp on g4's mirror image, on g4's side of the split.
  EXPECT_EQ(in.objects[4].id, "g4~mirrored");
  EXPECT_EQ(in.objects[4].split_key, "g4");
  {
    const auto all = r.find_interactions({});
    const ink::Interaction* left = nullptr;
    for (const auto& x : all)
      if (x.hand.side == hand::Side::Left) left = &x;
    ASSERT_NE(left, nullptr);
    const gen::DatasetGrasp* g = nullptr;
    for (const auto& d : in.grasps)
      if (d.id == left->id) g = &d;
    ASSERT_NE(g, nullptr);
    EXPECT_EQ(g->object, 4);
    const hand::HandModel right = hand::open_hand(), left_model = hand::mirror_model(right);
    const hand::HandLayer rl(right), ll(left_model);
    hand::HandOutput ro = rl.make_output(), lo = ll.make_output();
    const Eigen::VectorXd shape = left->hand.shape;
    ll.forward(left->hand.pose, shape, left->hand.tsl, lo);
    rl.forward(g->pose, shape, g->transl, ro);
    geom::MatX3d mirrored = lo.verts;
    mirrored.col(0) *= -1;
    EXPECT_LE((ro.verts - mirrored).cwiseAbs().maxCoeff(), 1e-9);
    const geom::Mesh& original = r.load_object("g4").mesh;
    EXPECT_LE((in.objects[4].mesh.V.col(0) + original.V.col(0)).cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_GT(in.objects[0].mesh.num_vertices(), 0);
  for (const auto& g : in.grasps) {
    EXPECT_GE(g.intent, 0);
    EXPECT_LT(g.intent, gen::kNumIntents);
    EXPECT_FALSE(g.id.empty());
  }
  EXPECT_NE(in.summary().find("1 rejected"), std::string::npos) << in.summary();

  o.transferred = false;
  o.include_rejected = true;
  o.mirror_left = false;
  const GenDataInputs src = gen_dataset_inputs(r, o);
  EXPECT_EQ(src.grasps.size(), 9u);  // 8 right-hand source + the rejected one, no transfer, no left hand
  EXPECT_EQ(src.skipped_left, 1);
  EXPECT_EQ(src.transferred, 0);
  EXPECT_EQ(src.skipped_transferred, 1);

  o.category = "mug";
  try {
    gen_dataset_inputs(r, o);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no grasp of category 'mug'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(gen_intent_index(ink::Intent::HandOut), 3);
  EXPECT_EQ(gen_intent_index(ink::Intent::Receive), -1);
  for (ink::Intent i : {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut})
    EXPECT_EQ(gen_intent(gen_intent_index(i)), i);
  EXPECT_THROW(gen_intent(4), InvalidInputError);
  // What generated grasps stand for (gen_fit.hpp), and their hands.
  EXPECT_EQ(generated_intent(gen::Variant::GraspGen), ink::Intent::Hold);
  EXPECT_EQ(generated_intent(gen::Variant::IntGen, 0), ink::Intent::Use);
  EXPECT_EQ(generated_intent(gen::Variant::HoverGen, -1), ink::Intent::Receive);
  gen::GeneratedGrasp g;
  g.pose[5] = 0.3;
  g.shape = Eigen::VectorXd::LinSpaced(10, 0.1, 1.0);
  g.tsl = Eigen::Vector3d(0.1, 0.2, 0.3);
  const ink::HandParams h = generated_hand(g, hand::Side::Left);
  EXPECT_EQ(h.side, hand::Side::Left);
  EXPECT_EQ(h.pose, g.pose);
  EXPECT_EQ(Eigen::VectorXd(h.shape), g.shape);
  EXPECT_EQ(h.tsl, g.tsl);
}

TEST(GenCli, TrainsOneEpochThenResumesToTwo) {
  const std::string dir = build(oakink::testing::temp_dir() + "/repo");
  const std::string args = "gen train --repo " + dir + " --category can --batch 2 --points 512 --json";
  const auto one = oakink::testing::run_oakink(args + " --epochs 1");
  ASSERT_EQ(one.code, 0) << one.err;
  const json j1 = json::parse(one.out);
  EXPECT_EQ(j1["grasps"], 10);
  EXPECT_EQ(j1["train_grasps"], 8);  // g1, g2 (with the transfer), g4 and its mirrored left hand
  EXPECT_EQ(j1["val_grasps"], 2);    // g3
  EXPECT_EQ(j1["epochs_done"], 1);
  EXPECT_EQ(j1["resumed_from_epoch"], 0);
  EXPECT_EQ(j1["steps_done"], 4);  // floor(8 / 2), drop_last
  ASSERT_EQ(j1["history"].size(), 1u);
  EXPECT_TRUE(j1["history"][0]["coarse_train_total"].get<double>() > 0);
  const std::string ckpt = j1["checkpoint"];
  EXPECT_EQ(fs::path(ckpt), fs::path(dir) / "models" / "gen" / "can-graspgen.ckpt");
  EXPECT_TRUE(fs::exists(ckpt));

  const auto two = oakink::testing::run_oakink(args + " --epochs 2");
  ASSERT_EQ(two.code, 0) << two.err;
  const json j2 = json::parse(two.out);
  EXPECT_EQ(j2["resumed_from_epoch"], 1);
  EXPECT_EQ(j2["epochs_done"], 2);
  EXPECT_EQ(j2["steps_done"], 8);
  EXPECT_EQ(j2["train_digest"], j1["train_digest"]);
  ASSERT_EQ(j2["history"].size(), 2u);
  EXPECT_EQ(j2["history"][0]["coarse_train_total"], j1["history"][0]["coarse_train_total"]);
  fs::remove(ckpt);

  // HoverGen trains on handover pairs; this repository has a receive grasp but no pair.
  const auto bad = oakink::testing::run_oakink("gen train --repo " + dir + " --category can --task hovergen");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("no handover pair of category 'can' to train HoverGen on (it has none)"), std::string::npos)
      << bad.err;
  // --perturb: RefineNet's training perturbation, recorded with the run in the model folder.
  const auto pert = oakink::testing::run_oakink(args + " --epochs 1 --perturb 0.05,0.1,0.3 --out " + dir + "/p --checkpoint " +
                                                dir + "/p.ckpt");
  ASSERT_EQ(pert.code, 0) << pert.err;
  const json pj = json::parse(oakink::testing::read_text(dir + "/p/model.json"));
  EXPECT_EQ(pj["training"]["signature"]["perturbation"], json::array({0.05, 0.1, 0.3})) << pj["training"].dump();
  const auto neg = oakink::testing::run_oakink(args + " --epochs 1 --perturb=-0.01,0,0");
  EXPECT_EQ(neg.code, 1);
  EXPECT_NE(neg.err.find("--perturb takes three standard deviations >= 0"), std::string::npos) << neg.err;
  const auto big = oakink::testing::run_oakink("gen train --repo " + dir + " --category can --batch 9 --epochs 1");
  EXPECT_EQ(big.code, 1);
  EXPECT_NE(big.err.find("--batch 9 is more than the 8 grasps of the train split"), std::string::npos) << big.err;
  const auto none = oakink::testing::run_oakink("gen train --repo " + dir + " --category mug --epochs 1");
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("no grasp of category 'mug'"), std::string::npos) << none.err;
}

// --bps: a user's basis file (GrabNet's bps.npz layout: key basis, 4096 x 3) is the one the
// model is trained with and keeps.
TEST(GenCli, TrainsWithAGivenBasisFile) {
  const std::string dir = build(oakink::testing::temp_dir() + "/repo");
  const geom::MatX3d basis = gen::generate_bps_basis(5, gen::kBpsSize, 0.15);
  std::vector<float> values;
  for (Eigen::Index r = 0; r < basis.rows(); ++r)
    for (int c = 0; c < 3; ++c) values.push_back(float(basis(r, c)));
  oakink::test::Bytes data;
  oakink::test::append_values(data, values);
  const auto npy = oakink::test::npy(oakink::test::header("<f4", "(4096, 3)"), data);
  oakink::test::write_file(dir + "/bps.npz", oakink::test::zip_stored({{"basis.npy", npy}}));
  const auto run = oakink::testing::run_oakink("gen train --repo " + dir + " --category can --batch 2 --points 256 "
                                               "--epochs 1 --json --bps " + dir + "/bps.npz --out " + dir + "/m");
  ASSERT_EQ(run.code, 0) << run.err;
  const geom::MatX3d as_read = gen::load_bps_basis(dir + "/bps.npz");
  const json info = json::parse(oakink::testing::read_text(dir + "/m/model.json"));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(gen::bps_fingerprint(as_read)));
  EXPECT_EQ(info["bps"]["fingerprint"], hex);
  EXPECT_NE(gen::bps_fingerprint(as_read), gen::bps_fingerprint(gen::default_bps_basis()));
  const auto bad = oakink::testing::run_oakink("gen train --repo " + dir + " --category can --batch 2 --epochs 1 --bps " +
                                               dir + "/absent.npz");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("absent.npz"), std::string::npos) << bad.err;
}

// --keep-best: the model folder is the epoch with the lowest validation loss (coarse + refine).
TEST(GenCli, KeepBestWritesTheLowestValidationEpoch) {
  const std::string dir = build(oakink::testing::temp_dir() + "/repo");
  const auto run = oakink::testing::run_oakink("gen train --repo " + dir +
                                               " --category can --batch 2 --points 256 --epochs 4 --keep-best --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const json j = json::parse(run.out);
  int best = 0;
  double lowest = 1e300;
  for (const json& e : j["history"]) {
    const double v = e["coarse_val_total"].get<double>() + e["refine_val_total"].get<double>();
    if (v < lowest) lowest = v, best = e["epoch"].get<int>();
  }
  // The fixture must have its best epoch before the last, or keeping the last would pass too.
  ASSERT_LT(best, 4) << "every epoch improved: the test cannot tell --keep-best from the last epoch";
  EXPECT_EQ(j["model_epoch"], best);
  const json info = json::parse(oakink::testing::read_text(j["model_dir"].get<std::string>() + "/model.json"));
  EXPECT_EQ(info["training"]["epochs"], best);
  EXPECT_NEAR(info["val_losses"]["coarse"]["total"].get<double>() + info["val_losses"]["refine"]["total"].get<double>(),
              lowest, 1e-9 * lowest);
}

// A trained model folder: sampling on a mesh (JSON that `metrics grasp` reads back to the same
// numbers, files, pictures, determinism by seed) and the evaluation on the repository.
TEST(GenCli, TrainedModelSamplesAndEvaluates) {
  const std::string dir = build(oakink::testing::temp_dir() + "/repo");
  const std::string model = dir + "/m";
  const auto train = oakink::testing::run_oakink("gen train --repo " + dir +
                                                 " --category can --batch 2 --points 512 --epochs 1 --json --out " + model);
  ASSERT_EQ(train.code, 0) << train.err;
  EXPECT_EQ(json::parse(train.out)["model_dir"], model);
  const json info = json::parse(oakink::testing::read_text(model + "/model.json"));
  EXPECT_EQ(info["task"], "graspgen");
  EXPECT_EQ(info["data"]["category"], "can");
  EXPECT_EQ(info["data"]["train"]["grasps"], 8);
  EXPECT_EQ(info["training"]["epochs"], 1);

  const std::string mesh = dir + "/meshes/g3.ply";
  ASSERT_TRUE(fs::exists(mesh));
  const std::string sample = "gen sample --model " + model + " --object " + mesh + " -n 3 --seed 1 --no-sim --json";
  const auto s1 = oakink::testing::run_oakink(sample + " --out " + dir + "/s --render " + dir + "/s.png");
  ASSERT_EQ(s1.code, 0) << s1.err;
  const json grasps = json::parse(s1.out);
  ASSERT_EQ(grasps.size(), 3u);
  for (const json& g : grasps) {
    EXPECT_EQ(g["pose"].size(), 48u);
    EXPECT_EQ(g["shape"].size(), 10u);
    EXPECT_EQ(g["tsl"].size(), 3u);
    EXPECT_EQ(g["provenance"]["kind"], "generated");
    EXPECT_TRUE(g["metrics"].contains("penetration_depth_cm"));
    EXPECT_TRUE(g["metrics"]["sim_displacement_cm"].is_null());  // --no-sim
  }
  EXPECT_TRUE(fs::exists(dir + "/s/grasps.json"));
  EXPECT_TRUE(fs::exists(dir + "/s/hand_2.ply"));
  EXPECT_TRUE(fs::exists(dir + "/s.png"));
  const auto s2 = oakink::testing::run_oakink(sample);
  ASSERT_EQ(s2.code, 0) << s2.err;
  EXPECT_EQ(json::parse(s2.out), grasps);  // same seed, same grasps
  const auto s3 = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh +
                                              " -n 3 --seed 2 --no-metrics --json");
  ASSERT_EQ(s3.code, 0) << s3.err;
  EXPECT_NE(json::parse(s3.out)[0]["pose"], grasps[0]["pose"]);
  // `metrics grasp` reads the sampled parameters as they are and measures the same hands.
  const auto m = oakink::testing::run_oakink("metrics grasp --object " + mesh + " --params " + dir +
                                             "/s/grasps.json --no-sim --json");
  ASSERT_EQ(m.code, 0) << m.err;
  const json mj = json::parse(m.out);
  ASSERT_EQ(mj.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(mj[i]["penetration_depth_cm"].get<double>(), grasps[i]["metrics"]["penetration_depth_cm"].get<double>(), 1e-9);
    EXPECT_NEAR(mj[i]["min_distance_cm"].get<double>(), grasps[i]["metrics"]["min_distance_cm"].get<double>(), 1e-9);
  }
  const auto intent = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh + " --intent use");
  EXPECT_EQ(intent.code, 1);
  EXPECT_NE(intent.err.find("takes no intent"), std::string::npos) << intent.err;

  // Sampled on a repository object and stored with provenance generated; a rerun adds
  // nothing; training leaves them out.
  const std::string store = "gen sample --model " + model + " --repo " + dir + " --object-id g3 -n 2 --seed 4 --no-sim --store";
  const auto st = oakink::testing::run_oakink(store);
  ASSERT_EQ(st.code, 0) << st.err;
  EXPECT_NE(st.out.find("stored 2 generated grasps"), std::string::npos) << st.out;
  {
    const auto r = repo::Repository::open(dir);
    repo::InteractionQuery q;
    q.provenance = "generated";
    const auto stored = r.find_interactions(q);
    ASSERT_EQ(stored.size(), 2u);
    EXPECT_EQ(stored[0].object_id, "g3");
    EXPECT_EQ(stored[0].intent, ink::Intent::Hold);  // GraspGen's grasps take no intent
    EXPECT_EQ(stored[0].provenance.settings["task"], "GraspGen");
    EXPECT_EQ(stored[0].provenance.settings["seed"], 4);
    EXPECT_EQ(stored[1].provenance.settings["sample"], 1);
    ASSERT_TRUE(stored[0].quality.has_value());
    EXPECT_NE(stored[0].quality->find("penetration_depth"), nullptr);
    GenDataOptions o;
    o.category = "can";
    EXPECT_EQ(gen_dataset_inputs(r, o).skipped_generated, 2);
  }
  const auto again = oakink::testing::run_oakink(store);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("stored 0 generated grasps in the repository (2 were there already)"), std::string::npos)
      << again.out;
  const auto no_object = oakink::testing::run_oakink("gen sample --model " + model + " --store --object " + mesh);
  EXPECT_EQ(no_object.code, 1);
  EXPECT_NE(no_object.err.find("--store needs the repository object"), std::string::npos) << no_object.err;
  const auto both = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh + " --object-id g3");
  EXPECT_EQ(both.code, 1);
  EXPECT_NE(both.err.find("either as a mesh"), std::string::npos) << both.err;

  // The test-time fit on a repository object (its Oak parts give the targets): the grasps
  // come back in contact.
  const auto fit = oakink::testing::run_oakink("gen sample --model " + model + " --repo " + dir +
                                               " --object-id g3 -n 2 --fit-iters 20 --no-sim --json");
  ASSERT_EQ(fit.code, 0) << fit.err;
  for (const json& g : json::parse(fit.out)) {
    EXPECT_EQ(g["provenance"]["fit_iterations"], 20);
    EXPECT_LT(g["metrics"]["min_distance_cm"].get<double>(), 0.5);
  }
  // A mesh file: the whole surface is the part to hold.
  const auto fit_mesh = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh +
                                                    " -n 2 --fit-iters 20 --no-sim --json");
  ASSERT_EQ(fit_mesh.code, 0) << fit_mesh.err;
  for (const json& g : json::parse(fit_mesh.out)) EXPECT_LT(g["metrics"]["min_distance_cm"].get<double>(), 0.5);

  // Evaluation on the val split (g3): the generated row, the repository's two grasps on g3
  // (use, hold; the receive left out), the paper's rows.
  const auto e = oakink::testing::run_oakink("gen eval --model " + model + " --repo " + dir +
                                             " --split val --samples-per-object 2 --no-sim --json --out " + dir + "/e");
  ASSERT_EQ(e.code, 0) << e.err;
  const json ej = json::parse(e.out);
  EXPECT_EQ(ej["objects"], json::array({"g3"}));
  ASSERT_GE(ej["rows"].size(), 4u);
  EXPECT_EQ(ej["rows"][0]["kind"], "generated");
  EXPECT_EQ(ej["rows"][0]["grasps"], 2);
  EXPECT_EQ(ej["rows"][1]["kind"], "repository");
  EXPECT_EQ(ej["rows"][1]["grasps"], 2);
  EXPECT_EQ(ej["rows"][2]["kind"], "paper");
  EXPECT_DOUBLE_EQ(ej["rows"][2]["penetration_depth_cm"].get<double>(), 0.67);
  EXPECT_TRUE(fs::exists(dir + "/e/eval.md"));
  EXPECT_TRUE(fs::exists(dir + "/e/eval.png"));
  const auto ef = oakink::testing::run_oakink("gen eval --model " + model + " --repo " + dir +
                                              " --split val --samples-per-object 2 --fit-iters 10 --no-sim --json");
  ASSERT_EQ(ef.code, 0) << ef.err;
  const json efj = json::parse(ef.out);
  EXPECT_EQ(efj["rows"][1]["kind"], "generated+fit");
  EXPECT_EQ(efj["rows"][1]["grasps"], 2);
  EXPECT_EQ(efj["rows"][1]["contact_ratio"], 1.0);  // the fit brings every hand onto the object
  const auto none = oakink::testing::run_oakink("gen eval --model " + model + " --repo " + dir + " --split test");
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("falls in the test split"), std::string::npos) << none.err;

  // An open real scan (texture seams, not watertight): sampled and measured on its watertight copy.
  if (const auto banana = oakink::testing::ycb_scan("011_banana.obj")) {
    const auto y = oakink::testing::run_oakink("gen sample --model " + model + " --object " + *banana +
                                               " -n 2 --no-sim --json");
    ASSERT_EQ(y.code, 0) << y.err;
    const json yj = json::parse(y.out);
    ASSERT_EQ(yj.size(), 2u);
    for (const json& g : yj) EXPECT_GE(g["metrics"]["intersection_volume_cm3"].get<double>(), 0.0);
  }
}

}  // namespace
}  // namespace oakink::pipeline

// ------------------------------------------------------------------------------ HoverGen

namespace oakink::pipeline {
namespace {

// Handovers on g1..g4 (g3 in val): a stored pair on each (giver 12 cm above the object,
// receiver 12 cm below); Tink's transfers of g1's giver and receiver onto g2 (a pair formed
// from transfers) and of g1's giver alone onto g4 (no pair); a pair on g4 whose hands
// coincide (they touch); a pair on g1 whose receiver is rejected.
std::string build_handovers(const std::string& dir) {
  auto r = repo::Repository::open(dir, repo::OpenMode::Create);
  const char* ids[] = {"g1", "g2", "g3", "g4"};
  for (int i = 0; i < 4; ++i) r.add_object(tink_testing::ellipsoid(ids[i], 0.03 + 0.003 * i, 0.035, 0.05));
  int n = 0;
  auto add = [&](const std::string& object, ink::Intent intent, double z, const std::string& source = {}) {
    ink::Interaction x;
    x.id = "h" + std::to_string(n++);
    x.category = tink_testing::kCategory;
    x.object_id = object;
    x.intent = intent;
    x.hand.pose(3 + n % 40) = 0.2;
    x.hand.tsl = Eigen::Vector3d(0.01 * (n % 3), 0.0, z);
    x.provenance.kind = source.empty() ? ink::ProvenanceKind::Synthesised : ink::ProvenanceKind::Transferred;
    x.provenance.source_interaction = source;
    return r.add_interaction(x);
  };
  std::string g1_giver, g1_receiver;
  for (const char* o : ids) {
    const std::string g = add(o, ink::Intent::HandOut, 0.12), rc = add(o, ink::Intent::Receive, -0.12);
    r.add_handover_pair({g, rc});
    if (std::string(o) == "g1") g1_giver = g, g1_receiver = rc;
  }
  add("g2", ink::Intent::HandOut, 0.12, g1_giver);
  add("g2", ink::Intent::Receive, -0.12, g1_receiver);
  add("g4", ink::Intent::HandOut, 0.12, g1_giver);
  {
    const std::string g = add("g4", ink::Intent::HandOut, 0.0), rc = add("g4", ink::Intent::Receive, 0.0);
    r.add_handover_pair({g, rc});
  }
  {
    const std::string g = add("g1", ink::Intent::HandOut, 0.12), rc = add("g1", ink::Intent::Receive, -0.12);
    r.add_handover_pair({g, rc});
    ink::Review rev;
    rev.status = ink::ReviewStatus::Rejected;
    rev.reviewer = "ann";
    r.set_review(rc, rev);
  }
  return dir;
}

TEST(GenData, HandoverPairsAreStoredOnesAndOnesFormedFromTransfers) {
  const std::string dir = build_handovers(oakink::testing::temp_dir() + "/repo");
  const auto r = repo::Repository::open(dir);
  const hand::HandModel model = hand::open_hand();
  const hand::HandLayer layer(model);
  GenDataOptions o;
  o.category = "can";
  const GenDataInputs in = handover_dataset_inputs(r, ink::HandLayers{&layer, nullptr}, o);
  EXPECT_EQ(in.stored_pairs, 4) << in.summary();
  EXPECT_EQ(in.transferred_pairs, 1) << in.summary();
  EXPECT_EQ(in.skipped_touching, 1) << in.summary();
  EXPECT_EQ(in.skipped_rejected, 1) << in.summary();
  ASSERT_EQ(in.grasps.size(), 5u);
  ASSERT_EQ(in.objects.size(), 4u);
  EXPECT_NE(in.summary().find("5 handover pairs (4 stored, 1 from transfers)"), std::string::npos) << in.summary();
  // Each sample is the receiver's grasp with its giver's hand, on the receiver's object.
  for (const gen::DatasetGrasp& g : in.grasps) {
    const ink::Interaction x = r.load_interaction(g.id);
    EXPECT_EQ(x.intent, ink::Intent::Receive);
    EXPECT_EQ(in.objects[std::size_t(g.object)].id, x.object_id);
    EXPECT_EQ(g.transl, x.hand.tsl);
    ASSERT_TRUE(g.giver.has_value());
    EXPECT_DOUBLE_EQ(g.giver->transl.z(), 0.12);
    EXPECT_EQ(g.intent, -1);
  }
  gen::DatasetOptions dopt;
  dopt.num_points = 256;
  const gen::GraspDataset ds = gen::build_grasp_dataset(in.objects, in.grasps, model, dopt);
  EXPECT_TRUE(ds.samples[0].has_giver);
  o.transferred = false;
  const GenDataInputs src = handover_dataset_inputs(r, ink::HandLayers{&layer, nullptr}, o);
  EXPECT_EQ(src.grasps.size(), 4u);
  EXPECT_EQ(src.transferred_pairs, 0);
  o.category = "mug";
  try {
    handover_dataset_inputs(r, ink::HandLayers{&layer, nullptr}, o);
    FAIL() << "expected an error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no handover pair of category 'mug'"), std::string::npos) << e.what();
  }
}

TEST(GenCli, HoverGenTrainsSamplesReceiversForAGiverAndEvaluates) {
  const std::string dir = build_handovers(oakink::testing::temp_dir() + "/repo");
  const std::string model = dir + "/m";
  const auto train = oakink::testing::run_oakink("gen train --repo " + dir + " --task hovergen --category can --batch 2 "
                                                 "--points 512 --epochs 1 --json --out " + model);
  ASSERT_EQ(train.code, 0) << train.err;
  EXPECT_EQ(json::parse(train.out)["grasps"], 5);
  const json info = json::parse(oakink::testing::read_text(model + "/model.json"));
  EXPECT_EQ(info["task"], "hovergen");
  EXPECT_EQ(info["data"]["train"]["grasps"], 4);

  // The giver of g3's pair, as `hand forward --params` reads it.
  const auto r = repo::Repository::open(dir);
  const ink::HandoverPair pair = r.handover_pairs("g3").at(0);
  const ink::Interaction giver = r.load_interaction(pair.giver);
  const std::string giver_file = dir + "/giver.json";
  {
    json g;
    g["pose"] = std::vector<double>(giver.hand.pose.data(), giver.hand.pose.data() + 48);
    g["shape"] = std::vector<double>(giver.hand.shape.data(), giver.hand.shape.data() + 10);
    g["tsl"] = std::vector<double>(giver.hand.tsl.data(), giver.hand.tsl.data() + 3);
    std::ofstream(giver_file) << g.dump();
  }
  const std::string mesh = dir + "/meshes/g3.ply";
  const auto s = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh + " --giver " +
                                             giver_file + " -n 2 --no-sim --json --render " + dir + "/s.png");
  ASSERT_EQ(s.code, 0) << s.err;
  const json grasps = json::parse(s.out);
  ASSERT_EQ(grasps.size(), 2u);
  for (const json& g : grasps) {
    EXPECT_EQ(g["provenance"]["task"], "HoverGen");
    EXPECT_TRUE(g["handover"]["hands_touch"].is_boolean());
    EXPECT_GE(g["handover"]["min_distance_to_giver_mm"].get<double>(), 0.0);
  }
  EXPECT_TRUE(fs::exists(dir + "/s.png"));
  const auto no_giver = oakink::testing::run_oakink("gen sample --model " + model + " --object " + mesh);
  EXPECT_EQ(no_giver.code, 1);
  EXPECT_NE(no_giver.err.find("--giver is required"), std::string::npos) << no_giver.err;

  // Evaluation on the val split (g3, one pair): receivers for its giver, the pair's own
  // receiver, the paper's HoverGen row; with the fraction that keeps clear of the giver.
  const auto e = oakink::testing::run_oakink("gen eval --model " + model + " --repo " + dir +
                                             " --split val --samples-per-object 2 --no-sim --json --out " + dir + "/e");
  ASSERT_EQ(e.code, 0) << e.err;
  const json ej = json::parse(e.out);
  EXPECT_EQ(ej["objects"], json::array({"g3"}));
  ASSERT_GE(ej["rows"].size(), 3u);
  EXPECT_EQ(ej["rows"][0]["kind"], "generated");
  EXPECT_EQ(ej["rows"][0]["grasps"], 2);
  EXPECT_TRUE(ej["rows"][0]["hands_apart_ratio"].is_number());
  EXPECT_EQ(ej["rows"][1]["kind"], "repository");
  EXPECT_EQ(ej["rows"][1]["grasps"], 1);
  EXPECT_DOUBLE_EQ(ej["rows"][1]["hands_apart_ratio"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(ej["rows"][2]["penetration_depth_cm"].get<double>(), 0.62);  // paper Table 6: HoverGen
  EXPECT_NE(oakink::testing::read_text(dir + "/e/eval.md").find("clear of the giver"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir + "/e/eval.png"));
}

}  // namespace
}  // namespace oakink::pipeline
