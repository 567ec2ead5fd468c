#pragma once
// Reviews by people (paper section 3.3, supplementary D), on the store's votes and ratings:
//  - Tink's filter review: per reviewer an accept / reject vote (repo::ReviewVote); the
//    interaction's decision follows from all its votes: rejected as soon as any reviewer
//    rejects (the automatic filter votes as "oakink-filter"), accepted when at least
//    `required` reviewers accepted and none rejected (the paper: 5 volunteers, full
//    consensus), else pending. `oakink tink review` and the viewer's review both cast
//    votes through cast_vote.
//  - the perceptual survey: per reviewer a 1-5 Likert answer to "the hand is interacting
//    naturally with the object" (repo::SurveyRating), its mean per provenance as the last row
//    of the paper's Table 6 (Repository::rating_summary).
#include <string>
#include <vector>

#include "oakink/ink/interaction.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::repo {

inline constexpr const char* kFilterReviewer = "oakink-filter";
inline constexpr int kDefaultRequiredReviewers = 5;

// repo info "review.required" when set (a positive integer, else ConsistencyError), else
// kDefaultRequiredReviewers.
int required_reviewers(const Repository& repo);
// The decision for these votes. \pre required >= 1
ink::Review review_decision(const std::vector<ReviewVote>& votes, int required);

struct VoteResult {
  std::string id;
  ink::ReviewStatus status = ink::ReviewStatus::Pending;
  int accepts = 0, rejects = 0, required = 0;
};
// Records the vote and stores the resulting decision (one transaction). required <= 0: from
// required_reviewers(). Throws ConsistencyError for an unknown interaction, InvalidInputError
// for an empty reviewer name.
VoteResult cast_vote(Repository& repo, const std::string& interaction_id, const std::string& reviewer, bool accept,
                     const std::string& comment = {}, int required = 0);
// The votes of an interaction counted against the required number, without voting.
VoteResult vote_state(const Repository& repo, const std::string& interaction_id, int required = 0);

}  // namespace oakink::repo
