// The Tink batch over a repository: per-category models (train, reuse, resume), codes of new
// objects, the resumable batch transfer (partial + interrupted runs equal one full run), the
// automatic filter and the review rule.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "tink_testing.hpp"

namespace fs = std::filesystem;
namespace ink = oakink::ink;
namespace learn = oakink::learn;
namespace pipeline = oakink::pipeline;
namespace repo = oakink::repo;
using nlohmann::json;
using oakink::ConsistencyError;
using oakink::InvalidInputError;

namespace {

ink::QualityMetrics quality(double pen_cm, double sim_cm, bool contact) {
  ink::QualityMetrics q;
  q.set("penetration_depth", pen_cm, "cm");
  q.set("sim_displacement", sim_cm, "cm");
  q.set("in_contact", contact ? 1.0 : 0.0, "");
  return q;
}

repo::ReviewVote vote(const std::string& who, bool accept, const std::string& comment = {}) {
  return {"x", who, accept, comment, "2026-01-01T00:00:00Z"};
}

// Everything a result is made of except times: hand, provenance source, mapped contact,
// metrics, review status and comment.
json result_fingerprint(const repo::Repository& r, const std::string& id) {
  const ink::Interaction x = r.load_interaction(id);
  json j = {{"hand", x.hand},
            {"object", x.object_id},
            {"intent", ink::intent_name(x.intent)},
            {"source", x.provenance.source_interaction},
            {"review", ink::review_status_name(x.review.status)},
            {"review_comment", x.review.comment}};
  if (x.quality)
    for (const ink::Metric& m : x.quality->values) j["metrics"][m.name] = std::isfinite(m.value) ? json(m.value) : json("nan");
  const auto mc = r.find_mapped_contact(id);
  if (mc) {
    std::vector<double> p(mc->points.data(), mc->points.data() + mc->points.size());
    j["mapped"] = {{"points", p}, {"region", mc->region}, {"contactness", mc->contactness}, {"method", mc->method}};
  }
  return j;
}

std::vector<std::string> transferred_ids(const repo::Repository& r) {
  repo::InteractionQuery q;
  q.provenance = "transferred";
  std::vector<std::string> ids;
  for (const auto& x : r.find_interactions(q)) ids.push_back(x.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace

TEST(TinkFilter, ThresholdsGiveTheReason) {
  EXPECT_EQ(pipeline::filter_failure(quality(0.2, 1.0, true)), "");
  EXPECT_NE(pipeline::filter_failure(quality(0.6, 1.0, true)).find("penetrates 0.60 cm"), std::string::npos);
  EXPECT_NE(pipeline::filter_failure(quality(0.2, 2.5, true)).find("moves 2.50 cm"), std::string::npos);
  EXPECT_EQ(pipeline::filter_failure(quality(0.2, 1.0, false)), "the hand lost contact with the object");
  EXPECT_EQ(pipeline::filter_failure(quality(0.2, NAN, true)), "");  // not simulated: not judged on it
  pipeline::FilterOptions loose;
  loose.max_penetration_cm = 1.0;
  loose.require_contact = false;
  EXPECT_EQ(pipeline::filter_failure(quality(0.6, 1.0, false), loose), "");
  EXPECT_NE(pipeline::filter_failure(ink::QualityMetrics{}).find("missing"), std::string::npos);
}

TEST(TinkReview, FullConsensusOfTheRequiredReviewers) {
  using S = ink::ReviewStatus;
  EXPECT_EQ(repo::review_decision({}, 2).status, S::Pending);
  EXPECT_EQ(repo::review_decision({vote("a", true)}, 2).status, S::Pending);
  const ink::Review ok = repo::review_decision({vote("a", true, "fine"), vote("b", true)}, 2);
  EXPECT_EQ(ok.status, S::Accepted);
  EXPECT_EQ(ok.reviewer, "a, b");
  EXPECT_EQ(ok.comment, "a: fine");
  const ink::Review no = repo::review_decision({vote("a", true), vote("b", false, "thumb inside"), vote("c", true)}, 2);
  EXPECT_EQ(no.status, S::Rejected);
  EXPECT_EQ(no.reviewer, "b");
  EXPECT_EQ(no.comment, "thumb inside");
  EXPECT_THROW(repo::review_decision({}, 0), InvalidInputError);
}

TEST(TinkReview, VotesAreStoredAndDecide) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  tink_testing::build_untrained(dir);
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  EXPECT_EQ(repo::required_reviewers(r), 5);
  r.set_info("review.required", "2");
  EXPECT_EQ(repo::required_reviewers(r), 2);
  const std::string id = "src/e1/hold";
  auto v = repo::cast_vote(r, id, "ann", true);
  EXPECT_EQ(v.status, ink::ReviewStatus::Pending);
  EXPECT_EQ(v.required, 2);
  v = repo::cast_vote(r, id, "ann", true);  // the same reviewer again: still one vote
  EXPECT_EQ(v.accepts, 1);
  v = repo::cast_vote(r, id, "bob", true, "good");
  EXPECT_EQ(v.status, ink::ReviewStatus::Accepted);
  EXPECT_EQ(r.load_interaction(id).review.status, ink::ReviewStatus::Accepted);
  v = repo::cast_vote(r, id, "cat", false, "fingers float");
  EXPECT_EQ(v.status, ink::ReviewStatus::Rejected);
  EXPECT_EQ(r.load_interaction(id).review.comment, "fingers float");
  EXPECT_EQ(r.review_votes(id).size(), 3u);
  EXPECT_THROW(repo::cast_vote(r, "nope", "ann", true), ConsistencyError);
  EXPECT_THROW(repo::cast_vote(r, id, "", true), InvalidInputError);
  r.set_info("review.required", "many");
  EXPECT_THROW(repo::required_reviewers(r), ConsistencyError);
}

TEST(TinkTrain, ModelIsSavedRecordedReusedAndResumable) {
  const std::string& base = tink_testing::base_repository();
  auto b = repo::Repository::open(base, repo::OpenMode::ReadOnly);
  const learn::DeepSdf trained = pipeline::load_category_model(b, "can");
  EXPECT_EQ(trained.num_codes(), 3);
  EXPECT_EQ(trained.find_code("e2"), 1);
  const json info = json::parse(b.info("tink.model.can").value());
  EXPECT_EQ(info["steps"], 150);
  EXPECT_EQ(info["objects"], json({"e1", "e2", "e3"}));
  EXPECT_EQ(info["fingerprint"], trained.fingerprint());
  EXPECT_GT(info["loss"].get<double>(), 0.0);

  // A run stopped after 60 steps leaves no model, only the checkpoint; the rerun resumes it
  // and ends with the very weights of the uninterrupted run.
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  tink_testing::build_untrained(dir);
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  pipeline::TrainCategoryOptions o = tink_testing::tiny_training();
  o.train.checkpoint_every = 50;
  o.train.on_step = [](int step, double) { return step < 60; };
  const auto stopped = pipeline::train_category(r, o);
  const std::string model_path = pipeline::category_model_path(r, "can");
  EXPECT_FALSE(fs::exists(model_path));
  EXPECT_TRUE(fs::exists(model_path + ".ckpt"));
  EXPECT_LT(stopped.train.steps_done, 150);
  EXPECT_THROW(pipeline::load_category_model(r, "can"), ConsistencyError);
  o.train.on_step = nullptr;
  const auto resumed = pipeline::train_category(r, o);
  EXPECT_EQ(resumed.train.resumed_from_step, 50);
  EXPECT_EQ(resumed.train.steps_done, 150);
  EXPECT_FALSE(fs::exists(model_path + ".ckpt"));
  EXPECT_EQ(learn::DeepSdf::load(model_path).fingerprint(), trained.fingerprint());
  const auto again = pipeline::train_category(r, o);
  EXPECT_TRUE(again.already_trained);
  EXPECT_EQ(again.shapes, 3);

  pipeline::TrainCategoryOptions bad = o;
  bad.category = "pen";  // a known category without objects here
  EXPECT_THROW(pipeline::train_category(r, bad), ConsistencyError);
  bad.category = "no such category";
  EXPECT_THROW(pipeline::train_category(r, bad), ConsistencyError);
}

TEST(TinkCodes, NewObjectsAreFittedOnceAndCached) {
  const std::string dir = tink_testing::copy_of_base(oakink::testing::temp_dir() + "/repo");
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  const learn::DeepSdf model = pipeline::load_category_model(r, "can");
  bool fitted = true;
  EXPECT_EQ(pipeline::latent_code(r, model, "e1", {}, &fitted), model.code(0));
  EXPECT_FALSE(fitted);
  r.add_object(tink_testing::ellipsoid("e4", 0.033, 0.036, 0.05));
  learn::FitOptions fit;
  fit.iterations = 40;
  fit.samples_per_iteration = 1000;
  const std::vector<float> code = pipeline::latent_code(r, model, "e4", fit, &fitted);
  EXPECT_TRUE(fitted);
  EXPECT_EQ(int(code.size()), model.options().code_size);
  EXPECT_TRUE(r.info("tink.code.e4").has_value());
  EXPECT_EQ(pipeline::latent_code(r, model, "e4", fit, &fitted), code);
  EXPECT_FALSE(fitted);
}

TEST(TinkRun, RefusesAnUntrainedCategory) {
  const std::string dir = oakink::testing::temp_dir() + "/repo";
  tink_testing::build_untrained(dir);
  auto r = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
  try {
    pipeline::run_tink(r, tink_testing::tiny_run());
    FAIL() << "expected ConsistencyError";
  } catch (const ConsistencyError& e) {
    EXPECT_NE(std::string(e.what()).find("oakink tink train"), std::string::npos) << e.what();
  }
  pipeline::TinkRunOptions o = tink_testing::tiny_run();
  o.category.clear();
  EXPECT_THROW(pipeline::run_tink(r, o), InvalidInputError);
}

TEST(TinkRun, PartialAndInterruptedRunsEqualOneFullRun) {
  // One full run.
  const std::string tmp = oakink::testing::temp_dir();
  const std::string full_dir = tink_testing::copy_of_base(tmp + "/full");
  auto full = repo::Repository::open(full_dir, repo::OpenMode::ReadWrite);
  const pipeline::TinkRunReport f = pipeline::run_tink(full, tink_testing::tiny_run());
  EXPECT_EQ(f.pairs_total, 4) << f.summary();  // 2 sources x 2 other objects
  EXPECT_EQ(f.pairs_done + f.pairs_failed, 4) << f.summary();
  EXPECT_EQ(f.pairs_skipped, 0);
  EXPECT_EQ(f.passed_filter + f.failed_filter, f.pairs_done);
  EXPECT_EQ(f.metrics_computed, f.pairs_done);
  const std::vector<std::string> ids = transferred_ids(full);
  ASSERT_EQ(ids, f.ids);
  ASSERT_GE(ids.size(), 3u) << f.summary() << (f.failures.empty() ? "" : f.failures[0]);
  EXPECT_EQ(ids[0], "tink/src/e1/hold/e2");
  for (const std::string& id : ids) {
    const ink::Interaction x = full.load_interaction(id);
    EXPECT_EQ(x.provenance.kind, ink::ProvenanceKind::Transferred);
    EXPECT_EQ(x.category, "can");
    EXPECT_TRUE(x.quality.has_value()) << id;
    EXPECT_TRUE(full.find_mapped_contact(id).has_value()) << id;
    EXPECT_TRUE(full.find_contact(id).has_value()) << id;
    const std::string reason = pipeline::filter_failure(*x.quality);
    EXPECT_EQ(x.review.status, reason.empty() ? ink::ReviewStatus::Pending : ink::ReviewStatus::Rejected) << id;
    if (!reason.empty()) {
      EXPECT_EQ(x.review.reviewer, repo::kFilterReviewer);
      EXPECT_EQ(x.review.comment, reason);
    }
  }

  // The same in pieces: one pair, then a run "killed" after its first commit (no metrics,
  // no filter), then the rest.
  const std::string part_dir = tink_testing::copy_of_base(tmp + "/parts");
  auto part = repo::Repository::open(part_dir, repo::OpenMode::ReadWrite);
  pipeline::TinkRunOptions o = tink_testing::tiny_run();
  o.max_pairs = 1;
  const auto p1 = pipeline::run_tink(part, o);
  EXPECT_EQ(p1.pairs_done + p1.pairs_failed, 1);
  o.max_pairs = 0;
  o.on_pair_done = [](const std::string&) { return false; };
  const auto p2 = pipeline::run_tink(part, o);
  EXPECT_TRUE(p2.stopped) << p2.summary() << (p2.failures.empty() ? "" : "; " + p2.failures[0]);
  EXPECT_EQ(p2.pairs_skipped, p1.pairs_done);
  o.on_pair_done = nullptr;
  o.threads = 1;  // the thread count does not change the results
  const auto p3 = pipeline::run_tink(part, o);
  EXPECT_FALSE(p3.stopped);
  EXPECT_EQ(p3.pairs_skipped, p1.pairs_done + p2.pairs_done);
  EXPECT_EQ(transferred_ids(part), ids);
  for (const std::string& id : ids) EXPECT_EQ(result_fingerprint(part, id), result_fingerprint(full, id)) << id;

  // A finished run changes nothing.
  const auto p4 = pipeline::run_tink(part, o);
  EXPECT_EQ(p4.pairs_done, 0);
  EXPECT_EQ(p4.pairs_skipped, int(ids.size()));
  EXPECT_EQ(p4.metrics_computed, 0);
  EXPECT_EQ(pipeline::pending_transfers(part, "can").size(), std::size_t(p4.passed_filter));

  // Pictures: a review picture of a result; the source is not a transfer.
  const auto layers = oakink::ink::hand_layers_from_spec("open");
  const oakink::render::Image pic = pipeline::review_picture(part, layers.get(), part.load_interaction(ids[0]), 64);
  EXPECT_GE(pic.width, 128);
  EXPECT_THROW(pipeline::review_picture(part, layers.get(), part.load_interaction("src/e1/hold"), 64), InvalidInputError);
}
