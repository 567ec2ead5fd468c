// The review from the viewer (--review NAME): survey ratings (1-5) and accept / reject votes
// with the consensus rule of `oakink tink review` (repo/review.hpp), the queue of what this
// reviewer has not rated, and the mean score per provenance (the paper's Table 6, last row).
#include <algorithm>

#include "oakink/repo/review.hpp"
#include "oakink/serve/api_impl.hpp"

namespace oakink::serve {

namespace {

nlohmann::json vote_json(const repo::VoteResult& v) {
  return {{"status", ink::review_status_name(v.status)}, {"accepts", v.accepts}, {"rejects", v.rejects},
          {"required", v.required}};
}

}  // namespace

Response route_review_summary(Api::Impl& impl, const Request&) {
  auto r = impl.reader();
  const auto index = impl.current_index();
  nlohmann::json rows = nlohmann::json::array();
  for (const repo::RatingSummary& s : r->rating_summary())
    rows.push_back({{"provenance", s.provenance}, {"ratings", s.ratings}, {"interactions", s.interactions},
                    {"reviewers", s.reviewers}, {"mean_score", s.mean_score}});
  std::size_t mine = 0, pending = 0;
  for (const Summary& s : index->items) {
    mine += std::count(s.raters.begin(), s.raters.end(), impl.options.reviewer) > 0;
    pending += s.review == "pending";
  }
  int required = repo::kDefaultRequiredReviewers;
  try {
    required = repo::required_reviewers(*r);
  } catch (const std::exception&) {
  }
  return json_response({{"reviewer", impl.options.reviewer.empty() ? nlohmann::json() : nlohmann::json(impl.options.reviewer)},
                        {"statement", "The hand is interacting naturally with the object."},
                        {"scale", {{"1", "strongly disagree"}, {"2", "disagree"}, {"3", "neutral"}, {"4", "agree"}, {"5", "strongly agree"}}},
                        {"required_reviewers", required},
                        {"rated_by_me", mine},
                        {"pending_review", pending},
                        {"interactions", index->items.size()},
                        {"mean_score_by_provenance", rows}});
}

Response route_review_queue(Api::Impl& impl, const Request& req) {
  const auto index = impl.current_index();
  std::vector<const Summary*> items = filter_summaries(impl, *index, req);
  if (!impl.options.reviewer.empty() && req.param("unrated", "1") != "0")
    items.erase(std::remove_if(items.begin(), items.end(),
                               [&](const Summary* s) {
                                 return std::find(s->raters.begin(), s->raters.end(), impl.options.reviewer) !=
                                        s->raters.end();
                               }),
                items.end());
  return json_response(page_json(items, req));
}

Response route_review_post(Api::Impl& impl, const Request& req) {
  if (impl.options.reviewer.empty())
    throw HttpError(403, "the viewer is read-only: start it with --review NAME to vote and rate");
  if (req.content_type.rfind("application/json", 0) != 0)
    throw HttpError(415, "a review is posted as JSON (Content-Type: application/json), not '" +
                             req.content_type.substr(0, 80) + "'");
  const std::string id = Api::Impl::id_param(req);
  impl.summary(*impl.current_index(), id);
  nlohmann::json body;
  try {
    body = nlohmann::json::parse(req.body);
  } catch (const std::exception&) {
    throw HttpError(400, "the review body is not JSON");
  }
  if (!body.is_object()) throw HttpError(400, "the review body must be a JSON object {\"score\": 1-5, \"verdict\": ...}");
  std::optional<int> score;
  std::optional<bool> accept;
  std::string comment;
  if (body.contains("score") && !body["score"].is_null()) {
    if (!body["score"].is_number_integer() || body["score"].get<long long>() < 1 || body["score"].get<long long>() > 5)
      throw HttpError(400, "'score' must be an integer from 1 (strongly disagree) to 5 (strongly agree)");
    score = body["score"].get<int>();
  }
  if (body.contains("verdict") && !body["verdict"].is_null()) {
    const std::string v = body["verdict"].is_string() ? body["verdict"].get<std::string>() : "";
    if (v != "accept" && v != "reject") throw HttpError(400, "'verdict' must be \"accept\" or \"reject\"");
    accept = v == "accept";
  }
  if (body.contains("comment")) {
    if (!body["comment"].is_string()) throw HttpError(400, "'comment' must be a string");
    comment = body["comment"].get<std::string>();
    if (comment.size() > 2000) throw HttpError(400, "'comment' is longer than 2000 bytes");
  }
  if (!score && !accept) throw HttpError(400, "a review needs a 'score' (1-5), a 'verdict' (accept / reject) or both");
  nlohmann::json out = {{"interaction_id", id}, {"reviewer", impl.options.reviewer}};
  impl.write([&](repo::Repository& w) {
    if (score) {
      w.add_survey_rating({id, impl.options.reviewer, *score, ""});
      out["score"] = *score;
    }
    if (accept)
      out["vote"] = vote_json(repo::cast_vote(w, id, impl.options.reviewer, *accept, comment));
    else
      out["vote"] = vote_json(repo::vote_state(w, id));
  });
  return json_response(out);
}

}  // namespace oakink::serve
