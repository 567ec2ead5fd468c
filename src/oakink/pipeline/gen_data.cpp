#include "oakink/pipeline/gen_data.hpp"

#include <map>

#include "oakink/core/errors.hpp"
#include "oakink/hand/layer.hpp"

namespace oakink::pipeline {

int gen_intent_index(ink::Intent intent) {
  switch (intent) {
    case ink::Intent::Use: return 0;
    case ink::Intent::Hold: return 1;
    case ink::Intent::LiftUp: return 2;
    case ink::Intent::HandOut: return 3;
    case ink::Intent::Receive: return -1;
  }
  return -1;
}

ink::Intent gen_intent(int index) {
  static const ink::Intent intents[] = {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut};
  require(index >= 0 && index <= 3, "gen_intent: intent index " + std::to_string(index) + " is not 0..3");
  return intents[index];
}

std::string GenDataInputs::summary() const {
  if (handovers)
    return std::to_string(grasps.size()) + " handover pairs (" + std::to_string(stored_pairs) + " stored, " +
           std::to_string(transferred_pairs) + " from transfers) on " + std::to_string(objects.size()) +
           " objects; left out: " + std::to_string(skipped_rejected) + " with a rejected hand, " +
           std::to_string(skipped_left) + " with a left hand, " + std::to_string(skipped_touching) +
           " whose hands touch" + (skipped_transferred ? ", " + std::to_string(skipped_transferred) + " transferred" : "");
  return std::to_string(grasps.size()) + " grasps (" + std::to_string(source) + " source, " +
         std::to_string(transferred) + " transferred; " + std::to_string(mirrored) + " left hands mirrored) on " +
         std::to_string(objects.size()) + " objects; left out: " +
         std::to_string(skipped_rejected) + " rejected, " + std::to_string(skipped_left) + " left hands, " +
         std::to_string(skipped_receive) + " receive, " + std::to_string(skipped_transferred) + " transferred" +
         (skipped_generated ? ", " + std::to_string(skipped_generated) + " generated" : "");
}

GenDataInputs gen_dataset_inputs(const repo::Repository& repo, const GenDataOptions& options) {
  repo::InteractionQuery q;
  q.category = options.category;
  const std::vector<ink::Interaction> found = repo.find_interactions(q);
  GenDataInputs in;
  std::map<std::string, int> object_index;
  std::vector<const ink::Interaction*> kept;
  for (const ink::Interaction& x : found) {
    const bool is_transferred = x.provenance.kind == ink::ProvenanceKind::Transferred;
    if (x.provenance.kind == ink::ProvenanceKind::Generated) ++in.skipped_generated;
    else if (is_transferred && !options.transferred) ++in.skipped_transferred;
    else if (x.review.status == ink::ReviewStatus::Rejected && !options.include_rejected) ++in.skipped_rejected;
    else if (x.hand.side != hand::Side::Right && !options.mirror_left) ++in.skipped_left;
    else if (x.intent == ink::Intent::Receive) ++in.skipped_receive;
    else {
      kept.push_back(&x);
      object_index.emplace(x.hand.side == hand::Side::Right ? x.object_id : x.object_id + kMirroredSuffix, 0);
    }
  }
  if (kept.empty())
    throw InvalidInputError("gen data: no grasp of " +
                            (options.category.empty() ? std::string("any category") : "category '" + options.category + "'") +
                            " to train on (" +
                            std::to_string(found.size()) + " interactions found; " + in.summary() + ")");
  const std::string suffix = kMirroredSuffix;
  for (auto& [id, index] : object_index) {  // id order: the same inputs for the same repository
    index = int(in.objects.size());
    const bool mirrored = id.size() > suffix.size() && id.compare(id.size() - suffix.size(), suffix.size(), suffix) == 0;
    if (!mirrored) {
      in.objects.push_back({id, repo.load_object(id).mesh, {}});
    } else {
      const std::string original = id.substr(0, id.size() - suffix.size());
      in.objects.push_back({id, gen::mirror_mesh_x(repo.load_object(original).mesh), original});
    }
  }
  for (const ink::Interaction* x : kept) {
    const bool left = x->hand.side != hand::Side::Right;
    gen::DatasetGrasp g;
    g.object = object_index.at(left ? x->object_id + suffix : x->object_id);
    g.id = x->id;
    g.intent = gen_intent_index(x->intent);
    g.pose = left ? hand::mirror_pose(x->hand.pose) : x->hand.pose;
    g.shape = x->hand.shape;
    g.transl = x->hand.tsl;
    if (left) g.transl.x() = -g.transl.x();
    in.mirrored += left;
    in.grasps.push_back(std::move(g));
    (x->provenance.kind == ink::ProvenanceKind::Transferred ? in.transferred : in.source)++;
  }
  return in;
}

}  // namespace oakink::pipeline

namespace oakink::pipeline {

GenDataInputs handover_dataset_inputs(const repo::Repository& repo, const ink::HandLayers& layers,
                                      const GenDataOptions& options) {
  repo::InteractionQuery q;
  q.category = options.category;
  const std::vector<ink::Interaction> found = repo.find_interactions(q);
  std::map<std::string, const ink::Interaction*> by_id;
  std::map<std::pair<std::string, std::string>, const ink::Interaction*> transfer_of;  // (source, object)
  for (const ink::Interaction& x : found) {
    by_id.emplace(x.id, &x);
    if (x.provenance.kind == ink::ProvenanceKind::Transferred)
      transfer_of.emplace(std::make_pair(x.provenance.source_interaction, x.object_id), &x);
  }
  GenDataInputs in;
  in.handovers = true;
  struct Candidate {
    const ink::Interaction *giver, *receiver;
    bool transferred;
  };
  std::vector<Candidate> candidates;
  for (const ink::HandoverPair& p : repo.handover_pairs()) {
    const auto g = by_id.find(p.giver), r = by_id.find(p.receiver);
    if (g == by_id.end() || r == by_id.end()) continue;  // another category
    if (g->second->provenance.kind == ink::ProvenanceKind::Generated ||
        r->second->provenance.kind == ink::ProvenanceKind::Generated) {
      ++in.skipped_generated;
      continue;
    }
    const bool stored_transfer = g->second->provenance.kind == ink::ProvenanceKind::Transferred;
    if (stored_transfer && !options.transferred) ++in.skipped_transferred;
    else candidates.push_back({g->second, r->second, stored_transfer});
    if (stored_transfer || !options.transferred) continue;
    for (auto it = transfer_of.lower_bound({p.giver, std::string()}); it != transfer_of.end() && it->first.first == p.giver;
         ++it) {
      const auto rt = transfer_of.find({p.receiver, it->first.second});
      if (rt != transfer_of.end()) candidates.push_back({it->second, rt->second, true});
    }
  }
  std::map<std::string, int> object_index;
  std::vector<Candidate> kept;
  for (const Candidate& c : candidates) {
    const bool rejected = c.giver->review.status == ink::ReviewStatus::Rejected ||
                          c.receiver->review.status == ink::ReviewStatus::Rejected;
    if (rejected && !options.include_rejected) ++in.skipped_rejected;
    else if (c.giver->hand.side != hand::Side::Right || c.receiver->hand.side != hand::Side::Right) ++in.skipped_left;
    else if (ink::check_handover(layers, *c.giver, *c.receiver).hands_touch) ++in.skipped_touching;
    else {
      kept.push_back(c);
      object_index.emplace(c.receiver->object_id, 0);
    }
  }
  if (kept.empty())
    throw InvalidInputError("gen data: no handover pair of " +
                            (options.category.empty() ? std::string("any category") : "category '" + options.category + "'") +
                            " to train HoverGen on (" +
                            (candidates.empty() ? std::string("it has none") : in.summary()) +
                            "); synthesise handovers first (oakink ink synth --intent hand-out)");
  for (auto& [id, index] : object_index) {  // id order: the same inputs for the same repository
    index = int(in.objects.size());
    in.objects.push_back({id, repo.load_object(id).mesh, {}});
  }
  for (const Candidate& c : kept) {
    gen::DatasetGrasp g;
    g.object = object_index.at(c.receiver->object_id);
    g.id = c.receiver->id;
    g.intent = -1;  // receive
    g.pose = c.receiver->hand.pose;
    g.shape = c.receiver->hand.shape;
    g.transl = c.receiver->hand.tsl;
    g.giver = gen::GiverHand{c.giver->hand.pose, c.giver->hand.shape, c.giver->hand.tsl};
    in.grasps.push_back(std::move(g));
    (c.transferred ? in.transferred_pairs : in.stored_pairs)++;
    (c.transferred ? in.transferred : in.source)++;
  }
  return in;
}

}  // namespace oakink::pipeline
