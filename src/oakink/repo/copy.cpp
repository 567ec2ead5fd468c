#include "oakink/repo/copy.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"

namespace oakink::repo {

bool copy_object(const Repository& from, Repository& to, Transaction& tx, const std::string& id) {
  const auto record = from.find_object(id);
  if (!record) throw ConsistencyError("copy_object: " + from.root() + " has no object '" + id + "'");
  if (const auto have = to.find_object(id)) {
    if (have->category != record->category)
      throw ConsistencyError("object '" + id + "' is a " + record->category + " in " + from.root() + " but a " +
                             have->category + " in " + to.root());
    return false;
  }
  // The taxonomy and vocabulary additions the object needs travel with it.
  if (!to.taxonomy().find(record->category))
    if (const oak::Category* c = from.taxonomy().find(record->category)) tx.add_category(*c);
  for (const oak::Part& p : record->parts)
    for (const std::string& phrase : p.phrases)
      if (!to.vocabulary().find(phrase))
        if (const oak::Phrase* ph = from.vocabulary().find(phrase)) tx.add_phrase(*ph);
  tx.add_object(from.load_object(id));
  return true;
}

namespace {

void copy_attachments(const Repository& from, Transaction& tx, const std::string& id, CopyResult& r) {
  if (const auto c = from.find_contact(id)) tx.store_contact(id, c->map, c->method);
  if (const auto m = from.find_mapped_contact(id)) tx.store_mapped_contact(id, *m);
  for (const ReviewVote& v : from.review_votes(id)) {
    tx.add_review_vote(v);
    ++r.votes;
  }
  for (const SurveyRating& v : from.survey_ratings(id)) tx.add_survey_rating(v);
}

}  // namespace

CopyResult copy_interaction(const Repository& from, Repository& to, Transaction& tx, const std::string& id) {
  const auto x = from.find_interaction(id);
  if (!x) throw ConsistencyError("copy_interaction: " + from.root() + " has no interaction '" + id + "'");
  CopyResult r;
  const auto have = to.find_interaction(id);
  if (!have) {
    tx.add_interaction(*x);
    copy_attachments(from, tx, id, r);
    r.added = true;
    return r;
  }
  if (have->object_id != x->object_id || have->hand.side != x->hand.side)
    throw ConsistencyError("interaction '" + id + "' is on " + x->object_id + " in " + from.root() + " but on " +
                           have->object_id + " in " + to.root());
  if (have->quality || !x->quality) return r;
  tx.set_quality(id, *x->quality);
  if (x->review.status != have->review.status || x->review.comment != have->review.comment) tx.set_review(id, x->review);
  copy_attachments(from, tx, id, r);
  r.completed = true;
  return r;
}

int copy_handover_pairs(const Repository& from, Repository& to, Transaction& tx, const std::string& object_id) {
  const std::vector<ink::HandoverPair> have = to.handover_pairs(object_id);
  int added = 0;
  for (const ink::HandoverPair& p : from.handover_pairs(object_id)) {
    const bool paired = std::any_of(have.begin(), have.end(), [&](const ink::HandoverPair& q) {
      return q.giver == p.giver || q.receiver == p.receiver;
    });
    if (paired || !to.contains_interaction(p.giver) || !to.contains_interaction(p.receiver)) continue;
    tx.add_handover_pair(p);
    ++added;
  }
  return added;
}

}  // namespace oakink::repo
