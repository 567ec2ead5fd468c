// The consensus rule of the review votes (review.hpp).
#include "oakink/repo/review.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"

namespace oakink::repo {

int required_reviewers(const Repository& repo) {
  if (auto v = repo.info("review.required")) {
    try {
      std::size_t used = 0;
      const int n = std::stoi(*v, &used);
      if (used == v->size() && n >= 1) return n;
    } catch (const std::exception&) {
    }
    throw ConsistencyError("repository info review.required is '" + *v + "', not a positive integer");
  }
  return kDefaultRequiredReviewers;
}

ink::Review review_decision(const std::vector<ReviewVote>& votes, int required) {
  require(required >= 1, "the number of required reviewers must be at least 1");
  ink::Review r;
  std::vector<const ReviewVote*> accepts;
  for (const ReviewVote& v : votes) {
    if (!v.accept) {  // any rejection decides (full consensus needed to accept)
      r.status = ink::ReviewStatus::Rejected;
      r.reviewer = v.reviewer;
      r.time = v.time;
      r.comment = v.comment;
      return r;
    }
    accepts.push_back(&v);
  }
  if (int(accepts.size()) < required) return r;
  r.status = ink::ReviewStatus::Accepted;
  std::string comments;
  for (const ReviewVote* v : accepts) {
    r.reviewer += (r.reviewer.empty() ? "" : ", ") + v->reviewer;
    r.time = std::max(r.time, v->time);
    if (!v->comment.empty()) comments += (comments.empty() ? "" : "; ") + v->reviewer + ": " + v->comment;
  }
  r.comment = comments;
  return r;
}

VoteResult vote_state(const Repository& repo, const std::string& interaction_id, int required) {
  VoteResult out;
  out.id = interaction_id;
  out.required = required > 0 ? required : required_reviewers(repo);
  const std::vector<ReviewVote> votes = repo.review_votes(interaction_id);
  for (const ReviewVote& v : votes) ++(v.accept ? out.accepts : out.rejects);
  out.status = review_decision(votes, out.required).status;
  return out;
}

VoteResult cast_vote(Repository& repo, const std::string& interaction_id, const std::string& reviewer, bool accept,
                     const std::string& comment, int required) {
  require(!reviewer.empty(), "a reviewer name is required");
  if (!repo.contains_interaction(interaction_id))
    throw ConsistencyError("unknown interaction '" + interaction_id + "'");
  const int needed = required > 0 ? required : required_reviewers(repo);
  Transaction tx(repo);
  tx.add_review_vote({interaction_id, reviewer, accept, comment, utc_now()});
  tx.commit();
  const ink::Review decision = review_decision(repo.review_votes(interaction_id), needed);
  if (repo.load_interaction(interaction_id).review != decision) repo.set_review(interaction_id, decision);
  return vote_state(repo, interaction_id, needed);
}

}  // namespace oakink::repo
