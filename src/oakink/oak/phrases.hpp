#pragma once
// Attribute phrases: <verb (+prep), something> describing what a part does (function) or how a
// hand acts on it (hand action); paper Sec. 3.1 "Attribute" and supp. Table.
#include <string>
#include <vector>

#include "oakink/oak/taxonomy.hpp"

namespace oakink::oak {

enum class PhraseKind {
  Function,    // what the part does to other things: "cut sth", "contain sth", "no function"
  HandAction,  // what a hand does to the part: "handled by sth", "pressed by sth"
};
std::string to_string(PhraseKind k);  // "function" / "hand-action"
PhraseKind parse_phrase_kind(const std::string& s);

struct Phrase {
  std::string name;                  // canonical, paper spelling: "pump out sth"
  PhraseKind kind = PhraseKind::Function;
  Origin origin = Origin::Paper;
  std::string toolkit;               // spelling in the released toolkit ("pump_out_sth"), or ""
  std::vector<std::string> aliases;  // other accepted spellings (normalised on lookup)
};

// The canonical name of the phrase that means "this part has no function".
inline constexpr const char* kNoFunction = "no function";

// The phrase vocabulary with alias resolution.
class Vocabulary {
 public:
  // The paper's phrases ("flow in/out sth" split into "flow in sth" and "flow out sth") plus the
  // released toolkit's extra ones (secure, control, illuminate, draw sth; pulled by sth).
  static Vocabulary builtin();

  // What points into the vocabulary is refused on a temporary one (as Taxonomy's lookups).
  const std::vector<Phrase>& phrases() const& { return phrases_; }
  const std::vector<Phrase>& phrases() const&& = delete;
  // The phrase with exactly this canonical name (after normalisation); nullptr when unknown.
  const Phrase* find(const std::string& name) const&;
  const Phrase* find(const std::string& name) const&& = delete;
  // Every canonical phrase a spelling stands for: canonical names, toolkit spellings
  // ("held_by_hand" -> "hold by sth"), combined spellings ("screwed/unscrewed_by_hand" -> two
  // phrases, "flow in/out sth" -> two) and the toolkit's prefixes ("attach_to_<x>").
  // Throws ConsistencyError naming the spelling when nothing matches.
  std::vector<const Phrase*> resolve(const std::string& spelling) const&;
  std::vector<const Phrase*> resolve(const std::string& spelling) const&& = delete;
  // resolve() for a list, without duplicates, in first-seen order; returns canonical names.
  std::vector<std::string> canonicalize(const std::vector<std::string>& spellings) const;
  // Adds a phrase; throws ConsistencyError if its name or an alias already resolves and
  // InvalidInputError when the name is empty. Unchanged on error.
  void add(Phrase phrase);
  void check_addable(const Phrase& phrase) const;

 private:
  std::vector<const Phrase*> try_resolve(const std::string& spelling) const;
  std::vector<Phrase> phrases_;
};

}  // namespace oakink::oak
