#pragma once
// Internal to the repo module: a prepared SQLite statement with typed errors, and the few
// helpers every part of the store uses (exec, pragma_int, JSON string lists).
#include <sqlite3.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "oakink/core/errors.hpp"

namespace oakink::repo::detail {

// SQLite's result codes as the sentence a user can act on; SQLite's own text in brackets
// after it, for a bug report. BUSY / LOCKED and CONSTRAINT are handled where they arise.
inline std::string explain(int rc, sqlite3* db) {
  const std::string raw = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_FULL:
      return "the disk is full, so the write was refused and this transaction rolled back (SQLite: " + raw + ")";
    case SQLITE_READONLY:
      return "the repository cannot be written (a read-only file, folder or file system) (SQLite: " + raw + ")";
    case SQLITE_CANTOPEN:
      return "the database file cannot be opened (missing, a directory, or not permitted) (SQLite: " + raw + ")";
    case SQLITE_CORRUPT:
      return "the repository file is damaged; restore it from a copy, or read what is left with `sqlite3 FILE "
             ".recover` (SQLite: " + raw + ")";
    case SQLITE_NOTADB: return "the file is not an SQLite database (SQLite: " + raw + ")";
    case SQLITE_IOERR: {
      const int ext = db ? sqlite3_extended_errcode(db) : rc;
      if (ext == SQLITE_IOERR_WRITE || ext == SQLITE_IOERR_FSYNC || ext == SQLITE_IOERR_TRUNCATE)
        return "writing to the disk failed (a full disk or a file-size limit?), so this transaction rolled back "
               "(SQLite: " + raw + ")";
      return "reading or writing the disk failed (SQLite: " + raw + ")";
    }
    case SQLITE_NOMEM: return "out of memory (SQLite: " + raw + ")";
    case SQLITE_PERM: return "the operating system refused access to the file (SQLite: " + raw + ")";
    case SQLITE_TOOBIG: return "a value is larger than SQLite stores (SQLite: " + raw + ")";
    default: return raw;
  }
}

class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql, const std::string& where) : db_(db), where_(where) {
    if (sqlite3_prepare_v2(db, sql.c_str(), int(sql.size()), &s_, nullptr) != SQLITE_OK)
      throw IOError(where_ + ": cannot prepare SQL (" + sqlite3_errmsg(db) + ")");
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, const std::string& v) {
    check(sqlite3_bind_text(s_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Stmt& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(s_, i, v));
    return *this;
  }
  Stmt& bind(int i, int v) { return bind(i, std::int64_t(v)); }
  Stmt& bind(int i, double v) {
    check(sqlite3_bind_double(s_, i, v));
    return *this;
  }
  Stmt& bind_blob(int i, const void* data, std::size_t bytes) {
    check(sqlite3_bind_blob(s_, i, data, int(bytes), SQLITE_TRANSIENT));
    return *this;
  }
  Stmt& bind_null(int i) {
    check(sqlite3_bind_null(s_, i));
    return *this;
  }
  // True while a row is available.
  bool step() {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED)
      throw IOError(where_ + ": the repository is busy (another process is writing); try again");
    if (rc == SQLITE_CONSTRAINT) throw ConsistencyError(where_ + ": " + sqlite3_errmsg(db_));
    if ((rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB) throw ConsistencyError(where_ + ": " + explain(rc, db_));
    throw IOError(where_ + ": " + explain(rc, db_));
  }
  void run() {
    while (step()) {
    }
    sqlite3_reset(s_);
  }
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? std::string(reinterpret_cast<const char*>(t), std::size_t(sqlite3_column_bytes(s_, c))) : std::string();
  }
  std::int64_t int64(int c) const { return sqlite3_column_int64(s_, c); }
  double real(int c) const { return sqlite3_column_double(s_, c); }
  bool is_null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string blob(int c) const {
    const void* b = sqlite3_column_blob(s_, c);
    return b ? std::string(static_cast<const char*>(b), std::size_t(sqlite3_column_bytes(s_, c))) : std::string();
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) throw IOError(where_ + ": cannot bind a parameter (" + sqlite3_errmsg(db_) + ")");
  }
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  std::string where_;
};

inline void exec(sqlite3* db, const std::string& sql, const std::string& where) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED)
      throw IOError(where + ": the repository is locked by another writer; try again when it has finished");
    if (rc == SQLITE_NOTADB) throw ConsistencyError(where + ": not an SQLite database");
    if ((rc & 0xff) == SQLITE_CORRUPT) throw ConsistencyError(where + ": " + explain(rc, db));
    throw IOError(where + ": " + ((rc & 0xff) == SQLITE_ERROR ? msg : explain(rc, db)));
  }
}

inline std::int64_t pragma_int(sqlite3* db, const char* pragma, const std::string& where) {
  Stmt s(db, std::string("PRAGMA ") + pragma, where);
  return s.step() ? s.int64(0) : 0;
}

inline std::string json_list(const std::vector<std::string>& v) { return nlohmann::json(v).dump(); }
inline std::vector<std::string> parse_list(const std::string& s) {
  auto j = nlohmann::json::parse(s, nullptr, false);
  std::vector<std::string> out;
  if (j.is_array())
    for (const auto& x : j)
      if (x.is_string()) out.push_back(x.get<std::string>());
  return out;
}

}  // namespace oakink::repo::detail
