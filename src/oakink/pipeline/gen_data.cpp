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

std::string GenDataInputs::summary() const {
  return std::to_string(grasps.size()) + " grasps (" + std::to_string(source) + " source, " +
         std::to_string(transferred) + " transferred; " + std::to_string(mirrored) + " left hands mirrored) on " +
         std::to_string(objects.size()) + " objects; left out: " +
         std::to_string(skipped_rejected) + " rejected, " + std::to_string(skipped_left) + " left hands, " +
         std::to_string(skipped_receive) + " receive, " + std::to_string(skipped_transferred) + " transferred";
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
    if (is_transferred && !options.transferred) ++in.skipped_transferred;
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
