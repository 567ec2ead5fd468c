#pragma once
// The Oak knowledge graph: taxonomy + attribute vocabulary + objects with phrase-labelled
// parts, with validated extension and the queries of paper Sec. 3.1 (by category, top class,
// attribute; affordance similarity and clusters; intents and the part each one acts on).
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "oakink/oak/object.hpp"
#include "oakink/oak/phrases.hpp"
#include "oakink/oak/taxonomy.hpp"

namespace oakink::oak {

// The five intents of the Ink recordings (paper Sec. 3.2.2).
enum class Intent { Use, Hold, LiftUp, HandOut, Receive };
inline constexpr Intent kAllIntents[] = {Intent::Use, Intent::Hold, Intent::LiftUp, Intent::HandOut, Intent::Receive};
std::string to_string(Intent i);        // "use", "hold", "lift-up", "hand-out", "receive"
Intent parse_intent(const std::string& s);  // also accepts "liftup", "handout", "handover" (-> hand-out)
// Released action id: use 0001, hold 0002, lift-up 0003, hand-out and receive 0004 (a pair).
std::string released_action_id(Intent i);

// Whether an object supports an intent and which part the hand acts on.
struct IntentSupport {
  Intent intent = Intent::Use;
  bool supported = false;
  std::string part;    // the part grasped / acted on; empty when unsupported
  std::string reason;  // the rule that decided, one sentence
};
// The rules (documented in docs/oak.md): 'use' needs a part with a function other than
// "no function" and acts on its hand-action partner (actuated part > handle > held part);
// 'hold' and 'lift-up' act on the held part ("hold by", then "handled by", then the largest);
// 'receive' takes the part needed to use the object afterwards; 'hand-out' grasps another
// sizeable part so that one stays free.
std::vector<IntentSupport> intents_of(const Object& object, const Vocabulary& vocabulary);

// Jaccard similarity |A n B| / |A u B| of two sorted unique sets (1 when both are empty).
double jaccard(const std::vector<std::string>& a, const std::vector<std::string>& b);

struct SimilarObject {
  std::string id;
  std::string category;
  double similarity = 0;  // Jaccard over attribute sets, in [0, 1]
};

struct AffordanceCluster {
  std::vector<std::string> ids;                // members, in insertion order
  std::vector<std::string> shared_attributes;  // phrases every member has
  std::map<std::string, int> categories;       // member count per category
};

// Average-linkage agglomerative clustering over Jaccard similarity of attribute sets; merging
// stops when no two clusters have mean similarity >= min_similarity. Objects with identical
// attribute sets always share a cluster. Largest clusters first.
std::vector<AffordanceCluster> cluster_by_affordance(const std::vector<const Object*>& objects,
                                                     double min_similarity);

class KnowledgeBase {
 public:
  // The built-in taxonomy and vocabulary, no objects.
  KnowledgeBase();
  KnowledgeBase(Taxonomy taxonomy, Vocabulary vocabulary);
  KnowledgeBase(KnowledgeBase&&) noexcept;
  KnowledgeBase& operator=(KnowledgeBase&&) noexcept;
  ~KnowledgeBase();

  const Taxonomy& taxonomy() const { return taxonomy_; }
  const Vocabulary& vocabulary() const { return vocabulary_; }

  // Extension. Each call validates first and changes nothing when it throws
  // (ConsistencyError for clashes with what is known, InvalidInputError for malformed input).
  void add_category(Category category);
  void add_phrase(Phrase phrase);
  // Adds an object with a mesh (full checks) or a record without one (mesh empty,
  // num_vertices set, part vertex sets empty or in range). Returns the stored object.
  const Object& add_object(Object object);
  // Adds a part to an existing object (vertices disjoint from the other parts').
  void add_part(const std::string& object_id, Part part);
  // The validation add_object() runs: returns the object with canonical category/phrases,
  // sorted part vertex sets, counts and labels filled in. Throws as add_object() would.
  Object check_object(Object object) const;

  std::size_t size() const { return objects_.size(); }
  const Object* find(const std::string& id) const;
  // Throws ConsistencyError when the id is unknown.
  const Object& at(const std::string& id) const;
  // All objects in insertion order.
  std::vector<const Object*> objects() const;
  std::vector<const Object*> objects_in_category(const std::string& category) const;
  std::vector<const Object*> objects_in_top_class(TopClass top_class) const;
  // Objects having a part with the phrase (any accepted spelling).
  std::vector<const Object*> objects_with_phrase(const std::string& phrase) const;
  // Parts of the object carrying the phrase.
  std::vector<const Part*> parts_with_phrase(const std::string& object_id, const std::string& phrase) const;
  TopClass top_class(const Object& object) const;

  // The k objects most similar to `id` by affordance (Jaccard over attribute sets), best
  // first; ties broken by same category, then id. The object itself is excluded.
  std::vector<SimilarObject> similar(const std::string& id, std::size_t k) const;
  std::vector<AffordanceCluster> clusters(double min_similarity) const;
  std::vector<IntentSupport> intents(const std::string& id) const;

 private:
  Taxonomy taxonomy_;
  Vocabulary vocabulary_;
  std::vector<std::unique_ptr<Object>> objects_;
  std::unordered_map<std::string, std::size_t> index_;
};

// Object ids become file names: 1-128 characters of [A-Za-z0-9._-], not starting with '.'.
bool valid_object_id(const std::string& id);

}  // namespace oakink::oak
