// The released OakInk-Shape layout: import of fixtures written by Python (numpy + pickle,
// tests/ink/fixtures/make_oakink_shape.py), export, and import -> export -> import identity.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/hand/pickle.hpp"
#include "oakink/ink/oakink_shape.hpp"
#include "testing/testing.hpp"

using namespace oakink::ink;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string fixture_root() { return oakink::testing::source_dir() + "/tests/ink/fixtures/oakink_shape_v2"; }

json expected() {
  std::ifstream in(oakink::testing::source_dir() + "/tests/ink/fixtures/oakink_shape_expected.json");
  return json::parse(in);
}

// Interactions with the import path blanked (it names the folder read from).
std::vector<Interaction> without_paths(std::vector<Interaction> v) {
  for (Interaction& i : v) i.provenance.path.clear();
  return v;
}

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

}  // namespace

TEST(OakInkShape, Md5AndSplitMatchPython) {
  // RFC 1321 test vectors, and hashlib.md5 digests of object ids.
  EXPECT_EQ(oakink::md5_hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(oakink::md5_hex("abc"), "900150983cd24fb0d6963f7d28e17f72");
  EXPECT_EQ(oakink::md5_hex("12345678901234567890123456789012345678901234567890123456789012345678901234567890"),
            "57edf4a22be3c955ac49da2e2107b67a");
  EXPECT_EQ(oakink::md5_hex("A16013"), "524e047fb822bd13ddde6d3df469d2ec");
  // int(md5, 16) % 10: A16013 -> 0, C50001 -> 1, O00009 -> 8, O00005 -> 9.
  EXPECT_EQ(shape_split("A16013"), "train");
  EXPECT_EQ(shape_split("C50001"), "train");
  EXPECT_EQ(shape_split("O00009"), "val");
  EXPECT_EQ(shape_split("O00015"), "val");
  EXPECT_EQ(shape_split("O00005"), "test");
  EXPECT_EQ(shape_split("O00013"), "test");
}

TEST(OakInkShape, ParseSource) {
  const SourceSequence s = parse_source("pass1/A16013_0001_0002/2021-10-09-15-20-32");
  EXPECT_EQ(s.stage, "pass1");
  EXPECT_EQ(s.object_id, "A16013");
  EXPECT_EQ(s.intent_id, "0001");
  EXPECT_EQ(s.subject, "0002");
  EXPECT_EQ(s.timestamp, "2021-10-09-15-20-32");
  EXPECT_FALSE(s.alt);
  EXPECT_EQ(s.grasp_subject(), "0002");
  const SourceSequence h = parse_source("pass1/A16013_0004_0003_0004/2021-10-10-10-00-00_alt");
  EXPECT_EQ(h.subject, "0003_0004");
  EXPECT_TRUE(h.alt);
  EXPECT_EQ(h.grasp_subject(), "0004");  // the receiver's grasp
  EXPECT_EQ(parse_source("pass1/A16013_0004_0003_0004/2021-10-10-10-00-00").grasp_subject(), "0003");
  EXPECT_THROW(parse_source("A16013_0001_0002"), oakink::InvalidInputError);
}

TEST(OakInkShape, ImportFindsWhatPythonWrote) {
  ImportReport report;
  const std::vector<Interaction> got = import_oakink_shape(fixture_root(), &report);
  const json want = expected();
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(report.recorded, 5);
  EXPECT_EQ(report.transferred, 3);
  EXPECT_EQ(report.handover_pairs, 1);
  EXPECT_TRUE(report.skipped.empty());
  for (size_t k = 0; k < got.size(); ++k) {
    const Interaction& i = got[k];
    const json& e = want[k];
    SCOPED_TRACE(i.id);
    EXPECT_EQ(i.id, e["id"]);
    EXPECT_EQ(i.category, e["category"]);
    EXPECT_EQ(i.object_id, e["object_id"]);
    EXPECT_EQ(i.grasp_id, e["grasp_id"]);
    EXPECT_EQ(intent_name(i.intent), e["intent"]);
    EXPECT_EQ(i.subject_id, e["subject_id"]);
    EXPECT_EQ(provenance_name(i.provenance.kind), e["provenance"]);
    EXPECT_EQ(i.provenance.source_interaction, e["source_interaction"]);
    EXPECT_EQ(i.provenance.source_sequence, e["source"]);
    EXPECT_TRUE(fs::exists(i.provenance.path));
    EXPECT_EQ(i.hand.side, Side::Right);
    for (int c = 0; c < 48; ++c) EXPECT_EQ(i.hand.pose[c], e["pose"][size_t(c)].get<double>());
    for (int c = 0; c < 10; ++c) EXPECT_EQ(i.hand.shape[c], e["shape"][size_t(c)].get<double>());
    for (int c = 0; c < 3; ++c) EXPECT_EQ(i.hand.tsl[c], e["tsl_m"][size_t(c)].get<double>());
    EXPECT_NO_THROW(validate(i));
  }
  // The handover pair: the grasp without "_alt" gives, the "_alt" one receives.
  const std::vector<HandoverPair> pairs = find_handover_pairs(got);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].giver, "mug/A16013/2b3c4d5e6f");
  EXPECT_EQ(pairs[0].receiver, "mug/A16013/3c4d5e6f7a");
  // The parent folder of oakink_shape_v2 works too.
  EXPECT_EQ(import_oakink_shape(fs::path(fixture_root()).parent_path().string()).size(), got.size());
}

TEST(OakInkShape, ImportExportImportIsIdentical) {
  const std::vector<Interaction> first = import_oakink_shape(fixture_root());
  const std::string tmp = oakink::testing::temp_dir();
  const std::string out = tmp + "/oakink_shape_v2";
  export_oakink_shape(out, first);
  // The same files exist.
  for (const auto& e : fs::recursive_directory_iterator(fixture_root())) {
    if (!e.is_regular_file()) continue;
    EXPECT_TRUE(fs::exists(out / fs::relative(e.path(), fixture_root()))) << e.path();
  }
  const std::vector<Interaction> second = import_oakink_shape(out);
  EXPECT_EQ(without_paths(first), without_paths(second));
  // Again, from what we wrote: byte-identical pickles.
  const std::string out2 = tmp + "/again";
  export_oakink_shape(out2, second);
  const auto a = oakink::hand::pickle::read_bytes(out + "/mug/A16013/0ab3c5f6d1/S10001/hand_param.pkl");
  const auto b = oakink::hand::pickle::read_bytes(out2 + "/mug/A16013/0ab3c5f6d1/S10001/hand_param.pkl");
  EXPECT_EQ(a, b);
}

TEST(OakInkShape, ExportOfNewInteractions) {
  // A synthesised grasp with double values and no layout names: float64 keeps it exact,
  // the default float32 rounds to float.
  Interaction s;
  s.id = "synth-1";
  s.category = "mug";
  s.object_id = "A16013";
  s.intent = Intent::Hold;
  s.provenance.kind = ProvenanceKind::Synthesised;
  for (int k = 0; k < 48; ++k) s.hand.pose[k] = 0.1 * (k + 1);
  s.hand.tsl = Eigen::Vector3d(0.01, -0.02, 0.3);
  Interaction t = s;  // transferred from it to S10009
  t.id = "synth-1-to-S10009";
  t.object_id = "S10009";
  t.provenance.kind = ProvenanceKind::Transferred;
  t.provenance.source_interaction = s.id;
  const std::string dir = oakink::testing::temp_dir();
  ExportOptions f64;
  f64.float64 = true;
  export_oakink_shape(dir + "/d", {s, t}, f64);
  const std::string gid = oakink::md5_hex("synth-1").substr(0, 10);
  ASSERT_TRUE(fs::exists(dir + "/d/mug/A16013/" + gid + "/hand_param.pkl"));
  ASSERT_TRUE(fs::exists(dir + "/d/mug/A16013/" + gid + "/S10009/hand_param.pkl"));
  const std::vector<Interaction> back = import_oakink_shape(dir + "/d");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].hand, s.hand);
  EXPECT_EQ(back[0].intent, Intent::Hold);
  EXPECT_EQ(back[0].subject_id, "0000");
  EXPECT_EQ(back[0].provenance.source_sequence, "oakink/A16013_0002_0000/0000-00-00-00-00-00");
  EXPECT_EQ(back[1].hand, t.hand);
  EXPECT_EQ(back[1].provenance.source_interaction, "mug/A16013/" + gid);
  export_oakink_shape(dir + "/f", {s});
  const std::vector<Interaction> f32 = import_oakink_shape(dir + "/f");
  ASSERT_EQ(f32.size(), 1u);
  EXPECT_EQ(f32[0].hand.pose[0], double(float(0.1)));
  EXPECT_NE(f32[0].hand.pose[0], 0.1);

  // Errors: left hands, no category, two interactions on one file.
  Interaction left = s;
  left.hand.side = Side::Left;
  EXPECT_THROW(export_oakink_shape(dir + "/e", {left}), oakink::InvalidInputError);
  Interaction nocat = s;
  nocat.category.clear();
  EXPECT_THROW(export_oakink_shape(dir + "/e", {nocat}), oakink::InvalidInputError);
  Interaction twin = s;
  twin.id = "synth-2";
  twin.grasp_id = gid;
  EXPECT_THROW(export_oakink_shape(dir + "/e", {s, twin}), oakink::ConsistencyError);
  EXPECT_FALSE(fs::exists(dir + "/e/mug"));  // nothing half written
}

TEST(OakInkShape, ImportErrorsNameTheFile) {
  const std::string dir = oakink::testing::temp_dir();
  EXPECT_THROW(import_oakink_shape(dir + "/nothing"), oakink::IOError);
  auto copy_grasp = [&](const std::string& root) {
    fs::create_directories(root + "/mug/A16013");
    fs::copy(fixture_root() + "/mug/A16013/1c2d3e4f5a", root + "/mug/A16013/1c2d3e4f5a");
  };
  auto message = [](const std::string& root) {
    try {
      import_oakink_shape(root);
    } catch (const oakink::IOError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A grasp folder without hand_param.pkl is skipped and reported.
  copy_grasp(dir + "/a");
  fs::create_directories(dir + "/a/mug/A16013/ffffffffff");
  ImportReport rep;
  EXPECT_EQ(import_oakink_shape(dir + "/a", &rep).size(), 1u);
  ASSERT_EQ(rep.skipped.size(), 1u);
  EXPECT_NE(rep.skipped[0].find("ffffffffff"), std::string::npos);
  EXPECT_NE(rep.summary().find("1 folders skipped"), std::string::npos) << rep.summary();
  // Missing source.txt.
  copy_grasp(dir + "/b");
  fs::remove(dir + "/b/mug/A16013/1c2d3e4f5a/source.txt");
  EXPECT_NE(message(dir + "/b").find("source.txt"), std::string::npos) << message(dir + "/b");
  // source.txt naming another object, or an unknown intent.
  copy_grasp(dir + "/c");
  write_text(dir + "/c/mug/A16013/1c2d3e4f5a/source.txt", "pass1/B00001_0002_0001/2021-10-09-15-31-02");
  EXPECT_NE(message(dir + "/c").find("B00001"), std::string::npos) << message(dir + "/c");
  write_text(dir + "/c/mug/A16013/1c2d3e4f5a/source.txt", "pass1/A16013_0009_0001/2021-10-09-15-31-02");
  EXPECT_NE(message(dir + "/c").find("0009"), std::string::npos) << message(dir + "/c");
  // A truncated pickle, a pickle that is not a dict, wrong sizes.
  copy_grasp(dir + "/d");
  const std::string pkl = dir + "/d/mug/A16013/1c2d3e4f5a/hand_param.pkl";
  auto bytes = oakink::hand::pickle::read_bytes(pkl);
  write_text(pkl, std::string(bytes.begin(), bytes.begin() + long(bytes.size() / 2)));
  EXPECT_NE(message(dir + "/d").find("hand_param.pkl"), std::string::npos) << message(dir + "/d");
  write_text(pkl, std::string("\x80\x02K\x05.", 5));  // the integer 5
  EXPECT_NE(message(dir + "/d").find("expected a dict"), std::string::npos) << message(dir + "/d");
  {
    oakink::hand::pickle::Writer w(3);
    w.empty_dict();
    w.mark();
    for (const char* key : {"pose", "shape", "tsl"}) {
      w.unicode(key);
      w.ndarray({2}, "<f8", std::string(16, '\0'));
    }
    w.setitems();
    write_text(pkl, w.finish());
  }
  EXPECT_NE(message(dir + "/d").find("'pose' has shape 2"), std::string::npos) << message(dir + "/d");
  {
    oakink::hand::pickle::Writer w(3);
    w.empty_dict();
    w.mark();
    w.unicode("pose");
    w.ndarray({48}, "<f8", std::string(48 * 8, '\0'));
    w.setitems();
    write_text(pkl, w.finish());
  }
  EXPECT_NE(message(dir + "/d").find("no 'shape'"), std::string::npos) << message(dir + "/d");
}
