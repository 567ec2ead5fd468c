// Label transfer along the learned shape path (see label_transfer.hpp for the steps).
#include "oakink/tink/label_transfer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/learn/samples.hpp"

namespace oakink::tink {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::vector<std::vector<int>> vertex_neighbours(const geom::Mesh& mesh) {
  std::vector<std::vector<int>> nb(std::size_t(mesh.num_vertices()));
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      nb[std::size_t(a)].push_back(b);
      nb[std::size_t(b)].push_back(a);
    }
  for (auto& v : nb) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return nb;
}

void validate_source(const LabelledSource& s, std::size_t index, int code_size) {
  const std::string what = "label transfer: source " + std::to_string(index) + (s.id.empty() ? "" : " (" + s.id + ")");
  if (s.mesh.empty()) throw InvalidInputError(what + " has an empty mesh");
  geom::validate(s.mesh, what);
  if (s.parts.empty()) throw InvalidInputError(what + " has no parts");
  std::set<std::string> names;
  for (const PartLabel& p : s.parts) {
    if (p.name.empty()) throw InvalidInputError(what + " has a part without a name");
    if (!names.insert(p.name).second) throw InvalidInputError(what + " has two parts named '" + p.name + "'");
  }
  if (int(s.labels.size()) != s.mesh.num_vertices())
    throw InvalidInputError(what + " has " + std::to_string(s.labels.size()) + " labels for " +
                            std::to_string(s.mesh.num_vertices()) + " vertices");
  bool any = false;
  for (int l : s.labels) {
    if (l < -1 || l >= int(s.parts.size()))
      throw InvalidInputError(what + " has label " + std::to_string(l) + " but " + std::to_string(s.parts.size()) +
                              " parts");
    any = any || l >= 0;
  }
  if (!any) throw InvalidInputError(what + " has no labelled vertex");
  if (int(s.code.size()) != code_size)
    throw InvalidInputError(what + " has a code of size " + std::to_string(s.code.size()) + " but the model's is " +
                            std::to_string(code_size));
}

void validate_options(const LabelTransferOptions& o) {
  require(o.fit_samples >= 1, "label transfer: fit_samples must be at least 1");
  require(o.path.count >= 0, "label transfer: path.count must be at least 0");
  require(o.source_samples >= 1, "label transfer: source_samples must be at least 1");
  require(o.vote_neighbours >= 1, "label transfer: vote_neighbours must be at least 1");
  require(o.vote_softening_m >= 0 && std::isfinite(o.vote_softening_m),
          "label transfer: vote_softening_m must be finite and >= 0");
  require(o.coverage_radius_spacings > 0 && std::isfinite(o.coverage_radius_spacings),
          "label transfer: coverage_radius_spacings must be finite and > 0");
  require(o.smoothing_iterations >= 0, "label transfer: smoothing_iterations must be at least 0");
  require(o.min_island_fraction >= 0 && o.min_island_fraction < 1,
          "label transfer: min_island_fraction must be in [0, 1)");
}

double code_distance(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += double(a[i] - b[i]) * double(a[i] - b[i]);
  return std::sqrt(s);
}

// The labelled surface samples of a source: area-uniform points, each with the label of its
// face's nearest corner (samples of unlabelled corners dropped); labels in the global space.
ContactPoints labelled_samples(const LabelledSource& s, const std::vector<int>& to_global, int count,
                               std::uint64_t seed) {
  const geom::SurfaceSamples ss = geom::sample_uniform(s.mesh, count, seed);
  ContactPoints cp;
  std::vector<int> keep;
  for (Eigen::Index i = 0; i < ss.points.rows(); ++i) {
    Eigen::Index k = 0;
    ss.barycentric.row(i).maxCoeff(&k);
    const int l = s.labels[std::size_t(s.mesh.F(ss.faces[std::size_t(i)], int(k)))];
    if (l < 0) continue;
    keep.push_back(int(i));
    cp.region.push_back(to_global[std::size_t(l)]);
  }
  cp.points.resize(Eigen::Index(keep.size()), 3);
  for (std::size_t j = 0; j < keep.size(); ++j) cp.points.row(Eigen::Index(j)) = ss.points.row(keep[j]);
  cp.contactness.assign(keep.size(), 1.0);
  cp.anchor.assign(keep.size(), -1);
  return cp;
}

}  // namespace

LabelledSource labelled_source(const oak::Object& object, std::vector<float> code) {
  LabelledSource s;
  s.id = object.id;
  s.mesh = object.mesh;
  const bool has_sets = std::any_of(object.parts.begin(), object.parts.end(),
                                    [](const oak::Part& p) { return !p.vertices.empty(); });
  if (int(object.mesh.labels.size()) == object.mesh.num_vertices())
    s.labels = object.mesh.labels;
  else if (has_sets)
    s.labels = oak::labels_from_parts(object.parts, object.mesh.num_vertices());
  for (const oak::Part& p : object.parts) s.parts.push_back({p.name, p.phrases});
  s.code = std::move(code);
  return s;
}

int smooth_labels(const geom::Mesh& mesh, std::vector<int>& labels, int iterations, double min_island_fraction,
                  int* islands_removed, int* island_vertices) {
  require(int(labels.size()) == mesh.num_vertices(), "smooth_labels: labels must be one per vertex");
  require(iterations >= 0 && min_island_fraction >= 0 && min_island_fraction < 1,
          "smooth_labels: iterations >= 0 and min_island_fraction in [0, 1) required");
  if (islands_removed) *islands_removed = 0;
  if (island_vertices) *island_vertices = 0;
  const int n = mesh.num_vertices();
  if (n == 0) return 0;
  const std::vector<int> original = labels;
  const auto nb = vertex_neighbours(mesh);

  // Unlabelled vertices take the most common label of their labelled neighbours (grown in
  // rings until nothing changes: pieces of the mesh with no label at all stay -1).
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<int> next = labels;
    for (int v = 0; v < n; ++v) {
      if (labels[std::size_t(v)] >= 0) continue;
      std::map<int, int> count;
      for (int u : nb[std::size_t(v)])
        if (labels[std::size_t(u)] >= 0) ++count[labels[std::size_t(u)]];
      if (count.empty()) continue;
      next[std::size_t(v)] =
          std::max_element(count.begin(), count.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
      changed = true;
    }
    labels.swap(next);
  }

  // Majority rounds (synchronous): the vertex and its neighbours vote; a tie keeps the label.
  for (int it = 0; it < iterations; ++it) {
    std::vector<int> next = labels;
    int changed = 0;
    for (int v = 0; v < n; ++v) {
      const int own = labels[std::size_t(v)];
      std::map<int, int> count;
      if (own >= 0) ++count[own];
      for (int u : nb[std::size_t(v)])
        if (labels[std::size_t(u)] >= 0) ++count[labels[std::size_t(u)]];
      if (count.empty()) continue;
      int best = own, best_count = own >= 0 ? count[own] : 0;
      for (const auto& [l, c] : count)
        if (c > best_count) best = l, best_count = c;
      if (best != own) next[std::size_t(v)] = best, ++changed;
    }
    labels.swap(next);
    if (changed == 0) break;
  }

  // Islands: connected pieces of one label; all but the label's largest piece, when smaller
  // than the threshold, take the most common label around them. Smallest first, few passes.
  const int min_size = int(std::ceil(min_island_fraction * n));
  for (int pass = 0; pass < 4 && min_size > 0; ++pass) {
    std::vector<int> comp(std::size_t(n), -1);
    std::vector<std::vector<int>> pieces;
    for (int v = 0; v < n; ++v) {
      if (comp[std::size_t(v)] >= 0 || labels[std::size_t(v)] < 0) continue;
      const int id = int(pieces.size());
      pieces.emplace_back();
      std::vector<int> stack{v};
      comp[std::size_t(v)] = id;
      while (!stack.empty()) {
        const int a = stack.back();
        stack.pop_back();
        pieces.back().push_back(a);
        for (int b : nb[std::size_t(a)])
          if (comp[std::size_t(b)] < 0 && labels[std::size_t(b)] == labels[std::size_t(v)]) {
            comp[std::size_t(b)] = id;
            stack.push_back(b);
          }
      }
    }
    std::map<int, int> largest;  // label -> piece index
    for (int i = 0; i < int(pieces.size()); ++i) {
      const int l = labels[std::size_t(pieces[std::size_t(i)][0])];
      auto it = largest.find(l);
      if (it == largest.end() || pieces[std::size_t(it->second)].size() < pieces[std::size_t(i)].size()) largest[l] = i;
    }
    std::vector<int> order(pieces.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return pieces[std::size_t(a)].size() < pieces[std::size_t(b)].size(); });
    int merged = 0;
    for (int i : order) {
      const auto& piece = pieces[std::size_t(i)];
      const int l = labels[std::size_t(piece[0])];
      if (int(piece.size()) >= min_size) break;
      if (largest[l] == i) continue;
      std::map<int, int> around;
      for (int a : piece)
        for (int b : nb[std::size_t(a)])
          if (labels[std::size_t(b)] >= 0 && labels[std::size_t(b)] != l) ++around[labels[std::size_t(b)]];
      if (around.empty()) continue;  // a separate component of the mesh: keep
      const int to =
          std::max_element(around.begin(), around.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
      for (int a : piece) labels[std::size_t(a)] = to;
      ++merged;
      if (islands_removed) ++*islands_removed;
      if (island_vertices) *island_vertices += int(piece.size());
    }
    if (merged == 0) break;
  }
  int changed = 0;
  for (int v = 0; v < n; ++v) changed += labels[std::size_t(v)] != original[std::size_t(v)];
  return changed;
}

LabelTransferResult transfer_labels(const learn::DeepSdf& model, const std::vector<LabelledSource>& sources,
                                    const geom::Mesh& target, const LabelTransferOptions& options,
                                    const std::vector<float>& target_code) {
  const auto t0 = Clock::now();
  validate_options(options);
  const int code_size = model.options().code_size;
  if (sources.empty()) throw InvalidInputError("label transfer: no labelled source");
  if (target.empty()) throw InvalidInputError("label transfer: the target mesh is empty");
  geom::validate(target, "label transfer: the target mesh");
  for (std::size_t i = 0; i < sources.size(); ++i) validate_source(sources[i], i, code_size);
  if (!target_code.empty() && int(target_code.size()) != code_size)
    throw InvalidInputError("label transfer: the target code has size " + std::to_string(target_code.size()) +
                            " but the model's is " + std::to_string(code_size));

  LabelTransferResult result;
  LabelTransferReport& report = result.report;

  // Global part list: parts matched by name, in order of first appearance.
  std::vector<PartLabel> parts;
  std::vector<std::vector<int>> to_global(sources.size());
  for (std::size_t s = 0; s < sources.size(); ++s)
    for (const PartLabel& p : sources[s].parts) {
      auto it = std::find_if(parts.begin(), parts.end(), [&](const PartLabel& q) { return q.name == p.name; });
      if (it == parts.end()) {
        parts.push_back(p);
        it = parts.end() - 1;
      } else {
        for (const std::string& ph : p.phrases)  // union of the phrases the sources give it
          if (std::find(it->phrases.begin(), it->phrases.end(), ph) == it->phrases.end()) it->phrases.push_back(ph);
      }
      to_global[s].push_back(int(it - parts.begin()));
    }
  const int L = int(parts.size());

  // 1. The target's code.
  if (target_code.empty()) {
    const auto tf = Clock::now();
    learn::SampleOptions so;
    so.count = options.fit_samples;
    so.seed = options.fit_seed;
    learn::SdfSamples samples;
    try {
      samples = learn::sample_sdf(target, model.normalization(), so, "target");
    } catch (const InvalidInputError& e) {
      throw InvalidInputError(std::string("label transfer: cannot sample the target's distance field (") + e.what() +
                              "); make it watertight first (geom::make_watertight)");
    }
    learn::FitReport fr;
    result.target_code = model.fit_code(samples, options.fit, &fr);
    report.code_fitted = true;
    report.fit_loss = fr.final_loss;
    report.fit_seconds = seconds_since(tf);
  } else {
    result.target_code = target_code;
  }

  // Source weights.
  std::vector<double> dist(sources.size()), weight(sources.size(), 1.0);
  for (std::size_t s = 0; s < sources.size(); ++s) dist[s] = code_distance(sources[s].code, result.target_code);
  if (options.weight_by_latent_distance && sources.size() > 1) {
    std::vector<double> sorted = dist;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    if (median > 0)
      for (std::size_t s = 0; s < sources.size(); ++s) weight[s] = std::exp(-dist[s] * dist[s] / (2 * median * median));
  }

  const int n = target.num_vertices();
  const double spacing = std::sqrt(geom::surface_area(target) / options.source_samples);
  const double h = options.vote_softening_m > 0 ? options.vote_softening_m : spacing;
  const double r = options.coverage_radius_spacings * spacing;
  std::vector<double> score(std::size_t(n) * std::size_t(L), 0.0);
  std::vector<std::vector<int>> own_vote(sources.size(), std::vector<int>(std::size_t(n), -1));

  // 2-4. Map, vote, combine.
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const auto ts = Clock::now();
    const LabelledSource& src = sources[s];
    SourceLabelReport sr;
    sr.id = src.id.empty() ? "source " + std::to_string(s) : src.id;
    sr.weight = weight[s];
    sr.latent_distance = dist[s];
    std::vector<geom::Mesh> path;
    if (options.path.count > 0) {
      const learn::ShapePath sp = learn::interpolation_path(model, src.code, result.target_code, options.path);
      sr.path_from_cache = sp.from_cache;
      path = nonempty_shapes(sp.meshes, &sr.empty_path_shapes);
    }
    sr.path_shapes = int(path.size());
    const ContactPoints samples =
        labelled_samples(src, to_global[s], options.source_samples, options.sample_seed + std::uint64_t(s));
    const ContactMapper mapper(src.mesh, path, target, options.mapping);
    MappingReport mr;
    const ContactPoints mapped = mapper.map(samples, &mr);
    for (double e : mr.icp_rms_mm) sr.icp_rms_mm_max = std::max(sr.icp_rms_mm_max, e);

    const geom::KdTree tree(mapped.points);
    std::vector<int> idx;
    std::vector<double> d2;
    std::vector<double> p(static_cast<std::size_t>(L));
    for (int v = 0; v < n; ++v) {
      tree.knn(target.vertex(v), options.vote_neighbours, idx, d2);
      if (idx.empty()) continue;
      std::fill(p.begin(), p.end(), 0.0);
      double total = 0;
      for (std::size_t j = 0; j < idx.size(); ++j) {
        const double w = 1.0 / (d2[j] + h * h);
        p[std::size_t(mapped.region[std::size_t(idx[j])])] += w;
        total += w;
      }
      const double coverage = std::exp(-d2[0] / (r * r));
      int best = 0;
      for (int l = 0; l < L; ++l) {
        score[std::size_t(v) * std::size_t(L) + std::size_t(l)] += weight[s] * coverage * p[std::size_t(l)] / total;
        if (p[std::size_t(l)] > p[std::size_t(best)]) best = l;
      }
      if (coverage > 1e-3) own_vote[s][std::size_t(v)] = best;
    }
    sr.seconds = seconds_since(ts);
    report.sources.push_back(sr);
  }

  std::vector<int> labels(std::size_t(n), -1);
  for (int v = 0; v < n; ++v) {
    const double* sv = &score[std::size_t(v) * std::size_t(L)];
    const int best = int(std::max_element(sv, sv + L) - sv);
    if (sv[best] > 1e-12) labels[std::size_t(v)] = best;
    else ++report.unvoted_vertices;
  }

  // 5. Smoothing.
  {
    std::vector<int> before = labels;
    int islands = 0, island_vertices = 0;
    smooth_labels(target, labels, options.smoothing_iterations, 0.0);
    for (int v = 0; v < n; ++v)
      report.smoothing_changes += before[std::size_t(v)] >= 0 && before[std::size_t(v)] != labels[std::size_t(v)];
    smooth_labels(target, labels, 0, options.min_island_fraction, &islands, &island_vertices);
    report.islands_removed = islands;
    report.island_vertices = island_vertices;
  }

  // Compact parts: those that received vertices, in order.
  std::vector<int> remap(std::size_t(L), -1);
  std::vector<int> count(std::size_t(L), 0);
  for (int l : labels)
    if (l >= 0) ++count[std::size_t(l)];
  for (int l = 0; l < L; ++l)
    if (count[std::size_t(l)] > 0) {
      remap[std::size_t(l)] = int(result.parts.size());
      result.parts.push_back(parts[std::size_t(l)]);
    }
  for (std::size_t s = 0; s < sources.size(); ++s) {
    int agree = 0;
    for (int v = 0; v < n; ++v) agree += own_vote[s][std::size_t(v)] >= 0 && own_vote[s][std::size_t(v)] == labels[std::size_t(v)];
    report.sources[s].agreement = n ? double(agree) / n : 0;
  }
  result.labels.resize(std::size_t(n));
  for (int v = 0; v < n; ++v) result.labels[std::size_t(v)] = labels[std::size_t(v)] >= 0 ? remap[std::size_t(labels[std::size_t(v)])] : -1;
  report.seconds = seconds_since(t0);
  return result;
}

std::string LabelTransferReport::summary() const {
  std::ostringstream o;
  char buf[400];
  if (code_fitted)
    std::snprintf(buf, sizeof buf, "target code fitted: loss %.4f in %.1f s\n", fit_loss, fit_seconds);
  else
    std::snprintf(buf, sizeof buf, "target code given\n");
  o << buf;
  for (const SourceLabelReport& s : sources) {
    std::snprintf(buf, sizeof buf,
                  "  source %-28s weight %.2f  |dz| %.3f  path %d shapes%s%s  icp max %.2f mm  agreement %.1f%%  %.1f s\n",
                  s.id.c_str(), s.weight, s.latent_distance, s.path_shapes,
                  s.empty_path_shapes ? (" (" + std::to_string(s.empty_path_shapes) + " empty)").c_str() : "",
                  s.path_from_cache ? " cached" : "", s.icp_rms_mm_max, 100 * s.agreement, s.seconds);
    o << buf;
  }
  std::snprintf(buf, sizeof buf,
                "unvoted %d vertices; smoothing changed %d; %d islands (%d vertices) merged; %.1f s in all", unvoted_vertices,
                smoothing_changes, islands_removed, island_vertices, seconds);
  o << buf;
  return o.str();
}

std::vector<PartIou> part_iou(const std::vector<int>& predicted, const std::vector<PartLabel>& predicted_parts,
                              const std::vector<int>& reference, const std::vector<PartLabel>& reference_parts) {
  require(predicted.size() == reference.size(), "part_iou: the two labellings differ in size");
  std::vector<std::string> names;
  for (const auto& p : reference_parts) names.push_back(p.name);
  for (const auto& p : predicted_parts)
    if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
  auto name_of = [](const std::vector<PartLabel>& parts, int l) -> const std::string* {
    return l >= 0 && l < int(parts.size()) ? &parts[std::size_t(l)].name : nullptr;
  };
  std::vector<PartIou> out;
  for (const std::string& name : names) {
    PartIou r;
    r.name = name;
    for (std::size_t v = 0; v < predicted.size(); ++v) {
      const std::string* a = name_of(predicted_parts, predicted[v]);
      const std::string* b = name_of(reference_parts, reference[v]);
      const bool pa = a && *a == name, pb = b && *b == name;
      r.predicted_vertices += pa;
      r.reference_vertices += pb;
      r.intersection += pa && pb;
    }
    const int uni = r.predicted_vertices + r.reference_vertices - r.intersection;
    r.iou = uni > 0 ? double(r.intersection) / uni : 0;
    out.push_back(r);
  }
  return out;
}

double mean_iou(const std::vector<PartIou>& ious) {
  double s = 0;
  int k = 0;
  for (const PartIou& p : ious)
    if (p.reference_vertices > 0) s += p.iou, ++k;
  return k ? s / k : 0;
}

std::vector<oak::Part> to_oak_parts(const LabelTransferResult& result) {
  std::vector<oak::Part> parts;
  for (const PartLabel& p : result.parts) parts.push_back({p.name, {}, p.phrases, 0});
  oak::parts_from_labels(parts, result.labels);
  return parts;
}

}  // namespace oakink::tink
