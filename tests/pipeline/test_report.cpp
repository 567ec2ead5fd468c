// The repository report on a repository filled by hand through the store: its numbers equal
// ones computed here from what was stored, every section is there, the pictures are PNGs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "oakink/oak/library.hpp"
#include "oakink/pipeline/report.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/render/image.hpp"
#include "oakink/repo/store.hpp"
#include "testing/testing.hpp"

namespace fs = std::filesystem;
using namespace oakink;
using namespace oakink::pipeline;

namespace {

struct Grasp {
  std::string id, object;
  ink::Intent intent;
  std::string source;  // transferred: the source id
  double pen, vol, disp, contact;
};

// Two categories, two objects each; sources on the first object, transfers on the second.
const std::vector<Grasp>& grasps() {
  static const std::vector<Grasp> g{
      {"s/mug/use", "mug0", ink::Intent::Use, "", 0.10, 0.50, 0.80, 1},
      {"s/mug/hold", "mug0", ink::Intent::Hold, "", 0.30, 1.20, 2.50, 1},  // falls: fails the filter
      {"s/mug/out", "mug0", ink::Intent::HandOut, "", 0.05, 0.10, 0.40, 1},
      {"s/mug/recv", "mug0", ink::Intent::Receive, "", 0.20, 0.30, 1.00, 1},
      {"s/knife/use", "knife0", ink::Intent::Use, "", 0.70, 2.00, 0.20, 1},  // too deep: fails
      {"s/knife/lift", "knife0", ink::Intent::LiftUp, "", 0.15, 0.40, 0.60, 1},
      {"t/mug/use", "mug1", ink::Intent::Use, "s/mug/use", 0.25, 0.90, 1.50, 1},
      {"t/mug/hold", "mug1", ink::Intent::Hold, "s/mug/hold", 0.40, 1.50, 3.00, 1},     // fails
      {"t/knife/use", "knife1", ink::Intent::Use, "s/knife/use", 0.35, 0.70, 0.90, 0},  // no contact: fails
      {"t/knife/lift", "knife1", ink::Intent::LiftUp, "s/knife/lift", 0.12, 0.20, 0.30, 1},
  };
  return g;
}

// \pre base: this test's temporary folder (testing::temp_dir() empties it on each call).
std::string fill_repository(const std::string& base) {
  const std::string dir = base + "/repo";
  repo::Repository r = repo::Repository::open(dir, repo::OpenMode::Create);
  std::map<std::string, oak::Object> objects;
  for (const auto& [id, cat, seed] : std::vector<std::tuple<std::string, std::string, int>>{
           {"mug0", "mug", 1}, {"mug1", "mug", 2}, {"knife0", "knife", 3}, {"knife1", "knife", 4}}) {
    oak::GenerateOptions g;
    g.id = id;
    g.target_vertices = 1500;
    objects[id] = oak::generate_object(cat, std::uint64_t(seed), g);
    r.add_object(objects[id]);
  }
  int k = 0;
  for (const Grasp& g : grasps()) {
    ink::Interaction x;
    x.id = g.id;
    x.object_id = g.object;
    x.intent = g.intent;
    x.hand.tsl = Eigen::Vector3d(0.01 * (k % 3), 0.09 + 0.005 * k, 0.02 * (k % 2));
    x.hand.pose(3 * 1 + 2) = 0.1 * k;  // a finger bent a little more each time
    if (g.source.empty()) {
      x.provenance.kind = ink::ProvenanceKind::Synthesised;
    } else {
      x.provenance.kind = ink::ProvenanceKind::Transferred;
      x.provenance.source_interaction = g.source;
    }
    r.add_interaction(x);
    ink::QualityMetrics q;
    q.set("penetration_depth", g.pen, "cm");
    q.set("intersection_volume", g.vol, "cm3");
    q.set("sim_displacement", g.disp, "cm");
    q.set("in_contact", g.contact, "");
    r.set_quality(x.id, q);
    // A contact map: the vertices above z = 0 in contact with the index region.
    const geom::Mesh& m = objects[g.object].mesh;
    ink::ContactMap cm;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const bool touch = m.V(v, 2) > 0.0;
      cm.region.push_back(touch ? 2 : -1);
      cm.contactness.push_back(touch ? 0.8 : 0.0);
    }
    r.store_contact(x.id, cm);
    ++k;
  }
  // A duplicate of a source grasp under another id: not distinct.
  ink::Interaction dup = r.load_interaction("s/mug/use");
  dup.id = "s/mug/use-again";
  dup.quality.reset();
  r.add_interaction(dup);
  r.add_handover_pair({"s/mug/out", "s/mug/recv"});
  // One source grasp the synthesis rejected itself, for two reasons.
  r.set_review("s/mug/use", {ink::ReviewStatus::Rejected, kSynthesisReviewer, "2026-01-01T00:00:00Z",
                             "penetrates 4.2 mm (limit 3.0); 3 regions in contact, thumb not (need 4 with the thumb)"});
  r.set_info("build.stage.oak",
             R"({"seconds": 1.5, "finished_at": "2026-01-01T00:00:00Z", "counts": {"objects_added": 4}})");
  r.set_info("build.stage.tink", R"({"seconds": 12.4, "counts": {"pairs_transferred": 4}})");
  return dir;
}

bool passes(const Grasp& g) { return g.pen <= 0.5 && g.disp <= 2.0 && g.contact >= 0.5; }

// Mean and population std of a field over the grasps of one group.
std::pair<double, double> stats(bool transferred, double Grasp::*field) {
  double sum = 0, sq = 0;
  int n = 0;
  for (const Grasp& g : grasps())
    if (g.source.empty() != transferred) sum += g.*field, ++n;
  const double mean = sum / n;
  for (const Grasp& g : grasps())
    if (g.source.empty() != transferred) sq += (g.*field - mean) * (g.*field - mean);
  return {mean, std::sqrt(sq / n)};
}

}  // namespace

TEST(Report, NumbersComeFromTheRepository) {
  const std::string dir = fill_repository(oakink::testing::temp_dir());
  const repo::Repository r = repo::Repository::open(dir);
  const ReportData d = summarise_repository(r);
  const auto& c = d.counts;
  EXPECT_EQ(c.objects, 4);
  EXPECT_EQ(c.categories, 2);
  EXPECT_EQ(c.interactions, 11);
  EXPECT_EQ(c.source_interactions, 7);
  EXPECT_EQ(c.transferred_interactions, 4);
  EXPECT_EQ(c.handover_pairs, 1);
  EXPECT_EQ(c.distinct_interactions, 10);  // the copy has the same object and hand
  EXPECT_EQ(c.per_category.at("mug").objects, 2);
  EXPECT_EQ(c.per_category.at("mug").source_objects, 1);
  EXPECT_EQ(c.per_category.at("mug").source_interactions, 5);
  EXPECT_EQ(c.per_category.at("knife").transferred_interactions, 2);
  EXPECT_EQ(c.source_per_intent.at("use"), 3);
  EXPECT_EQ(c.source_per_intent.at("receive"), 1);
  EXPECT_EQ(c.transferred_per_intent.at("use"), 2);
  EXPECT_EQ(c.transferred_per_intent.at("hand-out"), 0);
  EXPECT_EQ(c.per_provenance.at("synthesised"), 7);

  int src_pass = 0, dst_pass = 0;
  for (const Grasp& g : grasps()) (g.source.empty() ? src_pass : dst_pass) += passes(g) ? 1 : 0;
  EXPECT_EQ(d.source.interactions, 7);
  EXPECT_EQ(d.source.with_metrics, 6);  // the copy has none
  EXPECT_EQ(d.source.passing_filter, src_pass);
  EXPECT_EQ(d.transferred.with_metrics, 4);
  EXPECT_EQ(d.transferred.passing_filter, dst_pass);
  EXPECT_EQ(src_pass, 4);
  EXPECT_EQ(dst_pass, 2);
  for (bool transferred : {false, true}) {
    const QualityGroup& q = transferred ? d.transferred : d.source;
    EXPECT_NEAR(q.penetration_depth_cm.mean, stats(transferred, &Grasp::pen).first, 1e-12);
    EXPECT_NEAR(q.penetration_depth_cm.std, stats(transferred, &Grasp::pen).second, 1e-12);
    EXPECT_NEAR(q.intersection_volume_cm3.mean, stats(transferred, &Grasp::vol).first, 1e-12);
    EXPECT_NEAR(q.sim_displacement_cm.mean, stats(transferred, &Grasp::disp).first, 1e-12);
    EXPECT_NEAR(q.sim_displacement_cm.std, stats(transferred, &Grasp::disp).second, 1e-12);
  }
  // The failure breakdown: every criterion a grasp fails, and the synthesis' own rejections.
  for (bool transferred : {false, true}) {
    const QualityGroup& q = transferred ? d.transferred : d.source;
    int contact = 0, pen = 0, disp = 0;
    for (const Grasp& g : grasps())
      if (g.source.empty() != transferred) contact += g.contact < 0.5, pen += g.pen > 0.5, disp += g.disp > 2.0;
    auto n = [&](const char* k) { return q.failed_criteria.count(k) ? q.failed_criteria.at(k) : 0; };
    EXPECT_EQ(n("no contact"), contact);
    EXPECT_EQ(n("penetration"), pen);
    EXPECT_EQ(n("displacement"), disp);
    EXPECT_GT(contact + pen + disp, 0) << "the fixture has failing grasps in both groups";
  }
  EXPECT_EQ(d.source.synthesis_rejected.size(), 2u);
  EXPECT_EQ(d.source.synthesis_rejected.at("penetrates"), 1);
  EXPECT_EQ(d.source.synthesis_rejected.at("too few contacts"), 1);
  EXPECT_TRUE(d.transferred.synthesis_rejected.empty());
  ASSERT_EQ(d.stages.size(), 2u);
  EXPECT_EQ(d.stages[0].stage, "oak");
  EXPECT_DOUBLE_EQ(d.stages[0].seconds, 1.5);
  EXPECT_EQ(d.stages[1].stage, "tink");
  EXPECT_EQ(d.stages[1].counts.at("pairs_transferred"), 4);
}

TEST(Report, SynthesisFailuresAreCountedByTheCheckTheyName) {
  EXPECT_EQ(synthesis_failure_kinds(""), std::vector<std::string>{});
  EXPECT_EQ(synthesis_failure_kinds("penetrates 3.4 mm (limit 3.0)"), std::vector<std::string>{"penetrates"});
  EXPECT_EQ(synthesis_failure_kinds("joint limits exceeded by 6.0 deg; comes within 2.0 mm of the other hand (need 5.0)"),
            (std::vector<std::string>{"joint limits", "hands too close"}));
  EXPECT_EQ(synthesis_failure_kinds("the receiver's hand touches the giver's (0 mm)"),
            std::vector<std::string>{"hands too close"});
  EXPECT_EQ(synthesis_failure_kinds("something new"), std::vector<std::string>{"other"});
}

TEST(Report, WritesEverySectionAndValidPictures) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = fill_repository(tmp);
  const repo::Repository r = repo::Repository::open(dir);
  ReportOptions o;
  o.tile_px = 96;
  o.tsne_iterations = 200;
  const std::string out = tmp + "/report";
  const ReportResult res = write_report(r, out, o);
  EXPECT_EQ(res.html_path, out + "/index.html");
  const std::string html = oakink::testing::read_text(res.html_path),
                    md = oakink::testing::read_text(res.markdown_path);
  for (const std::string section : {"Dataset", "Grasp quality", "Objects, coloured by part", "Source grasps per intent",
                                    "Tink transfers (source beside target)", "Perceptual review", "Contact heat maps per category",
                                    "Hand poses (t-SNE)", "Timing per stage"}) {
    EXPECT_NE(html.find("<h2>" + section + "</h2>"), std::string::npos) << section;
    EXPECT_NE(md.find("## " + section), std::string::npos) << section;
  }
  // Numbers as computed above, formatted as the report does (2 decimals).
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", stats(false, &Grasp::pen).first);
  EXPECT_NE(md.find(buf), std::string::npos) << buf;
  std::snprintf(buf, sizeof buf, "%.2f", stats(true, &Grasp::disp).second);
  EXPECT_NE(md.find(buf), std::string::npos) << buf;
  EXPECT_NE(md.find("| source (recorded / synthesised) | 6 |"), std::string::npos);
  EXPECT_NE(md.find("4 / 6 (66.7%)"), std::string::npos);
  EXPECT_NE(md.find("2 / 4 (50.0%)"), std::string::npos);
  EXPECT_NE(md.find("| OakInk-Shape (paper) |  | 0.11 | 0.62 | 0.94 | 1.62 |"), std::string::npos);
  EXPECT_NE(md.find("| use | 3 | 2 | 5 |"), std::string::npos);
  EXPECT_NE(md.find("| handover pairs | 1 |"), std::string::npos);
  EXPECT_NE(md.find("| tink | 12.4 |"), std::string::npos);
  // Every picture the document names exists and is a PNG.
  for (const std::string name :
       {"objects.png", "grasps_use.png", "grasps_hold.png", "grasps_lift-up.png", "grasps_hand-out.png",
        "grasps_receive.png", "transfers.png", "heatmap_mug.png", "heatmap_knife.png", "tsne.png"}) {
    const std::string p = out + "/images/" + name;
    ASSERT_TRUE(fs::exists(p)) << p;
    const render::Image img = render::read_png(p);
    EXPECT_GT(img.width, 50) << p;
    EXPECT_GT(img.height, 50) << p;
    EXPECT_NE(html.find("images/" + name), std::string::npos) << name;
    EXPECT_NE(md.find("(images/" + name + ")"), std::string::npos) << name;
  }
  EXPECT_EQ(res.images.size(), 10u);
}

TEST(Report, PerceptualScoresPerProvenanceAsTableSixsLastRow) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = fill_repository(tmp);
  {
    auto w = repo::Repository::open(dir, repo::OpenMode::ReadWrite);
    std::string source, transferred;
    for (const auto& x : w.find_interactions())
      (x.provenance.kind == oakink::ink::ProvenanceKind::Transferred ? transferred : source) = x.id;
    ASSERT_FALSE(source.empty());
    ASSERT_FALSE(transferred.empty());
    w.add_survey_rating({source, "ann", 5, ""});
    w.add_survey_rating({source, "bob", 4, ""});
    w.add_survey_rating({transferred, "ann", 2, ""});
  }
  const repo::Repository r = repo::Repository::open(dir);
  ReportOptions o;
  o.tile_px = 64;
  o.tsne_iterations = 100;
  const std::string md = oakink::testing::read_text(write_report(r, tmp + "/report", o).markdown_path);
  EXPECT_NE(md.find("| transferred | 2.00 | 1 | 1 | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 4.50 | 2 | 1 | 2 |"), std::string::npos);
  EXPECT_NE(md.find("Tink's review of the transferred grasps"), std::string::npos);
}

// The embedding is exact (O(n^2)): more sources than its budget are subsampled too (a
// repository of 12,500 source grasps held the report in t-SNE for minutes and gigabytes).
TEST(Report, TsneKeepsToItsBudgetWhenTheSourcesExceedIt) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = fill_repository(tmp);  // 6 sources, 4 transfers
  const repo::Repository r = repo::Repository::open(dir);
  ReportOptions o;
  o.tile_px = 64;
  o.tsne_iterations = 50;
  o.max_tsne_points = 5;
  const ReportResult res = write_report(r, tmp + "/report", o);
  const std::string md = oakink::testing::read_text(res.markdown_path);
  EXPECT_NE(md.find(") of 5 hand poses"), std::string::npos) << md.substr(md.find("t-SNE (perplexity"), 200);
}

TEST(Report, EmptyRepositorySaysSo) {
  const std::string dir = oakink::testing::temp_dir() + "/empty";
  { repo::Repository::open(dir, repo::OpenMode::Create); }
  const repo::Repository r = repo::Repository::open(dir);
  const ReportResult res = write_report(r, dir + "/report");
  const std::string md = oakink::testing::read_text(res.markdown_path);
  EXPECT_NE(md.find("No objects."), std::string::npos);
  EXPECT_NE(md.find("No transferred grasps."), std::string::npos);
  EXPECT_NE(md.find("No build stage records"), std::string::npos);
  EXPECT_TRUE(res.images.empty());
}

TEST(Report, CommandWritesTheReportOfARepository) {
  const std::string tmp = oakink::testing::temp_dir();
  const std::string dir = fill_repository(tmp);
  const auto run = oakink::testing::run_oakink("report --no-progress --repo " + dir + " -o " + tmp + "/out");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find(tmp + "/out/index.html"), std::string::npos) << run.out;
  EXPECT_TRUE(fs::exists(tmp + "/out/README.md"));
  EXPECT_TRUE(fs::exists(tmp + "/out/images/tsne.png"));
}
