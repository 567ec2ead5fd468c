#include "oakink/pipeline/gen_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/ink/synthesis.hpp"
#include "oakink/metrics/diversity.hpp"
#include "oakink/oak/knowledge.hpp"
#include "oakink/pipeline/gen_data.hpp"
#include "oakink/pipeline/gen_fit.hpp"
#include "oakink/pipeline/metrics_batch.hpp"
#include "oakink/render/render.hpp"

namespace oakink::pipeline {
namespace {

constexpr double kPartContactM = 0.005;

const char* intent_label(int i) {
  static const char* names[] = {"use", "hold", "lift-up", "hand-out"};
  return i >= 0 && i < 4 ? names[i] : "?";
}

// The paper's rows: Table 6 (OakInk-Shape test split, generated) and Table 3 (ground truth).
std::vector<GenEvalRow> paper_rows(gen::Variant v) {
  auto row = [](const std::string& label, double pen, double vol, double mean, double sd) {
    GenEvalRow r;
    r.label = label;
    r.kind = "paper";
    r.penetration_depth_cm = pen;
    r.intersection_volume_cm3 = vol;
    r.sim_displacement_cm_mean = mean;
    r.sim_displacement_cm_std = sd;
    return r;
  };
  std::vector<GenEvalRow> rows;
  if (v == gen::Variant::GraspGen) rows.push_back(row("paper Table 6: GrabNet (GraspGen)", 0.67, 6.60, 1.21, 2.05));
  if (v == gen::Variant::IntGen) {
    rows.push_back(row("paper Table 6: IntGen mug", 0.45, 4.22, 0.86, 1.51));
    rows.push_back(row("paper Table 6: IntGen trigger sprayer", 0.71, 9.99, 0.69, 0.81));
    rows.push_back(row("paper Table 6: IntGen camera", 1.54, 14.32, 2.88, 4.53));
    rows.push_back(row("paper Table 6: IntGen lotion bottle", 1.57, 18.04, 2.02, 2.99));
  }
  if (v == gen::Variant::HoverGen) rows.push_back(row("paper Table 6: HoverGen", 0.62, 6.99, 1.30, 2.03));
  rows.push_back(row("paper Table 3: OakInk-Shape ground truth", 0.11, 0.62, 0.94, 1.62));
  return rows;
}

struct Measured {
  std::vector<metrics::GraspMetrics> metrics;
  std::vector<Eigen::Matrix<double, 21, 3>> keypoints;
  int part_hits = 0, part_checked = 0;
  int apart = 0, apart_checked = 0;  // HoverGen: receivers clear of their giver
};

GenEvalRow summarise(const std::string& label, const std::string& kind, const Measured& m, bool intent_row) {
  GenEvalRow r;
  r.label = label;
  r.kind = kind;
  r.grasps = int(m.metrics.size());
  if (m.metrics.empty()) return r;
  const metrics::MetricsSummary s = metrics::summarize(m.metrics);
  r.penetration_depth_cm = s.penetration_depth_cm_mean;
  r.intersection_volume_cm3 = s.intersection_volume_cm3_mean;
  r.sim_displacement_cm_mean = s.sim_displacement_cm_mean;
  r.sim_displacement_cm_std = s.sim_displacement_cm_std;
  r.contact_ratio = s.contact_ratio;
  if (m.keypoints.size() >= 2) {
    Eigen::MatrixXd X(Eigen::Index(m.keypoints.size()), 63);
    for (std::size_t g = 0; g < m.keypoints.size(); ++g)
      for (int k = 0; k < 21; ++k)
        for (int c = 0; c < 3; ++c) X(Eigen::Index(g), 3 * k + c) = m.keypoints[g](k, c);
    metrics::DiversityOptions d;
    d.clusters = std::clamp(int(m.keypoints.size()) / 2, 1, 20);
    const metrics::DiversityResult dr = metrics::grasp_diversity(X, d);
    r.diversity_entropy = dr.entropy;
    r.diversity_cluster_size_cm = dr.mean_distance_cm;
  }
  if (intent_row && m.part_checked > 0) r.intent_part_ratio = double(m.part_hits) / m.part_checked;
  if (m.apart_checked > 0) r.hands_apart_ratio = double(m.apart) / m.apart_checked;
  return r;
}

// Whether some vertex of the part lies within kPartContactM of the hand.
bool touches_part(const oak::Object& object, int part, const geom::KdTree& hand) {
  if (part < 0) return false;
  for (Eigen::Index v = 0; v < object.mesh.V.rows(); ++v) {
    if (std::size_t(v) >= object.mesh.labels.size() || object.mesh.labels[std::size_t(v)] != part) continue;
    double sq = 0;
    hand.nearest(object.mesh.V.row(v).transpose(), &sq);
    if (sq <= kPartContactM * kPartContactM) return true;
  }
  return false;
}

// The index of the part the intent (0 use ... 3 hand-out) acts on by the Oak rule, or -1.
int intent_part(const oak::Object& object, const std::vector<oak::IntentSupport>& support, int intent) {
  for (const oak::IntentSupport& sup : support)
    if (int(sup.intent) == intent && sup.supported) return oak::find_part(object, sup.part);
  return -1;
}

std::string num(double v, int digits) {
  if (v < 0) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace

std::string GenEvalReport::markdown() const {
  const bool handover = model.variant == gen::Variant::HoverGen;
  std::ostringstream s;
  s << "Generator: " << model.summary() << "\n\n";
  s << "Split: " << split << ", " << objects.size() << " objects"
    << (model.category.empty() ? std::string(" (all categories)") : " of category " + model.category) << ".\n\n";
  s << "| grasps | | penetration depth (cm) | intersection volume (cm^3) | sim displacement mean (cm) | std (cm) "
       "| contact ratio | diversity entropy | cluster size (cm) | touches the intent's part |"
    << (handover ? " clear of the giver |" : "") << "\n";
  s << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|" << (handover ? "---:|" : "") << "\n";
  for (const GenEvalRow& r : rows) {
    s << "| " << r.label << " | " << (r.kind == "paper" ? std::string("-") : std::to_string(r.grasps)) << " | "
      << num(r.penetration_depth_cm, 2) << " | " << num(r.intersection_volume_cm3, 2) << " | "
      << num(r.sim_displacement_cm_mean, 2) << " | " << num(r.sim_displacement_cm_std, 2) << " | "
      << num(r.contact_ratio, 2) << " | " << num(r.diversity_entropy, 2) << " | " << num(r.diversity_cluster_size_cm, 2)
      << " | " << (r.intent_part_ratio < 0 ? std::string("-") : num(100 * r.intent_part_ratio, 0) + " %") << " |";
    if (handover) s << " " << (r.hands_apart_ratio < 0 ? std::string("-") : num(100 * r.hands_apart_ratio, 0) + " %") << " |";
    s << "\n";
  }
  s << "\nPaper rows are the paper's numbers on OakInk-Shape's test split (MANO hands, 183 objects), typed in for "
       "comparison; the other rows are measured here on this repository's objects.\n";
  return s.str();
}

std::string GenEvalReport::json() const {
  nlohmann::json rs = nlohmann::json::array();
  auto opt = [](double v) { return v < 0 ? nlohmann::json(nullptr) : nlohmann::json(v); };
  for (const GenEvalRow& r : rows)
    rs.push_back({{"label", r.label},
                  {"kind", r.kind},
                  {"grasps", r.kind == "paper" ? nlohmann::json(nullptr) : nlohmann::json(r.grasps)},
                  {"penetration_depth_cm", r.penetration_depth_cm},
                  {"intersection_volume_cm3", r.intersection_volume_cm3},
                  {"sim_displacement_cm_mean", r.sim_displacement_cm_mean},
                  {"sim_displacement_cm_std", r.sim_displacement_cm_std},
                  {"contact_ratio", opt(r.contact_ratio)},
                  {"diversity_entropy", opt(r.diversity_entropy)},
                  {"diversity_cluster_size_cm", opt(r.diversity_cluster_size_cm)},
                  {"intent_part_ratio", opt(r.intent_part_ratio)},
                  {"hands_apart_ratio", opt(r.hands_apart_ratio)}});
  return nlohmann::json{{"model", model.summary()},
                        {"task", gen::variant_name(model.variant)},
                        {"category", model.category},
                        {"split", split},
                        {"objects", objects},
                        {"rows", rs},
                        {"time_s", seconds}}
      .dump(2);
}

GenEvalReport evaluate_generator(const gen::GenModel& model, const repo::Repository& repo, const hand::HandLayer& layer,
                                 const GenEvalOptions& o, render::Image* picture) {
  const auto t0 = std::chrono::steady_clock::now();
  require(o.samples_per_object >= 1, "gen eval: samples per object must be at least 1");
  const gen::ModelInfo& info = model.info;
  GenEvalReport rep;
  rep.model = info;
  require(!o.splits.empty(), "gen eval: no split to evaluate");
  for (gen::Split sp : o.splits) rep.split += (rep.split.empty() ? "" : "+") + std::string(gen::split_name(sp));

  repo::ObjectQuery oq;
  oq.category = info.category;
  std::vector<oak::Object> objects;
  int in_category = 0;
  for (const oak::Object& h : repo.find_objects(oq)) {
    ++in_category;
    if (std::find(o.splits.begin(), o.splits.end(), gen::object_split(h.id)) != o.splits.end())
      objects.push_back(repo.load_object(h.id));
  }
  std::sort(objects.begin(), objects.end(), [](const oak::Object& a, const oak::Object& b) { return a.id < b.id; });
  // HoverGen: the handover pairs (receiver with its giver) by object; objects without one are left out.
  const bool handover = info.variant == gen::Variant::HoverGen;
  std::map<std::string, std::vector<gen::DatasetGrasp>> pairs_on;
  if (handover && !objects.empty()) {
    GenDataOptions d;
    d.category = info.category;
    const GenDataInputs in = handover_dataset_inputs(repo, ink::HandLayers{&layer, nullptr}, d);
    for (const gen::DatasetGrasp& g : in.grasps) pairs_on[in.objects[std::size_t(g.object)].id].push_back(g);
    const std::size_t before = objects.size();
    std::erase_if(objects, [&](const oak::Object& ob) { return !pairs_on.count(ob.id); });
    if (objects.empty())
      throw InvalidInputError("gen eval: none of the " + std::to_string(before) + " objects of the " + rep.split +
                              " split has a handover pair (HoverGen needs a giver's hand to sample a receiver for; " +
                              in.summary() + "); evaluate another split (--split held-out / val / train)");
  }
  if (objects.empty())
    throw InvalidInputError("gen eval: none of the " + std::to_string(in_category) + " objects of " +
                            (info.category.empty() ? std::string("the repository") : "category '" + info.category + "'") +
                            " falls in the " + rep.split +
                            " split (md5 law); add objects or evaluate another split (--split held-out / val / train)");
  for (const oak::Object& ob : objects) rep.objects.push_back(ob.id);

  std::vector<int> intents;
  if (info.variant == gen::Variant::IntGen) {
    intents = o.intents;
    if (intents.empty()) {
      std::set<int> seen;
      repo::InteractionQuery q;
      q.category = info.category;
      for (const ink::Interaction& x : repo.find_interactions(q)) {
        const int i = gen_intent_index(x.intent);
        if (i >= 0 && i < info.num_intents) seen.insert(i);
      }
      intents.assign(seen.begin(), seen.end());
    }
    for (int i : intents)
      if (i < 0 || i >= info.num_intents)
        throw InvalidInputError("gen eval: intent " + std::to_string(i) + " is not below the model's " +
                                std::to_string(info.num_intents));
    if (intents.empty()) throw InvalidInputError("gen eval: no intent to evaluate (the category has no grasps)");
  } else {
    intents = {-1};
  }
  // What each object is sampled for: (row of `generated`, intent, giver or none).
  struct Request {
    std::size_t row = 0;
    int intent = -1;
    const gen::DatasetGrasp* pair = nullptr;  // HoverGen: the receiver with its giver
  };

  // The repository's grasps on these objects (the training data's rule).
  repo::InteractionQuery q;
  q.category = info.category;
  std::map<std::string, std::vector<ink::Interaction>> repo_grasps;
  for (ink::Interaction& x : repo.find_interactions(q)) {
    if (x.review.status == ink::ReviewStatus::Rejected || x.hand.side != hand::Side::Right ||
        x.intent == ink::Intent::Receive || x.provenance.kind == ink::ProvenanceKind::Generated)
      continue;
    repo_grasps[x.object_id].push_back(std::move(x));
  }

  metrics::MetricsOptions mo = repository_metrics_options();
  mo.simulate = o.simulate;
  std::vector<Measured> generated(intents.size()), fitted(intents.size());
  Measured stored;
  std::vector<render::Image> rows_img;
  Progress progress("gen eval", objects.size(), o.progress);
  hand::HandOutput out = layer.make_output();
  // A dataset hand (a pair's receiver or giver) as the repository poses it.
  auto right_hand = [](const hand::Pose48& pose, const Eigen::VectorXd& shape, const Eigen::Vector3d& tsl) {
    ink::HandParams h;
    h.pose = pose;
    const Eigen::Index n = std::min<Eigen::Index>(h.shape.size(), shape.size());
    h.shape.head(n) = shape.head(n);
    h.tsl = tsl;
    return h;
  };
  // The hand as a mesh, its 21 keypoints added to `keypoints`.
  auto measured_mesh = [&](const ink::HandParams& h, std::vector<Eigen::Matrix<double, 21, 3>>& keypoints) {
    ink::pose_hand(layer, h, out);
    keypoints.push_back(out.keypoints);
    geom::Mesh m;
    m.V = out.verts;
    m.F = layer.model().faces;
    return m;
  };
  for (std::size_t oi = 0; oi < objects.size(); ++oi) {
    const oak::Object& ob = objects[oi];
    const metrics::GraspEvaluator evaluator(ob.mesh, mo);
    std::vector<oak::IntentSupport> support = oak::intents_of(ob, repo.vocabulary());
    std::vector<render::Image> tiles;
    std::unique_ptr<ink::GraspSynthesizer> synthesiser;
    if (o.fit_iterations > 0) {
      ink::SynthesisOptions so;
      so.iterations = o.fit_iterations;
      so.candidates = 1;
      synthesiser = std::make_unique<ink::GraspSynthesizer>(layer, ob, so);
    }
    std::vector<Request> requests;
    if (handover) {
      const std::vector<gen::DatasetGrasp>& pairs = pairs_on.at(ob.id);
      for (std::size_t j = 0; j < std::min<std::size_t>(pairs.size(), kHoverGenGiversPerObject); ++j)
        requests.push_back({0, -1, &pairs[j]});
    } else {
      for (std::size_t ii = 0; ii < intents.size(); ++ii) requests.push_back({ii, intents[ii], nullptr});
    }
    for (std::size_t ri = 0; ri < requests.size(); ++ri) {
      const std::size_t ii = requests[ri].row;
      gen::SampleOptions so;
      so.count = o.samples_per_object;
      so.seed = o.seed + 7919 * oi + 104729 * ri;
      so.num_points = o.num_points;
      so.intent = requests[ri].intent;
      std::optional<geom::Mesh> giver;
      if (const gen::DatasetGrasp* p = requests[ri].pair) {
        so.giver = p->giver;
        giver = ink::hand_mesh(layer, right_hand(p->giver->pose, p->giver->shape, p->giver->transl));
      }
      const gen::SampleResult s = gen::sample_grasps(model, layer, ob.mesh, so);
      // The hands measured into `into`: metrics, keypoints, the giver check, the intent's part.
      auto measure = [&](const std::vector<ink::HandParams>& params, Measured& into, std::vector<geom::Mesh>& hands) {
        hands.clear();
        for (const ink::HandParams& h : params) hands.push_back(measured_mesh(h, into.keypoints));
        std::vector<metrics::GraspMetrics> m = evaluator.evaluate(hands, o.threads);
        into.metrics.insert(into.metrics.end(), m.begin(), m.end());
        if (giver)
          for (const geom::Mesh& h : hands) {
            ++into.apart_checked;
            into.apart += !ink::check_hands_apart(*giver, h).hands_touch;
          }
        if (requests[ri].intent >= 0) {
          const int part = intent_part(ob, support, requests[ri].intent);
          if (part >= 0)
            for (const geom::Mesh& h : hands) {
              ++into.part_checked;
              into.part_hits += touches_part(ob, part, geom::KdTree(h.V));
            }
        }
        return m;
      };
      std::vector<ink::HandParams> params;
      for (const gen::GeneratedGrasp& g : s.grasps) params.push_back(generated_hand(g));
      std::vector<geom::Mesh> hands, fitted_hands;
      const std::vector<metrics::GraspMetrics> m = measure(params, generated[ii], hands);
      std::vector<metrics::GraspMetrics> fm;
      if (synthesiser) {
        // The test-time fit (gen_fit.hpp): towards the Oak targets of the grasp's intent.
        const std::vector<ink::HandParams> refined =
            fit_generated(*synthesiser, generated_intent(info.variant, requests[ri].intent), params,
                          giver ? &*giver : nullptr);
        fm = measure(refined, fitted[ii], fitted_hands);
      }
      if (picture && int(oi) < o.picture_objects && (!giver || ri == 0))
        for (std::size_t g = 0; g < std::min<std::size_t>(2, hands.size()); ++g) {
          std::ostringstream c;
          c.precision(2);
          const int intent = requests[ri].intent;
          c << std::fixed << (intent >= 0 ? std::string(intent_label(intent)) + " " : std::string(giver ? "receiver " : "gen "))
            << "#" << g << " pen " << m[g].penetration_depth_cm << "\nsim "
            << (std::isfinite(m[g].sim_displacement_cm) ? m[g].sim_displacement_cm : -1.0) << " cm";
          tiles.push_back(giver ? render::handover_two_views(ob.mesh, &*giver, &hands[g], 200, c.str())
                                : render::hand_object_two_views(ob.mesh, &hands[g], 200, c.str()));
          if (g < fitted_hands.size()) {
            std::ostringstream f;
            f.precision(2);
            f << std::fixed << "#" << g << " fitted, pen " << fm[g].penetration_depth_cm << "\nsim "
              << (std::isfinite(fm[g].sim_displacement_cm) ? fm[g].sim_displacement_cm : -1.0) << " cm";
            tiles.push_back(giver ? render::handover_two_views(ob.mesh, &*giver, &fitted_hands[g], 200, f.str())
                                  : render::hand_object_two_views(ob.mesh, &fitted_hands[g], 200, f.str()));
          }
        }
    }
    if (handover) {  // the pairs' own receivers, measured as the generated ones
      std::vector<geom::Mesh> hands;
      for (const Request& rq : requests) {
        const gen::DatasetGrasp& p = *rq.pair;
        hands.push_back(measured_mesh(right_hand(p.pose, p.shape, p.transl), stored.keypoints));
        const geom::Mesh giver = ink::hand_mesh(layer, right_hand(p.giver->pose, p.giver->shape, p.giver->transl));
        ++stored.apart_checked;
        stored.apart += !ink::check_hands_apart(giver, hands.back()).hands_touch;
        if (picture && int(oi) < o.picture_objects && &rq == &requests.front())
          tiles.push_back(render::handover_two_views(ob.mesh, &giver, &hands.back(), 200, "repository pair"));
      }
      const std::vector<metrics::GraspMetrics> m = evaluator.evaluate(hands, o.threads);
      stored.metrics.insert(stored.metrics.end(), m.begin(), m.end());
    }
    auto it = handover ? repo_grasps.end() : repo_grasps.find(ob.id);
    if (it != repo_grasps.end()) {
      std::vector<geom::Mesh> hands;
      for (const ink::Interaction& x : it->second) {
        ink::pose_hand(layer, x.hand, out);
        geom::Mesh h;
        h.V = out.verts;
        h.F = layer.model().faces;
        stored.keypoints.push_back(out.keypoints);
        // The intent rule's check on the repository's own grasps (each with its intent): the
        // calibration of the generated rows' ratio.
        if (info.variant == gen::Variant::IntGen) {
          const int part = intent_part(ob, support, gen_intent_index(x.intent));
          if (part >= 0) {
            ++stored.part_checked;
            stored.part_hits += touches_part(ob, part, geom::KdTree(h.V));
          }
        }
        hands.push_back(std::move(h));
      }
      const std::vector<metrics::GraspMetrics> m = evaluator.evaluate(hands, o.threads);
      stored.metrics.insert(stored.metrics.end(), m.begin(), m.end());
      if (picture && int(oi) < o.picture_objects && !hands.empty())
        tiles.push_back(render::hand_object_two_views(
            ob.mesh, &hands[0], 200, "repository: " + ink::intent_name(it->second[0].intent)));
    }
    if (!tiles.empty()) {
      render::Image row = render::tile(tiles, int(tiles.size()), render::Color(1, 1, 1), 4);
      rows_img.push_back(render::add_caption(row, ob.id, render::Color(0, 0, 0), render::Color(1, 1, 1), 1));
    }
    progress.advance(1, ob.id);
  }
  progress.finish();

  for (std::size_t ii = 0; ii < intents.size(); ++ii) {
    std::string label = std::string("generated (") + gen::variant_name(info.variant);
    if (intents[ii] >= 0) label += std::string(", ") + intent_label(intents[ii]);
    rep.rows.push_back(summarise(label + ")", "generated", generated[ii], intents[ii] >= 0));
    if (o.fit_iterations > 0)
      rep.rows.push_back(summarise(label + ") + test-time fit", "generated+fit", fitted[ii], intents[ii] >= 0));
  }
  rep.rows.push_back(summarise(handover ? "repository receivers (the same pairs)" : "repository grasps (same objects)",
                               "repository", stored,
                               info.variant == gen::Variant::IntGen));
  for (GenEvalRow& r : paper_rows(info.variant)) rep.rows.push_back(std::move(r));
  if (picture && !rows_img.empty()) *picture = render::tile(rows_img, 1, render::Color(1, 1, 1), 8);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace oakink::pipeline
