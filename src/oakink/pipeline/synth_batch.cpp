#include "oakink/pipeline/synth_batch.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <utility>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/oak/knowledge.hpp"

namespace oakink::pipeline {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The Oak rule's verdict on one intent ("" when supported).
std::string unsupported_reason(const std::vector<oak::IntentSupport>& supports, ink::Intent intent) {
  const oak::Intent oi = oak::parse_intent(ink::intent_name(intent));
  for (const auto& s : supports)
    if (s.intent == oi) return s.supported ? "" : (s.reason.empty() ? "not supported" : s.reason);
  return "not known to the Oak rules";
}

// Gives a synthesised grasp its repository id and, when it failed, a rejected review.
ink::Interaction to_record(const ink::SynthesisResult& r, const std::string& id) {
  ink::Interaction x = r.interaction;
  x.id = id;
  if (!r.report.success) {
    x.review.status = ink::ReviewStatus::Rejected;
    x.review.reviewer = kSynthesisReviewer;
    x.review.time = repo::utc_now();
    x.review.comment = r.report.failure;
  }
  return x;
}

struct Batch {
  repo::Repository& repo;
  const SynthBatchOptions& options;
  SynthBatchReport& report;
  ink::HandLayers layers;            // the batch's hand layers (pointers)
  std::string metrics_method;        // of the ranking metrics, which are the repository's
  std::vector<std::string> all_ids;  // new and already stored grasps of this run

  // A grasp whose candidates were ranked comes with the repository's metrics already: they and
  // its paper contact are stored with it, so the metrics pass does not measure it again.
  void store(repo::Transaction& tx, const ink::SynthesisResult& r, const std::string& id, const oak::Object& object) {
    ink::Interaction x = to_record(r, id);
    const bool measured = options.compute_metrics && r.report.metrics.has_value();
    if (measured) {
      ink::QualityMetrics q = to_quality(*r.report.metrics);
      q.computed_at = repo::utc_now();
      q.method = metrics_method;
      x.quality = q;
    }
    tx.add_interaction(x);
    if (measured) {
      const auto t = std::chrono::steady_clock::now();
      tx.store_contact(id, ink::interaction_contact(layers, x, object.mesh), "paper");
      report.contact_seconds += seconds_since(t);
      ++report.measured_by_synthesis;
    }
    report.ids.push_back(id);
    ++report.stored;
    if (r.report.success) {
      ++report.succeeded;
    } else {
      ++report.failed;
      report.failures.push_back(id + ": " + r.report.failure);
    }
  }
  void count(const ink::SynthesisResult& r) {
    ++report.synthesised;
    report.synthesis_ms += r.report.time_ms;
  }
};

}  // namespace

std::string synth_interaction_id(const std::string& object_id, ink::Intent intent, std::uint64_t seed, int k) {
  return "synth/" + object_id + "/" + ink::intent_name(intent) + "/" + std::to_string(seed) + "-" + std::to_string(k);
}

std::string SynthBatchReport::summary() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%d objects: %d grasps requested, %d stored (%d succeeded, %d failed and rejected), %d already stored, "
                "%d handover pairs, %zu intents skipped, %.1f s",
                objects, requested, stored, succeeded, failed, skipped_existing, handover_pairs, skipped_intents.size(),
                seconds);
  return buf;
}

SynthBatchReport synthesise_into(repo::Repository& repo, const SynthBatchOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  require(repo.writable(), "synthesise_into: the repository is open read-only");
  if (options.per_object < 1) throw InvalidInputError("per_object must be at least 1");
  const oak::Category* category = repo.taxonomy().find(options.category);
  if (!category) throw InvalidInputError("unknown category '" + options.category + "'");
  // Objects.
  std::vector<oak::Object> records;
  if (options.object_ids.empty()) {
    repo::ObjectQuery q;
    q.category = category->name;
    records = repo.find_objects(q);
  } else {
    for (const auto& id : options.object_ids) {
      auto o = repo.find_object(id);
      if (!o) throw InvalidInputError("unknown object '" + id + "'");
      if (o->category != category->name)
        throw InvalidInputError("object '" + id + "' is a " + o->category + ", not a " + category->name);
      records.push_back(std::move(*o));
    }
  }
  // Intents (in the order given, without repeats); hand-out and receive make one handover job.
  std::vector<ink::Intent> intents;
  if (options.intents.empty()) {
    intents = {ink::Intent::Use, ink::Intent::Hold, ink::Intent::LiftUp, ink::Intent::HandOut};
  } else {
    for (const auto& name : options.intents) {
      ink::Intent i = ink::parse_intent(name);  // InvalidInputError for an unknown name
      if (i == ink::Intent::Receive) i = ink::Intent::HandOut;
      if (std::find(intents.begin(), intents.end(), i) == intents.end()) intents.push_back(i);
    }
  }
  SynthBatchReport report;
  report.objects = int(records.size());
  const int N = options.per_object;
  for (ink::Intent i : intents) report.requested += int(records.size()) * N * (i == ink::Intent::HandOut ? 2 : 1);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(options.model);
  ink::SynthesisOptions so = options.synthesis;
  so.num_grasps = N;
  so.seed = options.seed;
  so.ranking = repository_metrics_options();  // candidates ranked by what the repository will store
  Batch batch{repo, options, report, layers.get(), metrics_method(so.ranking, options.model), {}};
  Progress progress("synth", records.size() * intents.size(), options.progress && !records.empty());

  for (const oak::Object& record : records) {
    const std::string& oid = record.id;
    std::optional<oak::Object> object;  // loaded when some grasp is missing
    std::unique_ptr<ink::GraspSynthesizer> right, left;
    auto synthesiser = [&](hand::Side side) -> const ink::GraspSynthesizer& {
      auto& s = side == hand::Side::Right ? right : left;
      if (!s) {
        const auto t = std::chrono::steady_clock::now();
        s = std::make_unique<ink::GraspSynthesizer>(side == hand::Side::Right ? *layers.right : *layers.left, *object,
                                                    so);
        report.prepare_seconds += seconds_since(t);
      }
      return *s;
    };
    const auto supports = oak::intents_of(record, repo.vocabulary());
    for (ink::Intent intent : intents) {
      const bool handover = intent == ink::Intent::HandOut;
      const std::vector<ink::Intent> sides =
          handover ? std::vector<ink::Intent>{ink::Intent::HandOut, ink::Intent::Receive} : std::vector{intent};
      // An intent the object does not support is reported, not an error.
      bool unsupported = false;
      for (ink::Intent i : sides)
        if (const std::string why = unsupported_reason(supports, i); !why.empty()) {
          report.skipped_intents.push_back(oid + ": " + ink::intent_name(i) + ": " + why);
          unsupported = true;
        }
      if (unsupported) {
        progress.advance(1, oid);
        continue;
      }
      // Which grasps are missing.
      std::vector<int> missing;
      for (int k = 0; k < N; ++k) {
        bool have = true;
        for (ink::Intent i : sides) {
          const std::string id = synth_interaction_id(oid, i, options.seed, k);
          if (repo.contains_interaction(id)) {
            ++report.skipped_existing;
            batch.all_ids.push_back(id);
          } else {
            have = false;
          }
        }
        if (!have) missing.push_back(k);
      }
      if (missing.empty()) {
        progress.advance(1, oid);
        continue;
      }
      if (!object) object = repo.load_object(oid);
      try {
        // Every grasp of the object and intent is synthesised first and stored afterwards in
        // one transaction, so the write lock is held for the writes alone: another writer of the
        // repository (a second `ink synth` on another category) waits milliseconds, not the
        // synthesis' seconds, and does not run into the store's busy timeout.
        std::vector<std::pair<ink::SynthesisResult, std::string>> results;
        std::vector<ink::HandoverPair> pairs;
        for (int k : missing) {
          if (!handover) {
            ink::SynthesisResult r = synthesiser(hand::Side::Right).synthesise_one(intent, k);
            batch.count(r);
            results.emplace_back(std::move(r), synth_interaction_id(oid, intent, options.seed, k));
            continue;
          }
          // Handover pair k: the giver's hand-out grasp, then the receiver's receive grasp
          // keeping clear of the giver's posed hand.
          const std::string gid = synth_interaction_id(oid, ink::Intent::HandOut, options.seed, k);
          const std::string rid = synth_interaction_id(oid, ink::Intent::Receive, options.seed, k);
          const bool giver_stored = repo.contains_interaction(gid), receiver_stored = repo.contains_interaction(rid);
          ink::SynthesisResult g = synthesiser(hand::Side::Right).synthesise_one(ink::Intent::HandOut, k);
          batch.count(g);
          ink::SynthesisObstacle obstacle = options.receiver_clearance;
          obstacle.mesh = ink::hand_mesh(*layers.right, g.interaction.hand);
          ink::SynthesisResult r = synthesiser(options.receiver_side).synthesise_one(ink::Intent::Receive, k, &obstacle);
          batch.count(r);
          const geom::Mesh receiver_mesh =
              ink::hand_mesh(layers.get().get(options.receiver_side), r.interaction.hand);
          const ink::HandoverCheck check = ink::check_hands_apart(obstacle.mesh, receiver_mesh);
          r.interaction.provenance.settings["giver"] = gid;
          r.interaction.provenance.settings["hands_min_distance_m"] = check.min_distance_m;
          if (check.hands_touch) {
            r.report.success = false;
            r.report.failure += std::string(r.report.failure.empty() ? "" : "; ") +
                                "the receiver's hand touches the giver's (" + check.summary() + ")";
          }
          // Ids already stored were counted as existing above; store the others.
          if (!giver_stored) results.emplace_back(std::move(g), gid);
          if (!receiver_stored) results.emplace_back(std::move(r), rid);
          const auto stored_pairs = repo.handover_pairs(oid);
          const bool paired = std::any_of(stored_pairs.begin(), stored_pairs.end(), [&](const ink::HandoverPair& p) {
            return p.giver == gid || p.receiver == rid;
          });
          if (!paired) pairs.push_back({gid, rid});
        }
        repo::Transaction tx(repo, kSynthesisReviewer);
        for (const auto& [r, id] : results) {
          batch.store(tx, r, id, *object);
          batch.all_ids.push_back(id);
        }
        for (const ink::HandoverPair& p : pairs) {
          tx.add_handover_pair(p);
          ++report.handover_pairs;
        }
        tx.commit();
      } catch (const InvalidInputError& e) {
        // The object lacks what the intent needs (e.g. a part without vertices).
        report.skipped_intents.push_back(oid + ": " + ink::intent_name(intent) + ": " + e.what());
      }
      progress.advance(1, oid);
    }
  }
  progress.finish();
  if (options.compute_metrics && !batch.all_ids.empty()) {
    MetricsBatchOptions mo;
    mo.ids = batch.all_ids;
    mo.recompute = false;  // grasps stored earlier keep their metrics
    mo.model = options.model;
    mo.progress = options.progress;
    mo.threads = options.threads;
    report.metrics = compute_metrics(repo, mo);
  }
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace oakink::pipeline
