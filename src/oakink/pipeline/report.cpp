#include "oakink/pipeline/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <map>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/pipeline/synth_batch.hpp"
#include "oakink/pipeline/tsne.hpp"
#include "oakink/render/render.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline {

const std::vector<PaperQualityReference>& paper_quality_reference() {
  // OakInk paper (Yang et al., CVPR 2022), Tab. 3, as listed in FACTS.md section 7.
  static const std::vector<PaperQualityReference> table{
      {"OakInk-Shape (paper)", 0.11, 0.62, 0.94, 1.62},
      {"OakInk-Core (paper)", 0.18, 1.03, 0.98, 1.74},
      {"GRAB (paper)", 2.53, 7.61, 2.04, 3.17},
      {"HO3D (paper)", 1.16, 2.08, 1.91, 2.88},
  };
  return table;
}

namespace {

const std::vector<std::string>& stage_order() {
  static const std::vector<std::string> s{"oak", "ink", "tink", "quality", "report"};
  return s;
}

const std::vector<ink::Intent>& all_intents() {
  static const std::vector<ink::Intent> v{ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp,
                                          ink::Intent::HandOut, ink::Intent::Receive};
  return v;
}

bool is_transferred(const ink::Interaction& x) { return x.provenance.kind == ink::ProvenanceKind::Transferred; }

MetricSummary summarise(const std::vector<double>& v) {
  MetricSummary s;
  s.n = int(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  double sq = 0;
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(sq / double(v.size()));
  return s;
}

}  // namespace

std::vector<std::string> synthesis_failure_kinds(const std::string& failure) {
  std::vector<std::string> kinds;
  auto has = [&](const char* w) { return failure.find(w) != std::string::npos; };
  if (has("penetrates")) kinds.push_back("penetrates");
  if (has("regions in contact")) kinds.push_back("too few contacts");
  if (has("joint limits")) kinds.push_back("joint limits");
  if (has("other hand") || has("giver")) kinds.push_back("hands too close");
  if (kinds.empty() && !failure.empty()) kinds.push_back("other");
  return kinds;
}

namespace {

QualityGroup quality_group(const std::string& name, const std::vector<const ink::Interaction*>& xs,
                           const FilterOptions& filter) {
  QualityGroup g;
  g.name = name;
  g.interactions = int(xs.size());
  std::vector<double> pen, vol, disp;
  for (const auto* x : xs) {
    if (x->review.status == ink::ReviewStatus::Rejected && x->review.reviewer == kSynthesisReviewer)
      for (const auto& k : synthesis_failure_kinds(x->review.comment)) g.synthesis_rejected[k]++;
    if (!x->quality) continue;
    g.with_metrics++;
    const auto failed = filter_failed_criteria(*x->quality, filter);
    if (failed.empty()) g.passing_filter++;
    for (const auto& k : failed) g.failed_criteria[k]++;
    if (const auto* m = x->quality->find("penetration_depth")) pen.push_back(m->value);
    if (const auto* m = x->quality->find("intersection_volume")) vol.push_back(m->value);
    if (const auto* m = x->quality->find("sim_displacement")) disp.push_back(m->value);
  }
  g.penetration_depth_cm = summarise(pen);
  g.intersection_volume_cm3 = summarise(vol);
  g.sim_displacement_cm = summarise(disp);
  return g;
}

std::string fmt(double v, int digits = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// A small table written both as HTML and as Markdown.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string html() const {
    std::ostringstream o;
    o << "<table><thead><tr>";
    for (const auto& h : header) o << "<th>" << html_escape(h) << "</th>";
    o << "</tr></thead><tbody>\n";
    for (const auto& r : rows) {
      o << "<tr>";
      for (const auto& c : r) o << "<td>" << html_escape(c) << "</td>";
      o << "</tr>\n";
    }
    o << "</tbody></table>\n";
    return o.str();
  }
  std::string markdown() const {
    std::ostringstream o;
    o << "|";
    for (const auto& h : header) o << " " << h << " |";
    o << "\n|";
    for (std::size_t i = 0; i < header.size(); ++i) o << (i == 0 ? "---|" : "---:|");
    o << "\n";
    for (const auto& r : rows) {
      o << "|";
      for (const auto& c : r) o << " " << c << " |";
      o << "\n";
    }
    return o.str();
  }
};

// The report document: sections of text, tables and pictures, written twice.
struct Document {
  std::ostringstream html, md;
  void heading(const std::string& text, int level = 2) {
    html << "<h" << level << ">" << html_escape(text) << "</h" << level << ">\n";
    md << "\n" << std::string(std::size_t(level), '#') << " " << text << "\n\n";
  }
  void paragraph(const std::string& text) {
    html << "<p>" << html_escape(text) << "</p>\n";
    md << text << "\n\n";
  }
  void table(const Table& t) {
    html << t.html();
    md << t.markdown() << "\n";
  }
  void image(const std::string& rel, const std::string& caption) {
    html << "<figure><img src=\"" << html_escape(rel) << "\" alt=\"" << html_escape(caption) << "\"><figcaption>"
         << html_escape(caption) << "</figcaption></figure>\n";
    md << "![" << caption << "](" << rel << ")\n\n*" << caption << "*\n\n";
  }
};

const render::Color kSkin(0.93f, 0.76f, 0.64f);

// One view of the object coloured by part, with the hand when given.
render::Image picture(const geom::Mesh& object, const geom::Mesh* hand_mesh, int size, const std::string& caption,
                      double azimuth_deg = 30, double elevation_deg = 25) {
  render::Scene scene;
  scene.add(object, object.labels.empty() ? render::Coloring::Uniform : render::Coloring::Label);
  if (hand_mesh) scene.add(*hand_mesh, render::Coloring::Uniform).color = kSkin;
  const render::Intrinsics K = render::intrinsics_from_fov(size, size, 40.0);
  const render::Camera cam =
      render::orbit_camera(K, render::bounding_sphere(scene.meshes()), azimuth_deg, elevation_deg);
  render::RenderOptions ro;
  ro.supersample = 2;
  render::Image img = render::render(scene, cam, ro);
  return caption.empty() ? img : render::add_caption(img, caption, render::Color(0, 0, 0), render::Color(1, 1, 1), 1);
}

std::string short_id(const std::string& id, std::size_t max = 34) {
  if (id.size() <= max) return id;
  return "..." + id.substr(id.size() - (max - 3));
}

// Scatter plot of a 2-D embedding: colour per group (light grey for group -1, drawn first);
// `big` points drawn larger with a ring.
render::Image scatter(const Eigen::MatrixXd& Y, const std::vector<int>& group, const std::vector<bool>& big, int size) {
  render::Image img = render::Image::filled(size, size, render::Color(1, 1, 1));
  const int margin = 16;
  // Framed around the median; the scale follows the bulk of the points (1.5 times the 90th
  // percentile of their distance to the median), farther outliers sit on the frame.
  const int n = int(Y.rows());
  Eigen::Vector2d mid;
  for (int a = 0; a < 2; ++a) {
    std::vector<double> v(Y.col(a).data(), Y.col(a).data() + n);
    std::nth_element(v.begin(), v.begin() + n / 2, v.end());
    mid[a] = v[std::size_t(n / 2)];
  }
  std::vector<double> dist;
  for (int i = 0; i < n; ++i) dist.push_back(std::max(std::abs(Y(i, 0) - mid.x()), std::abs(Y(i, 1) - mid.y())));
  std::vector<double> sorted = dist;
  std::sort(sorted.begin(), sorted.end());
  const double p90 = sorted[std::size_t(std::min(n - 1, int(0.9 * n)))];
  const double half = std::max(1e-9, std::min(sorted.back(), 1.5 * p90));
  const double span = 2 * half;
  auto disc = [&](double cx, double cy, double r, const render::Color& c) {
    for (int v = int(cy - r) - 1; v <= int(cy + r) + 1; ++v)
      for (int u = int(cx - r) - 1; u <= int(cx + r) + 1; ++u)
        if (u >= 0 && v >= 0 && u < size && v < size &&
            (u + 0.5 - cx) * (u + 0.5 - cx) + (v + 0.5 - cy) * (v + 0.5 - cy) <= r * r)
          img.set(u, v, c);
  };
  // Frame.
  render::fill_rect(img, margin / 2, margin / 2, size - margin, 1, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, margin / 2, size - margin / 2, size - margin, 1, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, margin / 2, margin / 2, 1, size - margin, render::Color(0.6f, 0.6f, 0.6f));
  render::fill_rect(img, size - margin / 2, margin / 2, 1, size - margin, render::Color(0.6f, 0.6f, 0.6f));
  const double scale = (size - 2.0 * margin) / span;
  auto at = [&](int i) {
    const double lim = size / 2.0 - margin / 2.0;
    return Eigen::Vector2d(size / 2.0 + std::clamp((Y(i, 0) - mid.x()) * scale, -lim, lim),
                           size / 2.0 - std::clamp((Y(i, 1) - mid.y()) * scale, -lim, lim));
  };
  for (int pass = 0; pass < 3; ++pass)  // grey first, then coloured small points, sources on top
    for (int i = 0; i < int(Y.rows()); ++i) {
      const bool grey = group[std::size_t(i)] < 0;
      if ((pass == 0) != grey || (!grey && big[std::size_t(i)] != (pass == 2))) continue;
      const Eigen::Vector2d p = at(i);
      const render::Color c = grey ? render::Color(0.8f, 0.8f, 0.8f) : render::palette_color(group[std::size_t(i)]);
      if (pass == 2) {
        disc(p.x(), p.y(), 6.5, render::Color(0, 0, 0));
        disc(p.x(), p.y(), 5.0, c);
      } else {
        disc(p.x(), p.y(), 3.0, c);
      }
    }
  return img;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw IOError("cannot write '" + path.string() + "'");
}

std::string stage_summary(const json& counts) {
  std::string s;
  if (!counts.is_object()) return s;
  for (const auto& [k, v] : counts.items()) {
    if (!v.is_number() && !v.is_string() && !v.is_boolean()) continue;
    const std::string value = v.is_string()         ? v.get<std::string>()
                              : v.is_number_float() ? fmt(v.get<double>(), 1)
                                                    : v.dump();
    s += (s.empty() ? "" : ", ") + k + " " + value;
  }
  return s;
}

}  // namespace

ReportData summarise_repository(const repo::Repository& repo, const FilterOptions& filter) {
  ReportData d;
  const auto objects = repo.find_objects();
  const auto interactions = repo.find_interactions();
  auto& c = d.counts;
  c.objects = int(objects.size());
  std::map<std::string, std::string> category_of;
  for (const auto& o : objects) {
    c.per_category[o.category].objects++;
    category_of[o.id] = o.category;
  }
  c.categories = int(c.per_category.size());
  for (ink::Intent i : all_intents()) {
    c.source_per_intent[ink::intent_name(i)] = 0;
    c.transferred_per_intent[ink::intent_name(i)] = 0;
  }
  std::set<std::string> source_objects;
  std::set<std::pair<std::string, std::vector<double>>> distinct;
  std::vector<const ink::Interaction*> src, dst;
  for (const auto& x : interactions) {
    c.interactions++;
    c.per_provenance[ink::provenance_name(x.provenance.kind)]++;
    CategoryCounts& cc = c.per_category[category_of.count(x.object_id) ? category_of[x.object_id] : x.category];
    if (is_transferred(x)) {
      c.transferred_interactions++;
      cc.transferred_interactions++;
      c.transferred_per_intent[ink::intent_name(x.intent)]++;
      dst.push_back(&x);
    } else {
      c.source_interactions++;
      cc.source_interactions++;
      c.source_per_intent[ink::intent_name(x.intent)]++;
      source_objects.insert(x.object_id);
      src.push_back(&x);
    }
    // Distinct: the object, the side and the 61 hand parameters.
    std::vector<double> key(x.hand.pose.data(), x.hand.pose.data() + 48);
    key.insert(key.end(), x.hand.shape.data(), x.hand.shape.data() + 10);
    key.insert(key.end(), x.hand.tsl.data(), x.hand.tsl.data() + 3);
    key.push_back(x.hand.side == hand::Side::Left ? 1.0 : 0.0);
    distinct.emplace(x.object_id, std::move(key));
  }
  for (const auto& id : source_objects)
    if (category_of.count(id)) c.per_category[category_of[id]].source_objects++;
  c.distinct_interactions = int(distinct.size());
  c.handover_pairs = int(repo.handover_pairs().size());
  d.source = quality_group("source", src, filter);
  d.transferred = quality_group("transferred", dst, filter);
  for (const auto& name : stage_order()) {
    const auto rec = repo.info("build.stage." + name);
    if (!rec) continue;
    StageTiming t;
    t.stage = name;
    const json j = json::parse(*rec, nullptr, false);
    if (j.is_object()) {
      t.seconds = j.value("seconds", 0.0);
      t.finished_at = j.value("finished_at", std::string());
      if (j.contains("counts")) t.counts = j["counts"];
    }
    d.stages.push_back(std::move(t));
  }
  return d;
}

ReportResult write_report(const repo::Repository& repo, const std::string& out_dir, const ReportOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  ReportResult result;
  result.data = summarise_repository(repo, options.filter);
  const ReportData& d = result.data;
  const fs::path out(out_dir), images = out / "images";
  std::error_code ec;
  fs::create_directories(images, ec);
  if (ec) throw IOError("cannot create report folder '" + images.string() + "': " + ec.message());
  // Pictures of an earlier report would mislead: start the folder afresh.
  for (const auto& e : fs::directory_iterator(images))
    if (e.path().extension() == ".png") fs::remove(e.path());

  const auto objects = repo.find_objects();
  const auto interactions = repo.find_interactions();
  std::map<std::string, const ink::Interaction*> by_id;
  for (const auto& x : interactions) by_id[x.id] = &x;
  std::map<std::string, oak::Object> loaded;
  auto object = [&](const std::string& id) -> const oak::Object& {
    auto it = loaded.find(id);
    if (it == loaded.end()) it = loaded.emplace(id, repo.load_object(id)).first;
    return it->second;
  };
  const ink::OwnedHandLayers hands = ink::hand_layers_from_spec(options.model);
  const ink::HandLayers layers = hands.get();
  auto save = [&](const std::string& name, const render::Image& img) {
    const fs::path p = images / name;
    render::write_png(p.string(), img);
    result.images.push_back(p.string());
    return "images/" + name;
  };
  const int px = options.tile_px;
  Progress progress("report", 6, options.progress);

  Document doc;
  doc.html
      << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>oakink knowledge repository "
         "report</title>\n"
      << "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
      << "table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #bbb;padding:3px "
         "8px;text-align:right}"
      << "th:first-child,td:first-child{text-align:left}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
      << "figure{margin:0.5em 0 1.5em}figcaption{font-size:90%;color:#555}</style></head><body>\n";
  doc.md << "# oakink knowledge repository report\n\n";
  doc.html << "<h1>oakink knowledge repository report</h1>\n";
  doc.paragraph("Repository " + repo.root() + " (schema " + std::to_string(repo.schema_version()) +
                "), report written " + repo::utc_now() +
                ". Every number and picture below is computed from this repository.");

  // ---------------------------------------------------------------- counts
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

  // ---------------------------------------------------------------- quality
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
    for (const QualityGroup* g : {&d.source, &d.transferred}) {
      const std::string share = g->with_metrics
                                    ? std::to_string(g->passing_filter) + " / " + std::to_string(g->with_metrics) +
                                          " (" + fmt(100.0 * g->passing_share(), 1) + "%)"
                                    : "-";
      auto m = [&](const MetricSummary& s, double v) { return s.n ? fmt(v) : std::string("-"); };
      t.rows.push_back({g->name == "source" ? "source (recorded / synthesised)" : "transferred (Tink)",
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
    for (const QualityGroup* g : {&d.source, &d.transferred}) {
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

  // ---------------------------------------------------------------- objects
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
        tiles.push_back(picture(o.mesh, nullptr, px, cat + "\n" + short_id(parts, 36), 30, 45));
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

  // ---------------------------------------------------------------- source grasps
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
        tiles.push_back(picture(object(x->object_id).mesh, &h, px,
                                object(x->object_id).category + " / " + ink::intent_name(intent)));
      }
      if (tiles.empty()) continue;
      any = true;
      const std::string rel =
          save("grasps_" + ink::intent_name(intent) + ".png", render::tile(tiles, 6, render::Color(1, 1, 1), 3));
      doc.image(rel, "Intent " + ink::intent_name(intent) + ": " +
                         std::to_string(d.counts.source_per_intent.at(ink::intent_name(intent))) + " source grasps, " +
                         std::to_string(tiles.size()) + " shown.");
    }
    if (!any) doc.paragraph("No source grasps.");
  }
  progress.advance(1, "grasps");

  // ---------------------------------------------------------------- transfers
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
          {picture(object(s.object_id).mesh, &hs, px, "source: " + short_id(s.object_id, 30)),
           picture(object(x.object_id).mesh, &ht, px,
                   "target: " + short_id(x.object_id, 30) + "\n" + ink::intent_name(x.intent) + ", " + verdict)},
          2, render::Color(1, 1, 1), 3));
    }
    if (!rows.empty()) {
      const std::string rel = save("transfers.png", render::tile(rows, 2, render::Color(0.85f, 0.85f, 0.85f), 6));
      doc.image(rel, std::to_string(rows.size()) + " of " + std::to_string(d.counts.transferred_interactions) +
                         " transferred grasps, each beside its source grasp.");
    } else {
      doc.paragraph("No transferred grasps.");
    }
  }
  progress.advance(1, "transfers");

  // ---------------------------------------------------------------- heat maps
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

  // ---------------------------------------------------------------- t-SNE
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

  // ---------------------------------------------------------------- timing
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
  doc.html << "</body></html>\n";
  progress.finish();

  result.html_path = (out / "index.html").string();
  result.markdown_path = (out / "README.md").string();
  write_text(result.html_path, doc.html.str());
  write_text(result.markdown_path, doc.md.str());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace oakink::pipeline
