#pragma once
// Records copied from one repository into another, with what hangs off them: the cluster
// module's shards take their inputs from the main repository this way and the merge brings
// their results back. Ids stay as they are; nothing is recomputed.
#include <string>

#include "oakink/repo/store.hpp"

namespace oakink::repo {

// Copies the object (record, parts, phrases, mesh) of `from` into the transaction's
// repository, unless `to` has it. Returns true when it was copied. Throws ConsistencyError
// for an id `from` lacks or one `to` holds as an object of another category.
bool copy_object(const Repository& from, Repository& to, Transaction& tx, const std::string& id);

struct CopyResult {
  bool added = false;      // the interaction was new in `to`
  bool completed = false;  // it was there without metrics; the metrics and what follows them came
  int votes = 0;           // review votes written
  bool wrote() const { return added || completed; }
};

// Copies an interaction (record with its quality and review, contact, mapped contact, review
// votes) into the transaction's repository; the object must be there already. An interaction
// `to` holds already is completed when `from` has metrics for it and `to` has none (its
// quality, contact, review and votes are set from `from`); otherwise nothing is written, so
// copying twice writes once. Handover pairs are copied by copy_handover_pairs.
CopyResult copy_interaction(const Repository& from, Repository& to, Transaction& tx, const std::string& id);

// Adds the handover pairs of `from` on this object whose giver and receiver are both in `to`
// (or the transaction) and unpaired there. Returns the number added.
int copy_handover_pairs(const Repository& from, Repository& to, Transaction& tx, const std::string& object_id);

}  // namespace oakink::repo
