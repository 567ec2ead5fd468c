// The report's sections, in the order they appear (the numbers come from report_data.cpp, the
// document writer from report_document.cpp, the renderings from report_pictures.cpp).
#include "oakink/pipeline/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/pipeline/gen_build.hpp"
#include "oakink/pipeline/report_detail.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/pipeline/tsne.hpp"
#include "oakink/render/render.hpp"
#include "oakink/repo/review.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline {

using namespace report_detail;

namespace {

// What every section reads (the repository's objects and interactions, loaded once) and
// writes (the document, the pictures).
struct ReportContext {
  const repo::Repository& repo;
  const ReportOptions& options;
  const ReportData& data;
  ReportResult& result;
  fs::path images;
  std::vector<oak::Object> objects;           // records (no meshes)
  std::vector<ink::Interaction> interactions;
  std::map<std::string, const ink::Interaction*> by_id;
  ink::HandLayers layers;
  Progress& progress;
  Document doc;
  std::map<std::string, oak::Object> loaded;  // objects with their meshes, loaded on first use

  const oak::Object& object(const std::string& id) {
    auto it = loaded.find(id);
    if (it == loaded.end()) it = loaded.emplace(id, repo.load_object(id)).first;
    return it->second;
  }
  // Writes images/<name> and returns its path relative to the report.
  std::string save(const std::string& name, const render::Image& img) {
    const fs::path p = images / name;
    render::write_png(p.string(), img);
    result.images.push_back(p.string());
    return "images/" + name;
  }
};

void section_counts(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportData& d = ctx.data;
  const auto& c = d.counts;
  doc.heading("Dataset");
  doc.paragraph(std::to_string(c.objects) + " objects in " + std::to_string(c.categories) + " categories; " +
                std::to_string(c.interactions) + " interactions (" + std::to_string(c.source_interactions) +
                " recorded or synthesised, " + std::to_string(c.transferred_interactions) + " transferred by Tink), " +
                std::to_string(c.handover_pairs) + " handover pairs, " + std::to_string(c.distinct_interactions) +
                " distinct interactions.");
  {
    Table t{{"category", "objects", "source objects", "source interactions", "transferred interactions"}, {}};
    for (const auto& [name, cc] : c.per_category)
      t.rows.push_back({name, std::to_string(cc.objects), std::to_string(cc.source_objects),
                        std::to_string(cc.source_interactions), std::to_string(cc.transferred_interactions)});
    t.rows.push_back({"all", std::to_string(c.objects), "", std::to_string(c.source_interactions),
                      std::to_string(c.transferred_interactions)});
    doc.table(t);
  }
  {
    Table t{{"intent", "recorded / synthesised", "transferred", "all"}, {}};
    for (ink::Intent i : all_intents()) {
      const std::string n = ink::intent_name(i);
      const int s = c.source_per_intent.at(n), x = c.transferred_per_intent.at(n);
      t.rows.push_back({n, std::to_string(s), std::to_string(x), std::to_string(s + x)});
    }
    t.rows.push_back({"all", std::to_string(c.source_interactions), std::to_string(c.transferred_interactions),
                      std::to_string(c.interactions)});
    doc.table(t);
  }
  {
    Table t{{"provenance", "interactions"}, {}};
    for (const auto& [k, v] : c.per_provenance) t.rows.push_back({k, std::to_string(v)});
    t.rows.push_back({"handover pairs", std::to_string(c.handover_pairs)});
    t.rows.push_back({"distinct interactions", std::to_string(c.distinct_interactions)});
    doc.table(t);
  }

}

void section_quality(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportData& d = ctx.data;
  const ReportOptions& options = ctx.options;
  Progress& progress = ctx.progress;
  doc.heading("Grasp quality");
  doc.paragraph(
      "Penetration depth (cm), solid intersection volume (cm3) and simulation displacement (cm, mean and population "
      "std) of "
      "the interactions with stored metrics; the filter is the automatic one (penetration at most " +
      fmt(options.filter.max_penetration_cm) + " cm, displacement at most " +
      fmt(options.filter.max_sim_displacement_cm) + " cm" +
      (options.filter.require_contact ? ", hand in contact" : "") +
      "). The rows marked (paper) are the reference figures of the OakInk paper, Tab. 3, typed in for comparison.");
  {
    Table t{{"grasps", "n", "penetration depth (cm)", "intersection volume (cm3)", "sim. displacement mean (cm)",
             "sim. displacement std (cm)", "passing filter"},
            {}};
    for (const QualityGroup* g : {&d.source, &d.transferred, &d.scan_source, &d.scan_transferred}) {
      if (g->interactions == 0 && g != &d.source && g != &d.transferred) continue;
      const std::string share = g->with_metrics
                                    ? std::to_string(g->passing_filter) + " / " + std::to_string(g->with_metrics) +
                                          " (" + fmt(100.0 * g->passing_share(), 1) + "%)"
                                    : "-";
      auto m = [&](const MetricSummary& s, double v) { return s.n ? fmt(v) : std::string("-"); };
      const std::string label = g == &d.source        ? "source (recorded / synthesised)"
                                : g == &d.transferred ? "transferred (Tink)"
                                                      : g->name;
      t.rows.push_back({label,
                        std::to_string(g->with_metrics), m(g->penetration_depth_cm, g->penetration_depth_cm.mean),
                        m(g->intersection_volume_cm3, g->intersection_volume_cm3.mean),
                        m(g->sim_displacement_cm, g->sim_displacement_cm.mean),
                        m(g->sim_displacement_cm, g->sim_displacement_cm.std), share});
    }
    for (const auto& r : paper_quality_reference())
      t.rows.push_back({r.dataset, "", fmt(r.penetration_depth_cm), fmt(r.intersection_volume_cm3),
                        fmt(r.sim_displacement_mean_cm), fmt(r.sim_displacement_std_cm), ""});
    doc.table(t);
  }
  // Why grasps fail: each filter criterion, and the synthesis' own rejections.
  doc.paragraph(
      "Why grasps fail: grasps with metrics failing each criterion of the filter (one grasp can fail several), and "
      "source grasps the synthesis rejected itself, by the check it named.");
  {
    Table t{{"grasps", "with metrics", "no contact", "penetration", "displacement", "synthesis: penetrates",
             "synthesis: too few contacts", "synthesis: joint limits", "synthesis: hands too close"},
            {}};
    for (const QualityGroup* g : {&d.source, &d.transferred, &d.scan_source, &d.scan_transferred}) {
      if (g->interactions == 0 && g != &d.source && g != &d.transferred) continue;
      auto n = [](const std::map<std::string, int>& m, const char* k) {
        const auto it = m.find(k);
        return std::to_string(it == m.end() ? 0 : it->second);
      };
      t.rows.push_back({g->name, std::to_string(g->with_metrics), n(g->failed_criteria, "no contact"),
                        n(g->failed_criteria, "penetration"), n(g->failed_criteria, "displacement"),
                        n(g->synthesis_rejected, "penetrates"), n(g->synthesis_rejected, "too few contacts"),
                        n(g->synthesis_rejected, "joint limits"), n(g->synthesis_rejected, "hands too close")});
    }
    doc.table(t);
  }
  progress.advance(1, "tables");

}

void section_objects(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportOptions& options = ctx.options;
  const int px = ctx.options.tile_px;
  auto object = [&](const std::string& id) -> const oak::Object& { return ctx.object(id); };
  auto save = [&](const std::string& name, const render::Image& img) { return ctx.save(name, img); };
  const std::vector<oak::Object>& objects = ctx.objects;
  Progress& progress = ctx.progress;
  doc.heading("Objects, coloured by part");
  {
    std::vector<render::Image> tiles;
    // Round-robin over categories so the gallery shows every category first.
    std::map<std::string, std::vector<const oak::Object*>> per_cat;
    for (const auto& o : objects) per_cat[o.category].push_back(&o);
    for (std::size_t k = 0; int(tiles.size()) < options.max_gallery_objects; ++k) {
      bool any = false;
      for (const auto& [cat, list] : per_cat) {
        if (k >= list.size() || int(tiles.size()) >= options.max_gallery_objects) continue;
        any = true;
        const oak::Object& o = object(list[k]->id);
        std::string parts;
        for (const auto& p : o.parts) parts += (parts.empty() ? "" : ", ") + p.name;
        tiles.push_back(render::hand_object_view(o.mesh, nullptr, px, cat + "\n" + short_id(parts, 36), 30, 45));
      }
      if (!any) break;
    }
    if (!tiles.empty()) {
      const std::string rel =
          save("objects.png", render::tile(tiles, std::min<int>(int(tiles.size()), 6), render::Color(1, 1, 1), 3));
      doc.image(rel, std::to_string(tiles.size()) + " of " + std::to_string(objects.size()) +
                         " objects, each part in its own colour (part names under the category).");
    } else {
      doc.paragraph("No objects.");
    }
  }
  progress.advance(1, "objects");

}

void section_source_grasps(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportData& d = ctx.data;
  const int px = ctx.options.tile_px;
  auto object = [&](const std::string& id) -> const oak::Object& { return ctx.object(id); };
  auto save = [&](const std::string& name, const render::Image& img) { return ctx.save(name, img); };
  const ink::HandLayers& layers = ctx.layers;
  const std::vector<ink::Interaction>& interactions = ctx.interactions;
  Progress& progress = ctx.progress;
  doc.heading("Source grasps per intent");
  {
    bool any = false;
    for (ink::Intent intent : all_intents()) {
      // Up to six, one per category first, then more of the same categories.
      std::vector<const ink::Interaction*> chosen;
      std::set<std::string> cats_shown;
      for (int pass = 0; pass < 2; ++pass)
        for (const auto& x : interactions) {
          if (is_transferred(x) || x.intent != intent || chosen.size() >= 6) continue;
          if (std::find(chosen.begin(), chosen.end(), &x) != chosen.end()) continue;
          const std::string& cat = object(x.object_id).category;
          if (pass == 0 && !cats_shown.insert(cat).second) continue;
          chosen.push_back(&x);
        }
      std::vector<render::Image> tiles;
      for (const auto* x : chosen) {
        const geom::Mesh h = ink::hand_mesh(layers.get(x->hand.side), x->hand);
        tiles.push_back(render::hand_object_two_views(object(x->object_id).mesh, &h, px,
                                  object(x->object_id).category + " / " + ink::intent_name(intent)));
      }
      if (tiles.empty()) continue;
      any = true;
      const std::string rel =
          save("grasps_" + ink::intent_name(intent) + ".png", render::tile(tiles, 6, render::Color(1, 1, 1), 3));
      doc.image(rel, "Intent " + ink::intent_name(intent) + ": " +
                         std::to_string(d.counts.source_per_intent.at(ink::intent_name(intent))) + " source grasps, " +
                         std::to_string(tiles.size()) + " shown, each from the front and from behind.");
    }
    if (!any) doc.paragraph("No source grasps.");
  }
  progress.advance(1, "grasps");

}

void section_transfers(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportData& d = ctx.data;
  const ReportOptions& options = ctx.options;
  const int px = ctx.options.tile_px;
  auto object = [&](const std::string& id) -> const oak::Object& { return ctx.object(id); };
  auto save = [&](const std::string& name, const render::Image& img) { return ctx.save(name, img); };
  const ink::HandLayers& layers = ctx.layers;
  const std::vector<ink::Interaction>& interactions = ctx.interactions;
  const std::map<std::string, const ink::Interaction*>& by_id = ctx.by_id;
  Progress& progress = ctx.progress;
  doc.heading("Tink transfers (source beside target)");
  {
    std::vector<render::Image> rows;
    // Candidates per category (one per target object and intent), then taken round-robin over
    // the categories so that every category shows up before any shows twice.
    std::map<std::string, std::vector<const ink::Interaction*>> per_category;
    std::set<std::string> seen;
    for (const auto& x : interactions) {
      if (!is_transferred(x) || !by_id.count(x.provenance.source_interaction)) continue;
      if (!seen.insert(x.object_id + "/" + ink::intent_name(x.intent)).second) continue;
      per_category[object(x.object_id).category].push_back(&x);
    }
    std::vector<const ink::Interaction*> picked;
    for (std::size_t round = 0; int(picked.size()) < options.max_transfers; ++round) {
      bool any_left = false;
      for (const auto& [cat, list] : per_category) {
        if (round >= list.size() || int(picked.size()) >= options.max_transfers) continue;
        any_left = true;
        picked.push_back(list[round]);
      }
      if (!any_left) break;
    }
    for (const ink::Interaction* xp : picked) {
      const ink::Interaction& x = *xp;
      const ink::Interaction& s = *by_id.find(x.provenance.source_interaction)->second;
      const geom::Mesh hs = ink::hand_mesh(layers.get(s.hand.side), s.hand);
      const geom::Mesh ht = ink::hand_mesh(layers.get(x.hand.side), x.hand);
      std::string verdict;
      if (x.quality) {
        const std::string why = filter_failure(*x.quality, options.filter);
        verdict = why.empty() ? "passes filter" : "fails filter";
      }
      rows.push_back(render::tile(
          {render::hand_object_two_views(object(s.object_id).mesh, &hs, px, "source: " + short_id(s.object_id, 30)),
           render::hand_object_two_views(object(x.object_id).mesh, &ht, px,
                     "target: " + short_id(x.object_id, 30) + "\n" + ink::intent_name(x.intent) + ", " + verdict)},
          2, render::Color(1, 1, 1), 3));
    }
    if (!rows.empty()) {
      const std::string rel = save("transfers.png", render::tile(rows, 3, render::Color(0.85f, 0.85f, 0.85f), 6));
      doc.image(rel, std::to_string(rows.size()) + " of " + std::to_string(d.counts.transferred_interactions) +
                         " transferred grasps, each beside its source grasp, from the front and from behind.");
    } else {
      doc.paragraph("No transferred grasps.");
    }
  }
  progress.advance(1, "transfers");

}

// The objects that are not from the procedural library (a user's scans): each with its parts,
// a grasp of every intent synthesised on it and a transfer onto it, all from two sides.
void section_scans(ReportContext& ctx) {
  std::vector<const oak::Object*> scans;
  for (const auto& o : ctx.objects)
    if (o.source != oak::Source::Procedural) scans.push_back(&o);
  if (scans.empty()) {
    ctx.progress.advance(1, "scans");  // none: the section is done
    return;
  }
  Document& doc = ctx.doc;
  const int px = ctx.options.tile_px;
  doc.heading("Scans (objects not from the library)");
  const ReportData& d = ctx.data;
  doc.paragraph(std::to_string(scans.size()) + " objects; " + std::to_string(d.scan_source.interactions) +
                " grasps synthesised on them (" + std::to_string(d.scan_source.passing_filter) + " of " +
                std::to_string(d.scan_source.with_metrics) + " measured pass the filter) and " +
                std::to_string(d.scan_transferred.interactions) + " transferred to them (" +
                std::to_string(d.scan_transferred.passing_filter) + " of " +
                std::to_string(d.scan_transferred.with_metrics) +
                " pass); their rows in the quality table above. Per scan: its parts, then per intent its first "
                "stored grasp, then the first transfer onto it; front above, behind below.");
  auto verdict = [&](const ink::Interaction& i) -> std::string {
    if (i.review.status == ink::ReviewStatus::Rejected && i.review.reviewer == kSynthesisReviewer)
      return "rejected by synthesis";
    if (!i.quality) return "not measured";
    return filter_failure(*i.quality, ctx.options.filter).empty() ? "passes filter" : "fails filter";
  };
  for (const oak::Object* rec : scans) {
    const oak::Object& o = ctx.object(rec->id);
    std::vector<render::Image> tiles;
    std::string parts;
    for (const auto& p : o.parts) parts += (parts.empty() ? "" : ", ") + p.name;
    tiles.push_back(render::hand_object_two_views(o.mesh, nullptr, px, short_id(o.id, 30) + "\n" + std::to_string(o.parts.size()) + " parts"));
    const ink::Interaction* transfer = nullptr;
    for (const auto& i : ctx.interactions)
      if (i.object_id == o.id && is_transferred(i)) {
        transfer = &i;
        break;
      }
    for (ink::Intent intent : {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut}) {
      for (const auto& i : ctx.interactions) {
        if (i.object_id != o.id || is_transferred(i) || i.intent != intent) continue;
        const geom::Mesh h = ink::hand_mesh(ctx.layers.get(i.hand.side), i.hand);
        tiles.push_back(render::hand_object_two_views(o.mesh, &h, px, ink::intent_name(intent) + ", " + verdict(i)));
        break;
      }
    }
    if (transfer) {
      const geom::Mesh h = ink::hand_mesh(ctx.layers.get(transfer->hand.side), transfer->hand);
      tiles.push_back(render::hand_object_two_views(o.mesh, &h, px,
                                "transferred, " + ink::intent_name(transfer->intent) + "\n" + verdict(*transfer)));
    }
    const std::string rel =
        ctx.save("scan_" + oak::slug(o.id) + ".png", render::tile(tiles, int(tiles.size()), render::Color(1, 1, 1), 3));
    doc.image(rel, o.id + " (" + o.category + "): parts " + parts + "; grasps on it.");
  }
  ctx.progress.advance(1, "scans");
}

void section_heat_maps(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const int px = ctx.options.tile_px;
  auto object = [&](const std::string& id) -> const oak::Object& { return ctx.object(id); };
  auto save = [&](const std::string& name, const render::Image& img) { return ctx.save(name, img); };
  const std::vector<ink::Interaction>& interactions = ctx.interactions;
  const repo::Repository& repo = ctx.repo;
  Progress& progress = ctx.progress;
  doc.heading("Contact heat maps per category");
  {
    // Per category: the object with the most stored contacts of source grasps, and the one
    // with the most of transferred grasps.
    std::map<std::string, std::map<std::string, std::vector<ink::ContactMap>>> maps[2];
    for (const auto& x : interactions) {
      const auto sc = repo.find_contact(x.id);
      if (!sc) continue;
      const int k = is_transferred(x) ? 1 : 0;
      maps[k][object(x.object_id).category][x.object_id].push_back(sc->map);
    }
    std::set<std::string> cats;
    for (const auto& m : maps)
      for (const auto& [cat, _] : m) cats.insert(cat);
    bool any = false;
    for (const auto& cat : cats) {
      std::vector<render::Image> tiles;
      for (int k = 0; k < 2; ++k) {
        auto it = maps[k].find(cat);
        if (it == maps[k].end()) continue;
        const auto best = std::max_element(it->second.begin(), it->second.end(), [](const auto& a, const auto& b) {
          return a.second.size() < b.second.size();
        });
        const oak::Object& o = object(best->first);
        std::vector<ink::ContactMap> ok;
        for (const auto& m : best->second)
          if (m.size() == o.mesh.num_vertices()) ok.push_back(m);
        if (ok.empty()) continue;
        ink::HeatmapRenderOptions ho;
        ho.size_px = px;
        ho.views = 2;
        ho.elevation_deg = 55;  // flat objects (knives, pans) are seen from above
        ho.caption = cat + (k == 0 ? " source object" : " target object") + ", " + std::to_string(ok.size()) +
                     (k == 0 ? " source grasps" : " transferred grasps");
        tiles.push_back(ink::render_heatmap(o.mesh, ink::contact_frequency(ok, ink::kTouchContactness), ho));
      }
      if (tiles.empty()) continue;
      any = true;
      const std::string rel =
          save("heatmap_" + oak::slug(cat) + ".png", render::tile(tiles, 2, render::Color(1, 1, 1), 6));
      doc.image(rel, cat + ": share of grasps touching each point, i.e. within about 5 mm of the hand (contactness >= 0.8; light grey never, dark red always).");
    }
    if (!any) doc.paragraph("No stored contacts.");
  }
  progress.advance(1, "heat maps");

}

void section_t_sne(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportOptions& options = ctx.options;
  auto object = [&](const std::string& id) -> const oak::Object& { return ctx.object(id); };
  auto save = [&](const std::string& name, const render::Image& img) { return ctx.save(name, img); };
  const ink::HandLayers& layers = ctx.layers;
  const std::vector<ink::Interaction>& interactions = ctx.interactions;
  Progress& progress = ctx.progress;
  doc.heading("Hand poses (t-SNE)");
  {
    // 21 keypoints (object frame, cm) per grasp; colour = the source grasp (a transferred grasp
    // takes its source's colour). Sources are kept whole; transfers subsampled evenly.
    std::vector<const ink::Interaction*> pts;
    std::vector<const ink::Interaction*> transferred;
    for (const auto& x : interactions) (is_transferred(x) ? transferred : pts).push_back(&x);
    const std::size_t room = std::size_t(std::max(0, options.max_tsne_points - int(pts.size())));
    if (transferred.size() <= room) {
      pts.insert(pts.end(), transferred.begin(), transferred.end());
    } else if (room > 0) {
      for (std::size_t k = 0; k < room; ++k) pts.push_back(transferred[k * transferred.size() / room]);
    }
    // More sources than the budget (the embedding is exact, O(n^2) in time and memory: 12,500
    // points took minutes and gigabytes): those too are subsampled evenly.
    const std::size_t cap = std::size_t(std::max(5, options.max_tsne_points));
    if (pts.size() > cap) {
      std::vector<const ink::Interaction*> kept;
      for (std::size_t k = 0; k < cap; ++k) kept.push_back(pts[k * pts.size() / cap]);
      pts.swap(kept);
    }
    if (pts.size() >= 5) {
      // The palette has kPaletteSize colours: that many sources, taken from the categories in
      // turn, get one each; the other sources and their transfers are grey.
      std::map<std::string, std::vector<std::string>> sources_of;
      for (const auto* x : pts)
        if (!is_transferred(*x)) sources_of[object(x->object_id).category].push_back(x->id);
      std::map<std::string, int> colour;
      for (std::size_t k = 0; int(colour.size()) < render::kPaletteSize; ++k) {
        bool any = false;
        for (const auto& [cat, ids] : sources_of)
          if (k < ids.size() && int(colour.size()) < render::kPaletteSize) {
            colour.emplace(ids[k], int(colour.size()));
            any = true;
          }
        if (!any) break;
      }
      int sources_total = 0;
      for (const auto& [cat, ids] : sources_of) sources_total += int(ids.size());
      Eigen::MatrixXd X(int(pts.size()), 63);
      std::vector<int> group;
      std::vector<bool> big;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const hand::HandOutput h = ink::pose_hand(layers.get(pts[i]->hand.side), pts[i]->hand);
        for (int k = 0; k < 21; ++k)
          for (int a = 0; a < 3; ++a) X(int(i), 3 * k + a) = 100.0 * h.keypoints(k, a);
        const std::string src = is_transferred(*pts[i]) ? pts[i]->provenance.source_interaction : pts[i]->id;
        auto it = colour.find(src);
        group.push_back(it == colour.end() ? -1 : it->second);
        big.push_back(!is_transferred(*pts[i]) && it != colour.end());
      }
      TsneOptions to;
      to.iterations = options.tsne_iterations;
      to.perplexity = std::min(30.0, std::max(2.0, double(pts.size()) / 10.0));
      // The learning rate scikit-learn picks ("auto"): small sets need small steps.
      to.learning_rate = std::max(double(pts.size()) / (4.0 * to.early_exaggeration), 50.0);
      const TsneResult r = tsne(X, to);
      render::Image img = scatter(r.embedding, group, big, 640);
      const std::string rel =
          save("tsne.png", render::add_caption(img, "t-SNE of 21 hand keypoints, colour = source grasp",
                                               render::Color(0, 0, 0), render::Color(1, 1, 1), 2));
      doc.image(rel,
                "t-SNE (perplexity " + fmt(to.perplexity, 1) + ", KL " + fmt(r.kl_divergence, 3) + ") of " +
                    std::to_string(pts.size()) + " hand poses (21 keypoints, object frame): large ringed dots are " +
                    std::to_string(colour.size()) + " of the " + std::to_string(sources_total) +
                    " source grasps, small dots the transferred grasps in their source's colour" +
                    (int(colour.size()) < sources_total ? " (grey: the other sources and their transfers)." : "."));
    } else {
      doc.paragraph("Too few interactions for an embedding (" + std::to_string(pts.size()) + ").");
    }
  }
  progress.advance(1, "t-SNE");

}

// The gen stage's evaluation (gen_build.hpp), when the repository has a generator.
void section_generation(ReportContext& ctx) {
  const fs::path dir = fs::path(repository_generator_dir(ctx.repo)) / "eval";
  if (!fs::exists(dir / "eval.json")) return;
  std::ifstream in(dir / "eval.json");
  const json j = json::parse(in, nullptr, false);
  if (!j.is_object() || !j.contains("rows")) return;
  Document& doc = ctx.doc;
  doc.heading("Grasp generation (GraspGen trained on this repository)");
  doc.paragraph(j.value("model", std::string()) + ". Evaluated on the " + j.value("split", std::string()) +
                " objects (" + std::to_string(j["objects"].size()) +
                ", never seen in training): grasps sampled per object and measured as the repository's "
                "own; paper rows are the paper's numbers on OakInk-Shape (MANO, 183 test objects), for "
                "comparison only. Files: " + repository_generator_dir(ctx.repo) + ".");
  doc.paragraph("Read these grasps as a check of the pipeline, not of the method: the paper's GrabNet learnt "
                "from 30,394 grasps over 268 epochs (about 31,600 steps per network), this generator from the "
                "train split above in a few minutes of CPU time. At this size CoarseNet's posterior collapses to "
                "the prior, so the samples of an object are nearly the same grasp (the cluster size column), "
                "and they cut into the object (RefineNet's correction heads start at zero, docs/gen.md "
                "section 16; with PyTorch's initialisation it throws the hands away at this size). "
                "`oakink gen train --epochs N` trains longer; docs/gen.md "
                "section 14 has the measurements. The row \"+ test-time fit\" is not the network alone: each "
                "sampled hand refined by the synthesis energy (contact with the Oak targets of hold, no "
                "penetration, joint limits; docs/gen.md section 16).");
  Table t;
  t.header = {"grasps", "n", "penetration depth (cm)", "intersection volume (cm^3)", "sim displacement mean (cm)",
              "std (cm)", "contact ratio", "diversity entropy", "cluster size (cm)"};
  auto opt = [](const json& v) { return v.is_null() ? std::string("-") : fmt(v.get<double>()); };
  for (const json& r : j["rows"])
    t.rows.push_back({r.value("label", std::string()), r["grasps"].is_null() ? std::string("") : r["grasps"].dump(),
                      fmt(r["penetration_depth_cm"].get<double>()), fmt(r["intersection_volume_cm3"].get<double>()),
                      fmt(r["sim_displacement_cm_mean"].get<double>()), fmt(r["sim_displacement_cm_std"].get<double>()),
                      opt(r["contact_ratio"]), opt(r["diversity_entropy"]), opt(r["diversity_cluster_size_cm"])});
  doc.table(t);
  if (fs::exists(dir / "eval.png")) {
    const render::Image img = render::read_png((dir / "eval.png").string());
    doc.image(ctx.save("generated_grasps.png", img),
              "Generated grasps on held-out objects (two per object, front and back), beside a repository grasp");
  }
}

// The perceptual survey's answers per provenance (`oakink serve --review NAME`), as the last
// row of the paper's Table 6, and the state of Tink's review.
void section_review(ReportContext& ctx) {
  Document& doc = ctx.doc;
  doc.heading("Perceptual review");
  const std::vector<repo::RatingSummary> rows = ctx.repo.rating_summary();
  std::map<std::string, int> transfer_status;
  for (const ink::Interaction& x : ctx.interactions)
    if (is_transferred(x)) ++transfer_status[ink::review_status_name(x.review.status)];
  if (rows.empty()) {
    doc.paragraph("No survey answers yet. `oakink serve --repo " + ctx.repo.root() +
                  " --review NAME` shows each grasp in four views and in 3D and asks how much the reviewer agrees "
                  "that \"the hand is interacting naturally with the object\" (1 strongly disagree to 5 strongly "
                  "agree, the paper's supplementary D).");
  } else {
    doc.paragraph("Mean answer (1 strongly disagree to 5 strongly agree) to \"the hand is interacting naturally with "
                  "the object\", per provenance: the last row of the paper's Table 6. The paper's scores (3.66 "
                  "GrabNet, 4.03 HoverGen, 3.86 to 3.98 IntGen, on OakInk-Shape with its own volunteers) are "
                  "typed in for comparison only.");
    Table t{{"provenance", "mean score (1-5)", "answers", "grasps rated", "reviewers"}, {}};
    for (const repo::RatingSummary& r : rows)
      t.rows.push_back({r.provenance, fmt(r.mean_score), std::to_string(r.ratings), std::to_string(r.interactions),
                        std::to_string(r.reviewers)});
    doc.table(t);
  }
  if (!transfer_status.empty()) {
    std::string required = std::to_string(repo::kDefaultRequiredReviewers);
    try {
      required = std::to_string(repo::required_reviewers(ctx.repo));
    } catch (const ConsistencyError& e) {
      required += " (" + std::string(e.what()) + ")";
    }
    std::string text = "Tink's review of the transferred grasps (rejected by the automatic filter or a reviewer; "
                       "accepted by " + required + " reviewers with no rejection):";
    for (const auto& [status, n] : transfer_status) text += " " + status + " " + std::to_string(n) + ",";
    text.back() = '.';
    doc.paragraph(text);
  }
}

void section_timing(ReportContext& ctx) {
  Document& doc = ctx.doc;
  const ReportData& d = ctx.data;
  doc.heading("Timing per stage");
  if (d.stages.empty()) {
    doc.paragraph("No build stage records (this repository was not built by oakink build-repo).");
  } else {
    Table t{{"stage", "seconds", "finished (UTC)", "counts"}, {}};
    double total = 0;
    for (const auto& s : d.stages) {
      t.rows.push_back({s.stage, fmt(s.seconds, 1), s.finished_at, stage_summary(s.counts)});
      total += s.seconds;
    }
    t.rows.push_back({"all recorded", fmt(total, 1), "", ""});
    doc.table(t);
  }

}

}  // namespace

ReportResult write_report(const repo::Repository& repo, const std::string& out_dir, const ReportOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  ReportResult result;
  result.data = summarise_repository(repo, options.filter);
  const fs::path out(out_dir), images = out / "images";
  std::error_code ec;
  fs::create_directories(images, ec);
  if (ec) throw IOError("cannot create report folder '" + images.string() + "': " + ec.message());
  // Pictures of an earlier report would mislead: start the folder afresh.
  for (const auto& e : fs::directory_iterator(images))
    if (e.path().extension() == ".png") fs::remove(e.path());

  const ink::OwnedHandLayers hands = ink::hand_layers_from_spec(options.model);
  Progress progress("report", 7, options.progress);
  ReportContext ctx{repo, options, result.data, result, images, repo.find_objects(), repo.find_interactions(), {},
                  hands.get(), progress, {}, {}};
  for (const auto& i : ctx.interactions) ctx.by_id[i.id] = &i;

  ctx.doc.html
      << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>oakink knowledge repository "
         "report</title>\n"
      << "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
      << "table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #bbb;padding:3px "
         "8px;text-align:right}"
      << "th:first-child,td:first-child{text-align:left}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
      << "figure{margin:0.5em 0 1.5em}figcaption{font-size:90%;color:#555}</style></head><body>\n";
  ctx.doc.md << "# oakink knowledge repository report\n\n";
  ctx.doc.html << "<h1>oakink knowledge repository report</h1>\n";
  ctx.doc.paragraph("Repository " + ctx.repo.root() + " (schema " + std::to_string(ctx.repo.schema_version()) +
                "), report written " + repo::utc_now() +
                ". Every number and picture below is computed from this repository.");

  section_counts(ctx);
  section_quality(ctx);
  section_objects(ctx);
  section_source_grasps(ctx);
  section_transfers(ctx);
  section_generation(ctx);
  section_review(ctx);
  section_scans(ctx);
  section_heat_maps(ctx);
  section_t_sne(ctx);
  section_timing(ctx);
  ctx.doc.html << "</body></html>\n";
  progress.finish();

  result.html_path = (out / "index.html").string();
  result.markdown_path = (out / "README.md").string();
  write_text(result.html_path, ctx.doc.html.str());
  write_text(result.markdown_path, ctx.doc.md.str());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace oakink::pipeline
