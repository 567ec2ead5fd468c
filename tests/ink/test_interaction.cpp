// The interaction record: intents and their released ids, validation, handover pairing and
// the JSON round trip of every field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/ink/interaction.hpp"
#include "testing/testing.hpp"

using namespace oakink::ink;
using nlohmann::json;

namespace {

Interaction full_interaction() {
  Interaction i;
  i.id = "mug/A16013/0ab3c5f6d1/S10001";
  i.category = "mug";
  i.object_id = "S10001";
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  i.set_object_pose(R, Eigen::Vector3d(0.1, -0.2, 0.3));
  i.intent = Intent::Use;
  i.subject_id = "0002";
  i.grasp_id = "0ab3c5f6d1";
  i.hand.side = Side::Left;
  for (int k = 0; k < 48; ++k) i.hand.pose[k] = 0.1 * k - 2.0 + 1.0 / 3.0;
  for (int k = 0; k < 10; ++k) i.hand.shape[k] = -0.05 * k + 1e-17;
  i.hand.tsl = Eigen::Vector3d(0.012345678901234567, -0.3, 1e-9);
  i.provenance.kind = ProvenanceKind::Transferred;
  i.provenance.source_interaction = "mug/A16013/0ab3c5f6d1";
  i.provenance.settings = {{"iterations", 1500}, {"lr", 5e-4}, {"method", "tink"}};
  i.provenance.source_sequence = "pass1/A16013_0001_0002/2021-10-09-15-20-32";
  QualityMetrics q;
  q.set("penetration_depth", 0.11, "cm");
  q.set("intersection_volume", 0.62, "cm3");
  q.set("in_contact", 1, "");
  q.computed_at = "2026-12-15T11:20:00Z";
  q.method = "oakink metrics 0.1";
  i.quality = q;
  i.review = {ReviewStatus::Rejected, "reviewer-7", "2026-12-15T12:00:00Z", "thumb through the handle"};
  return i;
}

}  // namespace

TEST(Intent, NamesAndReleasedIds) {
  const Intent all[] = {Intent::Use, Intent::Hold, Intent::LiftUp, Intent::HandOut, Intent::Receive};
  const char* names[] = {"use", "hold", "lift-up", "hand-out", "receive"};
  const char* ids[] = {"0001", "0002", "0003", "0004", "0004"};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(intent_name(all[k]), names[k]);
    EXPECT_EQ(parse_intent(names[k]), all[k]);
    EXPECT_EQ(released_intent_id(all[k]), ids[k]);
  }
  EXPECT_EQ(parse_intent("liftup"), Intent::LiftUp);  // the toolkit's spelling
  EXPECT_EQ(parse_intent("Hand_Out"), Intent::HandOut);
  EXPECT_EQ(intent_from_released_id("0001"), Intent::Use);
  EXPECT_EQ(intent_from_released_id("0003"), Intent::LiftUp);
  EXPECT_EQ(intent_from_released_id("0004"), Intent::HandOut);
  EXPECT_EQ(intent_from_released_id("0004", true), Intent::Receive);
  EXPECT_THROW(parse_intent("grab"), oakink::InvalidInputError);
  EXPECT_THROW(intent_from_released_id("0005"), oakink::InvalidInputError);
  try {
    parse_intent("grab");
  } catch (const oakink::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("lift-up"), std::string::npos) << e.what();
  }
}

TEST(Interaction, JsonRoundTripKeepsEveryField) {
  const Interaction a = full_interaction();
  const std::string text = json(a).dump();
  const Interaction b = json::parse(text).get<Interaction>();
  EXPECT_TRUE(a == b);
  EXPECT_EQ(b.hand.tsl[0], 0.012345678901234567);  // bit-exact doubles
  EXPECT_EQ(b.object_pose, a.object_pose);
  ASSERT_TRUE(b.quality);
  ASSERT_NE(b.quality->find("intersection_volume"), nullptr);
  EXPECT_EQ(b.quality->find("intersection_volume")->unit, "cm3");
  EXPECT_EQ(b.quality->find("nothing"), nullptr);
  EXPECT_EQ(b.review.status, ReviewStatus::Rejected);
  EXPECT_EQ(b.provenance.settings["iterations"], 1500);
  // The JSON names things in the field's words, with the released id alongside.
  const json j = json(a);
  EXPECT_EQ(j["intent"], "use");
  EXPECT_EQ(j["released_intent_id"], "0001");
  EXPECT_EQ(j["hand"]["side"], "left");
  EXPECT_EQ(j["hand"]["tsl_m"].size(), 3u);
  EXPECT_EQ(j["provenance"]["kind"], "transferred");

  // Minimal record: defaults (pending review, no quality, identity pose).
  Interaction m;
  m.id = "x";
  m.object_id = "o";
  const Interaction m2 = json(m).get<Interaction>();
  EXPECT_TRUE(m == m2);
  EXPECT_FALSE(m2.quality.has_value());
  EXPECT_EQ(m2.review.status, ReviewStatus::Pending);
}

TEST(Interaction, ObjectPoseAsRotationAndTranslation) {
  json j = json(full_interaction());
  j["object_pose"] = {{"R", {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}}, {"t_m", {1, 2, 3}}};
  const Interaction i = j.get<Interaction>();
  EXPECT_EQ(i.object_rotation()(0, 1), -1.0);
  EXPECT_EQ(i.object_translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(i.object_pose(3, 3), 1.0);
  EXPECT_NO_THROW(validate(i));
}

TEST(Interaction, MalformedJsonNamesTheField) {
  const json good = json(full_interaction());
  auto message = [](const json& j) {
    try {
      (void)j.get<Interaction>();
    } catch (const oakink::InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  json j = good;
  j.erase("object_id");
  EXPECT_NE(message(j).find("object_id"), std::string::npos) << message(j);
  j = good;
  j["hand"]["pose"].erase(0);
  EXPECT_NE(message(j).find("48"), std::string::npos) << message(j);
  j = good;
  j["intent"] = "grab";
  EXPECT_NE(message(j).find("grab"), std::string::npos) << message(j);
  j = good;
  j["review"]["status"] = "maybe";
  EXPECT_NE(message(j).find("maybe"), std::string::npos) << message(j);
  j = good;
  j["hand"]["side"] = "middle";
  EXPECT_NE(message(j).find("side"), std::string::npos) << message(j);
  j = good;
  j["quality"]["values"][0]["value"] = "big";
  EXPECT_NE(message(j).find("value"), std::string::npos) << message(j);
  j = good;
  j["object_pose"] = {{1, 0}, {0, 1}};
  EXPECT_NE(message(j).find("object_pose"), std::string::npos) << message(j);
  // Every message names the interaction.
  EXPECT_NE(message(j).find(good["id"].get<std::string>()), std::string::npos);
}

TEST(Interaction, ValidateRejectsBrokenRecords) {
  Interaction i = full_interaction();
  EXPECT_NO_THROW(validate(i));
  Interaction bad = i;
  bad.object_id.clear();
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
  bad = i;
  bad.hand.pose[3] = std::nan("");
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
  bad = i;
  bad.object_pose(0, 0) = 2.0;  // not a rotation
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
  bad = i;
  bad.object_pose.topLeftCorner<3, 3>() = Eigen::Vector3d(1, 1, -1).asDiagonal();  // a reflection
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
  bad = i;
  bad.provenance.source_interaction.clear();  // transferred from nothing
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
  bad = i;
  bad.provenance = Provenance{ProvenanceKind::Imported, "", "", json::object(), ""};
  EXPECT_THROW(validate(bad), oakink::InvalidInputError);
}

TEST(Interaction, QualityMetricsSetReplacesByName) {
  QualityMetrics q;
  q.set("sim_displacement", 1.5, "cm");
  q.set("sim_displacement", 0.9, "cm");
  ASSERT_EQ(q.values.size(), 1u);
  EXPECT_EQ(q.values[0].value, 0.9);
}

TEST(Handover, PairsMatchObjectRecordingAndDistinctSubjects) {
  auto make = [](std::string id, Intent intent, std::string object, std::string subject, std::string seq) {
    Interaction i;
    i.id = std::move(id);
    i.intent = intent;
    i.object_id = std::move(object);
    i.subject_id = std::move(subject);
    i.provenance.source_sequence = std::move(seq);
    return i;
  };
  const std::string s1 = "pass1/A16013_0004_0003_0004/2021-10-10-10-00-00";
  const std::string s2 = "pass1/A16013_0004_0003_0004/2021-10-10-10-05-00";
  std::vector<Interaction> list = {
      make("g1", Intent::HandOut, "A16013", "0003", s1),
      make("g2", Intent::HandOut, "A16013", "0003", s2),
      make("r2", Intent::Receive, "A16013", "0004", s2 + "_alt"),
      make("r1", Intent::Receive, "A16013", "0004", s1 + "_alt"),
      make("r3", Intent::Receive, "B00001", "0004", s1 + "_alt"),  // other object
      make("h", Intent::Hold, "A16013", "0004", s1),                // not a handover
      make("g4", Intent::HandOut, "A16013", "0004", "pass1/A16013_0004_0004_0004/2021-10-10-11-00-00"),
      make("r4", Intent::Receive, "A16013", "0004", "pass1/A16013_0004_0004_0004/2021-10-10-11-00-00_alt"),
  };
  const std::vector<HandoverPair> pairs = find_handover_pairs(list);
  ASSERT_EQ(pairs.size(), 2u);  // g4/r4 share a subject: not a pair
  EXPECT_EQ(pairs[0], (HandoverPair{"g1", "r1"}));
  EXPECT_EQ(pairs[1], (HandoverPair{"g2", "r2"}));
  EXPECT_EQ(json(pairs[0]).get<HandoverPair>(), pairs[0]);
}

TEST(Interaction, JsonFileRoundTripAndErrors) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string path = dir + "/interactions.json";
  std::vector<Interaction> list = {full_interaction(), full_interaction()};
  list[1].id = "second";
  list[1].quality.reset();
  write_interactions_json(path, list);
  EXPECT_EQ(read_interactions_json(path), list);
  EXPECT_THROW(read_interactions_json(dir + "/missing.json"), oakink::IOError);
  {
    std::ofstream(dir + "/bad.json") << "[{\"id\": \"a\"";
  }
  EXPECT_THROW(read_interactions_json(dir + "/bad.json"), oakink::IOError);
  {
    std::ofstream(dir + "/bad2.json") << "[{\"id\": \"a\"}]";
  }
  try {
    read_interactions_json(dir + "/bad2.json");
    FAIL() << "expected IOError";
  } catch (const oakink::IOError& e) {
    EXPECT_NE(std::string(e.what()).find("bad2.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("object_id"), std::string::npos) << e.what();
  }
}
