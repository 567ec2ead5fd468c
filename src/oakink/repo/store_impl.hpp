#pragma once
// Internal to the repo module: what a Repository holds (the open database, its version, the
// taxonomy and vocabulary with the repository's own additions), shared by the parts of the
// store (store.cpp: opening, objects, transactions; interactions.cpp: the Ink tables).
#include <sqlite3.h>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/repo/sqlite.hpp"
#include "oakink/repo/store.hpp"

namespace oakink::repo {

struct Repository::Impl {
  std::string root;
  std::string where;  // "repository '<root>'" for messages
  sqlite3* db = nullptr;
  bool writable = false;
  int version = 0;
  bool in_transaction = false;
  oak::Taxonomy taxonomy = oak::Taxonomy::builtin();
  oak::Vocabulary vocabulary = oak::Vocabulary::builtin();

  ~Impl() {
    if (db) sqlite3_close_v2(db);
  }

  // Rows of `table` (a table of the schema, never user input), and whether one has this id.
  std::size_t count_rows(const char* table) const {
    detail::Stmt s(db, std::string("SELECT COUNT(*) FROM ") + table, where);
    return s.step() ? std::size_t(s.int64(0)) : 0;
  }
  bool has_row(const char* table, const std::string& id) const {
    detail::Stmt s(db, std::string("SELECT 1 FROM ") + table + " WHERE id = ?", where);
    s.bind(1, id);
    return s.step();
  }

  // Throws ConsistencyError unless the interaction is stored.
  void require_interaction(const std::string& id, const std::string& what) const {
    if (!has_row("interactions", id)) throw ConsistencyError(what + ": no such interaction in " + where);
  }

  void load_extensions() {
    taxonomy = oak::Taxonomy::builtin();
    vocabulary = oak::Vocabulary::builtin();
    detail::Stmt c(db, "SELECT name, top_class, synset, definition, aliases FROM categories ORDER BY rowid", where);
    while (c.step()) {
      oak::Category cat{c.text(0), oak::parse_top_class(c.text(1)), c.text(2), c.text(3), detail::parse_list(c.text(4)), oak::Origin::User};
      // A later built-in of the same name wins over an old user addition.
      try {
        taxonomy.add(cat);
      } catch (const ConsistencyError&) {
      }
    }
    detail::Stmt p(db, "SELECT name, kind, toolkit, aliases FROM phrases ORDER BY rowid", where);
    while (p.step()) {
      oak::Phrase ph{p.text(0), oak::parse_phrase_kind(p.text(1)), oak::Origin::User, p.text(2), detail::parse_list(p.text(3))};
      try {
        vocabulary.add(ph);
      } catch (const ConsistencyError&) {
      }
    }
  }

  void migrate(bool fresh, const std::vector<Migration>& migrations) {
    for (const auto& m : migrations) {
      if (m.version <= version) continue;
      if (m.foreign_keys_off) detail::exec(db, "PRAGMA foreign_keys = OFF", where);  // a no-op inside a transaction
      struct KeysBackOn {
        sqlite3* db;
        bool on;
        ~KeysBackOn() {
          if (on) sqlite3_exec(db, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
        }
      } keys_back_on{db, m.foreign_keys_off};
      detail::exec(db, "BEGIN IMMEDIATE", where);
      try {
        // Another writer may have migrated between our version check and the lock.
        if (detail::pragma_int(db, "user_version", where) >= m.version) {
          detail::exec(db, "COMMIT", where);
          version = m.version;
          continue;
        }
        detail::exec(db, m.sql, where + ", migration " + std::to_string(m.version) + " (" + m.name + ")");
        if (m.foreign_keys_off) {
          detail::Stmt check(db, "PRAGMA foreign_key_check", where);
          if (check.step())
            throw ConsistencyError(where + ", migration " + std::to_string(m.version) +
                                   ": a foreign key no longer holds (table " + check.text(0) + "); nothing was changed");
        }
        detail::Stmt info(db, "INSERT OR REPLACE INTO repository_info (key, value) VALUES (?, ?)", where);
        info.bind(1, "migration." + std::to_string(m.version)).bind(2, m.name + " (applied " + utc_now() + ")").run();
        if (fresh && m.version == 1) {
          detail::Stmt s(db, "INSERT INTO repository_info (key, value) VALUES (?, ?)", where);
          for (auto [k, v] : std::vector<std::pair<std::string, std::string>>{
                   {"created_at", utc_now()}, {"created_by", default_user()}, {"format", "oakink repository"}}) {
            s.bind(1, k).bind(2, v).run();
            s.reset();
          }
        }
        detail::exec(db, "PRAGMA user_version = " + std::to_string(m.version), where);
        detail::exec(db, "COMMIT", where);
      } catch (...) {
        sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
      version = m.version;
    }
  }
};

}  // namespace oakink::repo
