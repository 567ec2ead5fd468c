#include "oakink/oak/knowledge.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "oakink/core/errors.hpp"

namespace oakink::oak {

std::string to_string(Intent i) {
  switch (i) {
    case Intent::Use: return "use";
    case Intent::Hold: return "hold";
    case Intent::LiftUp: return "lift-up";
    case Intent::HandOut: return "hand-out";
    case Intent::Receive: return "receive";
  }
  return "use";
}

Intent parse_intent(const std::string& s) {
  std::string n = normalize_name(s);
  n.erase(std::remove(n.begin(), n.end(), ' '), n.end());
  if (n == "use") return Intent::Use;
  if (n == "hold") return Intent::Hold;
  if (n == "liftup" || n == "lift") return Intent::LiftUp;
  if (n == "handout" || n == "handover" || n == "give") return Intent::HandOut;
  if (n == "receive") return Intent::Receive;
  throw InvalidInputError("unknown intent '" + s + "': expected use, hold, lift-up, hand-out or receive");
}

std::string released_action_id(Intent i) {
  switch (i) {
    case Intent::Use: return "0001";
    case Intent::Hold: return "0002";
    case Intent::LiftUp: return "0003";
    case Intent::HandOut:
    case Intent::Receive: return "0004";
  }
  return "0001";
}

bool valid_object_id(const std::string& id) {
  if (id.empty() || id.size() > 128 || id[0] == '.') return false;
  for (unsigned char c : id)
    if (!(std::isalnum(c) || c == '.' || c == '_' || c == '-')) return false;
  return true;
}

double jaccard(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  if (a.empty() && b.empty()) return 1.0;
  std::size_t i = 0, j = 0, inter = 0;
  while (i < a.size() && j < b.size()) {
    int c = a[i].compare(b[j]);
    if (c == 0) {
      ++inter, ++i, ++j;
    } else if (c < 0) {
      ++i;
    } else {
      ++j;
    }
  }
  return double(inter) / double(a.size() + b.size() - inter);
}

// ---------------------------------------------------------------- intents

namespace {

bool has(const Part& p, const char* phrase) {
  return std::find(p.phrases.begin(), p.phrases.end(), phrase) != p.phrases.end();
}

bool is_functional(const Part& p, const Vocabulary& vocab) {
  for (const auto& ph : p.phrases) {
    const Phrase* q = vocab.find(ph);
    if (q && q->kind == PhraseKind::Function && q->name != kNoFunction) return true;
  }
  return false;
}

bool has_hand_action(const Part& p, const Vocabulary& vocab) {
  for (const auto& ph : p.phrases) {
    const Phrase* q = vocab.find(ph);
    if (q && q->kind == PhraseKind::HandAction) return true;
  }
  return false;
}

// Parts a finger actuates: pressing, squeezing, pulling or triggering.
bool is_actuated(const Part& p) {
  return has(p, "pressed by sth") || has(p, "squeeze by sth") || has(p, "pulled by sth") || has(p, "trigger sth");
}

int largest(const Object& o, const std::vector<int>& candidates) {
  int best = -1;
  for (int i : candidates)
    if (best < 0 || o.parts[std::size_t(i)].vertex_count > o.parts[std::size_t(best)].vertex_count) best = i;
  return best;
}

std::vector<int> all_parts(const Object& o) {
  std::vector<int> v(o.parts.size());
  std::iota(v.begin(), v.end(), 0);
  return v;
}

template <class Pred>
std::vector<int> parts_where(const Object& o, Pred pred) {
  std::vector<int> v;
  for (std::size_t i = 0; i < o.parts.size(); ++i)
    if (pred(o.parts[i])) v.push_back(int(i));
  return v;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

std::vector<IntentSupport> intents_of(const Object& o, const Vocabulary& vocab) {
  std::vector<IntentSupport> out;
  if (o.parts.empty()) {
    for (Intent i : kAllIntents) out.push_back({i, false, "", "the object has no parts"});
    return out;
  }
  auto functional = parts_where(o, [&](const Part& p) { return is_functional(p, vocab); });
  auto name = [&](int i) { return o.parts[std::size_t(i)].name; };

  // hold: the part held ("hold by sth"), else the handle, else the largest part.
  int hold = -1;
  std::string hold_reason;
  if (auto v = parts_where(o, [](const Part& p) { return has(p, "hold by sth"); }); !v.empty()) {
    hold = largest(o, v);
    hold_reason = quoted(name(hold)) + " is 'hold by sth'";
  } else if (auto w = parts_where(o, [](const Part& p) { return has(p, "handled by sth"); }); !w.empty()) {
    hold = largest(o, w);
    hold_reason = quoted(name(hold)) + " is 'handled by sth'";
  } else {
    hold = largest(o, all_parts(o));
    hold_reason = "no part is held or handled, so the largest part " + quoted(name(hold)) + " is grasped";
  }

  // use: the hand-action partner of the functional part(s).
  IntentSupport use{Intent::Use, false, "", ""};
  if (functional.empty()) {
    use.reason = "every part is 'no function', so there is nothing to use";
  } else {
    std::string fnames;
    for (int f : functional) fnames += (fnames.empty() ? "" : ", ") + quoted(name(f));
    int target = -1;
    std::string why;
    auto not_functional = [&](const Part& p) { return !is_functional(p, vocab); };
    if (auto a = parts_where(o, is_actuated); !a.empty()) {
      target = a.front();
      why = "it is actuated by a finger (pressed/squeezed/pulled/triggered)";
    } else if (auto h = parts_where(o, [&](const Part& p) { return has(p, "handled by sth") && not_functional(p); });
               !h.empty()) {
      target = largest(o, h);
      why = "it is the handle ('handled by sth')";
    } else if (auto h2 = parts_where(o, [](const Part& p) { return has(p, "handled by sth"); }); !h2.empty()) {
      target = largest(o, h2);
      why = "it is 'handled by sth'";
    } else if (auto g = parts_where(o, [](const Part& p) { return has(p, "hold by sth"); }); !g.empty()) {
      target = largest(o, g);
      why = "it is the part held ('hold by sth')";
    } else if (auto any = parts_where(o, [&](const Part& p) { return has_hand_action(p, vocab); }); !any.empty()) {
      target = any.front();
      why = "it is the only kind of part a hand acts on";
    } else {
      target = largest(o, functional);
      why = "no part names a hand action, so the largest functional part is grasped";
    }
    use = {Intent::Use, true, name(target), "acts on " + quoted(name(target)) + " because " + why +
                                                 "; function from " + fnames};
  }

  out.push_back(use);
  out.push_back({Intent::Hold, true, name(hold), "holds " + quoted(name(hold)) + ": " + hold_reason});
  out.push_back({Intent::LiftUp, true, name(hold),
                 "lifts by " + quoted(name(hold)) + ", the part held for a steady grasp"});

  // receive: the part the receiver needs to use the object (or hold it when there is no use).
  int receive = use.supported ? find_part(o, use.part) : hold;
  // hand-out: another sizeable part (>= 15% of the vertices), functional first, so the
  // receive part stays free; a single sizeable part is shared.
  int total = 0;
  for (const auto& p : o.parts) total += p.vertex_count;
  auto sizeable = [&](int i) {
    return i != receive && (total == 0 || o.parts[std::size_t(i)].vertex_count * 100 >= 15 * total);
  };
  std::vector<int> fcand, ocand;
  for (int i = 0; i < int(o.parts.size()); ++i)
    if (sizeable(i)) (std::find(functional.begin(), functional.end(), i) != functional.end() ? fcand : ocand).push_back(i);
  int handout = !fcand.empty() ? largest(o, fcand) : (!ocand.empty() ? largest(o, ocand) : receive);
  std::string handout_reason =
      handout == receive ? "grasps " + quoted(name(handout)) + " too (no other sizeable part), leaving room for the receiver"
                         : "grasps " + quoted(name(handout)) + " so that " + quoted(name(receive)) +
                               " stays free for the receiver";
  out.push_back({Intent::HandOut, true, name(handout), handout_reason});
  out.push_back({Intent::Receive, true, name(receive),
                 "takes " + quoted(name(receive)) + (use.supported ? ", the part needed to use it" : ", the part held")});
  return out;
}

// ---------------------------------------------------------------- clustering

std::vector<AffordanceCluster> cluster_by_affordance(const std::vector<const Object*>& objects, double min_similarity) {
  // Identical attribute sets merge first (similarity 1), so cluster the distinct sets with
  // count-weighted average linkage: the same result as object-level average linkage.
  std::map<std::vector<std::string>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < objects.size(); ++i) groups[attribute_set(*objects[i])].push_back(i);
  std::vector<std::vector<std::string>> sets;
  std::vector<std::vector<std::size_t>> members;
  for (auto& [s, m] : groups) {
    sets.push_back(s);
    members.push_back(m);
  }
  std::size_t m = sets.size();
  std::vector<std::vector<double>> sim(m, std::vector<double>(m, 0.0));
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j) sim[i][j] = sim[j][i] = jaccard(sets[i], sets[j]);
  // Cluster c: list of set indices; link(a, b) = sum over pairs of count*count*sim / (na*nb).
  std::vector<std::vector<std::size_t>> clusters(m);
  for (std::size_t i = 0; i < m; ++i) clusters[i] = {i};
  std::vector<double> weight(m);
  for (std::size_t i = 0; i < m; ++i) weight[i] = double(members[i].size());
  // pair_sum[a][b] = sum_{i in a, j in b} w_i w_j sim(i, j)
  std::vector<std::vector<double>> pair_sum(m, std::vector<double>(m, 0.0));
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < m; ++j) pair_sum[i][j] = weight[i] * weight[j] * sim[i][j];
  std::vector<double> cw = weight;
  std::vector<bool> alive(m, true);
  while (true) {
    double best = -1;
    std::size_t ba = 0, bb = 0;
    for (std::size_t a = 0; a < m; ++a) {
      if (!alive[a]) continue;
      for (std::size_t b = a + 1; b < m; ++b) {
        if (!alive[b]) continue;
        double link = pair_sum[a][b] / (cw[a] * cw[b]);
        if (link > best) best = link, ba = a, bb = b;
      }
    }
    if (best < min_similarity || best < 0) break;
    // Merge bb into ba.
    for (std::size_t c = 0; c < m; ++c) {
      if (!alive[c] || c == ba || c == bb) continue;
      pair_sum[ba][c] += pair_sum[bb][c];
      pair_sum[c][ba] = pair_sum[ba][c];
    }
    cw[ba] += cw[bb];
    alive[bb] = false;
    clusters[ba].insert(clusters[ba].end(), clusters[bb].begin(), clusters[bb].end());
  }
  std::vector<AffordanceCluster> out;
  for (std::size_t a = 0; a < m; ++a) {
    if (!alive[a]) continue;
    AffordanceCluster c;
    std::vector<std::size_t> idx;
    std::vector<std::string> shared = sets[clusters[a].front()];
    for (std::size_t s : clusters[a]) {
      idx.insert(idx.end(), members[s].begin(), members[s].end());
      std::vector<std::string> keep;
      std::set_intersection(shared.begin(), shared.end(), sets[s].begin(), sets[s].end(), std::back_inserter(keep));
      shared = keep;
    }
    std::sort(idx.begin(), idx.end());
    for (std::size_t i : idx) {
      c.ids.push_back(objects[i]->id);
      c.categories[objects[i]->category]++;
    }
    c.shared_attributes = shared;
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const AffordanceCluster& a, const AffordanceCluster& b) {
    return a.ids.size() > b.ids.size();
  });
  return out;
}

// ---------------------------------------------------------------- knowledge base

KnowledgeBase::KnowledgeBase() : KnowledgeBase(Taxonomy::builtin(), Vocabulary::builtin()) {}
KnowledgeBase::KnowledgeBase(Taxonomy taxonomy, Vocabulary vocabulary)
    : taxonomy_(std::move(taxonomy)), vocabulary_(std::move(vocabulary)) {}
KnowledgeBase::KnowledgeBase(KnowledgeBase&&) noexcept = default;
KnowledgeBase& KnowledgeBase::operator=(KnowledgeBase&&) noexcept = default;
KnowledgeBase::~KnowledgeBase() = default;

void KnowledgeBase::add_category(Category category) { taxonomy_.add(std::move(category)); }
void KnowledgeBase::add_phrase(Phrase phrase) { vocabulary_.add(std::move(phrase)); }

Object KnowledgeBase::check_object(Object o) const {
  const std::string what = "object '" + o.id + "'";
  if (!valid_object_id(o.id))
    throw InvalidInputError("object id '" + o.id +
                            "' is not valid: use 1-128 characters of letters, digits, '.', '_' or '-', not starting with '.'");
  if (find(o.id)) throw ConsistencyError("object id '" + o.id + "' already exists");
  if (o.category.empty()) throw ConsistencyError(what + " has no category");
  o.category = taxonomy_.at(o.category).name;
  if (o.name.empty()) o.name = o.id;
  if (!(o.scale > 0) || !std::isfinite(o.scale)) throw InvalidInputError(what + " has a non-positive scale");
  if (o.parts.empty()) throw ConsistencyError(what + " has no parts: give each part a name and phrases");
  const bool with_mesh = o.mesh.num_vertices() > 0;
  if (with_mesh) {
    geom::validate(o.mesh, what);
    if (o.mesh.num_faces() == 0) throw InvalidInputError(what + ": the mesh has no faces");
    o.num_vertices = o.mesh.num_vertices();
    o.num_faces = o.mesh.num_faces();
  }
  if (o.num_vertices < 0) throw InvalidInputError(what + " has a negative vertex count");
  std::set<std::string> names;
  for (auto& p : o.parts) {
    if (p.name.empty()) throw InvalidInputError(what + " has a part without a name");
    if (!names.insert(p.name).second) throw ConsistencyError(what + " has two parts named '" + p.name + "'");
    if (p.phrases.empty())
      throw ConsistencyError(what + ", part '" + p.name + "' has no attribute phrase (use 'no function' for none)");
    try {
      p.phrases = vocabulary_.canonicalize(p.phrases);
    } catch (const ConsistencyError& e) {
      throw ConsistencyError(what + ", part '" + p.name + "': " + e.what());
    }
    std::sort(p.vertices.begin(), p.vertices.end());
    p.vertices.erase(std::unique(p.vertices.begin(), p.vertices.end()), p.vertices.end());
    for (int v : p.vertices)
      if (v < 0 || v >= o.num_vertices)
        throw ConsistencyError(what + ", part '" + p.name + "' names vertex " + std::to_string(v) + " but the mesh has " +
                               std::to_string(o.num_vertices) + " vertices");
  }
  bool any_vertices = std::any_of(o.parts.begin(), o.parts.end(), [](const Part& p) { return !p.vertices.empty(); });
  if (with_mesh) {
    if (!any_vertices && !o.mesh.labels.empty()) {
      for (std::size_t v = 0; v < o.mesh.labels.size(); ++v) {
        int l = o.mesh.labels[v];
        if (l < -1 || l >= int(o.parts.size()))
          throw ConsistencyError(what + ": vertex " + std::to_string(v) + " has part label " + std::to_string(l) +
                                 " but there are " + std::to_string(o.parts.size()) + " parts");
      }
      parts_from_labels(o.parts, o.mesh.labels);
    } else if (!any_vertices && o.parts.size() == 1) {
      o.parts[0].vertices.resize(std::size_t(o.num_vertices));
      std::iota(o.parts[0].vertices.begin(), o.parts[0].vertices.end(), 0);
    } else if (!any_vertices) {
      throw ConsistencyError(what + " has " + std::to_string(o.parts.size()) +
                             " parts but no vertex sets or labels say which vertex is in which part");
    }
    std::vector<int> owner(std::size_t(o.num_vertices), -1);
    for (std::size_t i = 0; i < o.parts.size(); ++i)
      for (int v : o.parts[i].vertices) {
        if (owner[std::size_t(v)] >= 0)
          throw ConsistencyError(what + ": vertex " + std::to_string(v) + " is in both part '" +
                                 o.parts[std::size_t(owner[std::size_t(v)])].name + "' and part '" + o.parts[i].name + "'");
        owner[std::size_t(v)] = int(i);
      }
    for (std::size_t i = 0; i < o.parts.size(); ++i)
      if (o.parts[i].vertices.empty()) throw ConsistencyError(what + ", part '" + o.parts[i].name + "' has no vertices");
    o.mesh.labels = std::move(owner);
    for (auto& p : o.parts) p.vertex_count = int(p.vertices.size());
  } else {
    for (auto& p : o.parts) {
      if (!p.vertices.empty()) p.vertex_count = int(p.vertices.size());
      if (p.vertex_count < 0 || p.vertex_count > o.num_vertices)
        throw ConsistencyError(what + ", part '" + p.name + "' has " + std::to_string(p.vertex_count) +
                               " vertices but the object has " + std::to_string(o.num_vertices));
    }
  }
  return o;
}

const Object& KnowledgeBase::add_object(Object object) {
  Object checked = check_object(std::move(object));
  index_.emplace(checked.id, objects_.size());
  objects_.push_back(std::make_unique<Object>(std::move(checked)));
  return *objects_.back();
}

void KnowledgeBase::add_part(const std::string& object_id, Part part) {
  const Object& current = at(object_id);
  Object candidate = current;
  candidate.parts.push_back(std::move(part));
  // Re-run the object checks on the candidate without the duplicate-id check.
  candidate.id = object_id;
  std::size_t slot = index_.at(object_id);
  auto saved = std::move(objects_[slot]);
  index_.erase(object_id);
  try {
    if (candidate.mesh.num_vertices() > 0) {
      candidate.mesh.labels.clear();  // vertex sets decide
      if (candidate.parts.back().vertices.empty())
        throw ConsistencyError("object '" + object_id + "', new part '" + candidate.parts.back().name +
                               "' names no vertices");
    }
    Object checked = check_object(std::move(candidate));
    objects_[slot] = std::make_unique<Object>(std::move(checked));
  } catch (...) {
    objects_[slot] = std::move(saved);
    index_.emplace(object_id, slot);
    throw;
  }
  index_.emplace(object_id, slot);
}

const Object* KnowledgeBase::find(const std::string& id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : objects_[it->second].get();
}

const Object& KnowledgeBase::at(const std::string& id) const {
  const Object* o = find(id);
  if (!o) throw ConsistencyError("unknown object id '" + id + "'");
  return *o;
}

std::vector<const Object*> KnowledgeBase::objects() const {
  std::vector<const Object*> out;
  out.reserve(objects_.size());
  for (const auto& o : objects_) out.push_back(o.get());
  return out;
}

std::vector<const Object*> KnowledgeBase::objects_in_category(const std::string& category) const {
  const std::string name = taxonomy_.at(category).name;
  std::vector<const Object*> out;
  for (const auto& o : objects_)
    if (o->category == name) out.push_back(o.get());
  return out;
}

TopClass KnowledgeBase::top_class(const Object& object) const { return taxonomy_.at(object.category).top_class; }

std::vector<const Object*> KnowledgeBase::objects_in_top_class(TopClass top_class_) const {
  std::vector<const Object*> out;
  for (const auto& o : objects_)
    if (top_class(*o) == top_class_) out.push_back(o.get());
  return out;
}

std::vector<const Object*> KnowledgeBase::objects_with_phrase(const std::string& phrase) const {
  auto wanted = vocabulary_.resolve(phrase);
  std::vector<const Object*> out;
  for (const auto& o : objects_) {
    bool hit = false;
    for (const auto& p : o->parts)
      for (const Phrase* w : wanted) hit = hit || has(p, w->name.c_str());
    if (hit) out.push_back(o.get());
  }
  return out;
}

std::vector<const Part*> KnowledgeBase::parts_with_phrase(const std::string& object_id, const std::string& phrase) const {
  const Object& o = at(object_id);
  auto wanted = vocabulary_.resolve(phrase);
  std::vector<const Part*> out;
  for (const auto& p : o.parts) {
    bool hit = false;
    for (const Phrase* w : wanted) hit = hit || has(p, w->name.c_str());
    if (hit) out.push_back(&p);
  }
  return out;
}

std::vector<SimilarObject> KnowledgeBase::similar(const std::string& id, std::size_t k) const {
  const Object& self = at(id);
  auto mine = attribute_set(self);
  std::vector<SimilarObject> all;
  for (const auto& o : objects_) {
    if (o.get() == &self) continue;
    all.push_back({o->id, o->category, jaccard(mine, attribute_set(*o))});
  }
  std::sort(all.begin(), all.end(), [&](const SimilarObject& a, const SimilarObject& b) {
    if (a.similarity != b.similarity) return a.similarity > b.similarity;
    bool sa = a.category == self.category, sb = b.category == self.category;
    if (sa != sb) return sa;
    return a.id < b.id;
  });
  if (all.size() > k) all.resize(k);
  return all;
}

std::vector<AffordanceCluster> KnowledgeBase::clusters(double min_similarity) const {
  return cluster_by_affordance(objects(), min_similarity);
}

std::vector<IntentSupport> KnowledgeBase::intents(const std::string& id) const { return intents_of(at(id), vocabulary_); }

}  // namespace oakink::oak
