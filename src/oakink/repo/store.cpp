#include "oakink/repo/store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <bit>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/hand/regions.hpp"

namespace fs = std::filesystem;

namespace oakink::repo {

std::string default_repository_dir() {
  if (const char* env = std::getenv("OAKINK_REPO"); env && *env) return env;
  return "oakink-repo";
}

namespace {

// ---------------------------------------------------------------- schema

// Append-only: a released migration never changes. Migration 2 holds the Ink tables
// (interactions, contacts, handover pairs), referencing objects(id).
const std::vector<Migration>& builtin_migrations() {
  static const std::vector<Migration> m = {
      {1, "oak: objects, parts, phrases, user extensions of the taxonomy and vocabulary", R"SQL(
CREATE TABLE repository_info (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
-- User additions only; the built-in taxonomy and vocabulary live in the program.
CREATE TABLE categories (
  name       TEXT PRIMARY KEY,
  top_class  TEXT NOT NULL CHECK (top_class IN ('maniptool', 'functool')),
  synset     TEXT NOT NULL,
  definition TEXT NOT NULL,
  aliases    TEXT NOT NULL DEFAULT '[]',
  user       TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE phrases (
  name       TEXT PRIMARY KEY,
  kind       TEXT NOT NULL CHECK (kind IN ('function', 'hand-action')),
  toolkit    TEXT NOT NULL DEFAULT '',
  aliases    TEXT NOT NULL DEFAULT '[]',
  user       TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE objects (
  id            TEXT PRIMARY KEY,
  name          TEXT NOT NULL,
  category      TEXT NOT NULL,
  source        TEXT NOT NULL,
  scale         REAL NOT NULL,
  num_vertices  INTEGER NOT NULL,
  num_faces     INTEGER NOT NULL,
  extent_x      REAL NOT NULL,
  extent_y      REAL NOT NULL,
  extent_z      REAL NOT NULL,
  mesh_file     TEXT NOT NULL,
  generator     TEXT NOT NULL DEFAULT '',
  seed          INTEGER,
  params        TEXT NOT NULL DEFAULT '{}',
  imported_from TEXT NOT NULL DEFAULT '',
  user          TEXT NOT NULL DEFAULT '',
  created_at    TEXT NOT NULL
);
CREATE INDEX objects_by_category ON objects (category);
CREATE TABLE parts (
  object_id    TEXT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
  part_index   INTEGER NOT NULL,
  name         TEXT NOT NULL,
  num_vertices INTEGER NOT NULL,
  PRIMARY KEY (object_id, part_index),
  UNIQUE (object_id, name)
);
CREATE TABLE part_phrases (
  object_id  TEXT NOT NULL,
  part_index INTEGER NOT NULL,
  position   INTEGER NOT NULL,
  phrase     TEXT NOT NULL,
  PRIMARY KEY (object_id, part_index, position),
  FOREIGN KEY (object_id, part_index) REFERENCES parts (object_id, part_index) ON DELETE CASCADE
);
CREATE INDEX part_phrases_by_phrase ON part_phrases (phrase, object_id);
)SQL"},
      {2, "ink: interactions, contacts, handover pairs", R"SQL(
-- One hand on one object (ink::Interaction). hand_params: 61 little-endian float64
-- (pose 48 axis-angle rad, shape 10, tsl 3 m) in the object's canonical frame;
-- object_pose: 16 little-endian float64, row-major 4 x 4 (canonical -> world).
CREATE TABLE interactions (
  id                 TEXT PRIMARY KEY,
  object_id          TEXT NOT NULL REFERENCES objects (id),
  hand_side          TEXT NOT NULL CHECK (hand_side IN ('right', 'left')),
  hand_params        BLOB NOT NULL CHECK (length(hand_params) = 488),
  object_pose        BLOB NOT NULL CHECK (length(object_pose) = 128),
  intent             TEXT NOT NULL CHECK (intent IN ('use', 'hold', 'lift-up', 'hand-out', 'receive')),
  subject_id         TEXT NOT NULL DEFAULT '',
  grasp_id           TEXT NOT NULL DEFAULT '',
  provenance         TEXT NOT NULL CHECK (provenance IN ('recorded', 'synthesised', 'transferred', 'imported')),
  source_interaction TEXT NOT NULL DEFAULT '',
  provenance_path    TEXT NOT NULL DEFAULT '',
  source_sequence    TEXT NOT NULL DEFAULT '',
  settings           TEXT NOT NULL DEFAULT '{}',
  metrics            TEXT,
  review_status      TEXT NOT NULL DEFAULT 'pending' CHECK (review_status IN ('pending', 'accepted', 'rejected')),
  reviewer           TEXT NOT NULL DEFAULT '',
  reviewed_at        TEXT NOT NULL DEFAULT '',
  review_comment     TEXT NOT NULL DEFAULT '',
  user               TEXT NOT NULL DEFAULT '',
  created_at         TEXT NOT NULL
);
CREATE INDEX interactions_by_object ON interactions (object_id);
CREATE INDEX interactions_by_intent ON interactions (intent);
CREATE INDEX interactions_by_provenance ON interactions (provenance);
-- Contact on the object's vertices: region int8 (-1 none, 0..16) and contactness
-- little-endian float64 per vertex.
CREATE TABLE contacts (
  interaction_id TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  method         TEXT NOT NULL CHECK (method IN ('paper', 'tink')),
  num_points     INTEGER NOT NULL,
  region         BLOB NOT NULL CHECK (length(region) = num_points),
  contactness    BLOB NOT NULL CHECK (length(contactness) = 8 * num_points),
  computed_at    TEXT NOT NULL
);
CREATE TABLE handover_pairs (
  give_id    TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  receive_id TEXT NOT NULL UNIQUE REFERENCES interactions (id) ON DELETE CASCADE,
  object_id  TEXT NOT NULL REFERENCES objects (id),
  created_at TEXT NOT NULL
);
CREATE INDEX handover_pairs_by_object ON handover_pairs (object_id);
)SQL"},
      {3, "tink: mapped contacts of transferred interactions, review votes", R"SQL(
-- Tink's contact mapped onto the target: num_points points (3 little-endian float64 each,
-- m, canonical frame), region int8 (0..16) and contactness little-endian float64 per point.
CREATE TABLE mapped_contacts (
  interaction_id TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  method         TEXT NOT NULL,
  num_points     INTEGER NOT NULL,
  points         BLOB NOT NULL CHECK (length(points) = 24 * num_points),
  region         BLOB NOT NULL CHECK (length(region) = num_points),
  contactness    BLOB NOT NULL CHECK (length(contactness) = 8 * num_points),
  computed_at    TEXT NOT NULL
);
-- One vote per reviewer and interaction (a later vote replaces the earlier one).
CREATE TABLE review_votes (
  interaction_id TEXT NOT NULL REFERENCES interactions (id) ON DELETE CASCADE,
  reviewer       TEXT NOT NULL CHECK (reviewer <> ''),
  accept         INTEGER NOT NULL CHECK (accept IN (0, 1)),
  comment        TEXT NOT NULL DEFAULT '',
  voted_at       TEXT NOT NULL,
  PRIMARY KEY (interaction_id, reviewer)
);
)SQL"},
      {4, "gen: the provenance 'generated' (interactions rebuilt with the wider CHECK)", R"SQL(
-- SQLite's twelve-step table rebuild (sqlite.org/lang_altertable.html#otheralter), run with
-- foreign keys off so that dropping the old table cascades nowhere; the other tables'
-- REFERENCES interactions (id) clauses name the new table once it is renamed.
CREATE TABLE interactions_v4 (
  id                 TEXT PRIMARY KEY,
  object_id          TEXT NOT NULL REFERENCES objects (id),
  hand_side          TEXT NOT NULL CHECK (hand_side IN ('right', 'left')),
  hand_params        BLOB NOT NULL CHECK (length(hand_params) = 488),
  object_pose        BLOB NOT NULL CHECK (length(object_pose) = 128),
  intent             TEXT NOT NULL CHECK (intent IN ('use', 'hold', 'lift-up', 'hand-out', 'receive')),
  subject_id         TEXT NOT NULL DEFAULT '',
  grasp_id           TEXT NOT NULL DEFAULT '',
  provenance         TEXT NOT NULL CHECK (provenance IN ('recorded', 'synthesised', 'transferred', 'imported',
                                                        'generated')),
  source_interaction TEXT NOT NULL DEFAULT '',
  provenance_path    TEXT NOT NULL DEFAULT '',
  source_sequence    TEXT NOT NULL DEFAULT '',
  settings           TEXT NOT NULL DEFAULT '{}',
  metrics            TEXT,
  review_status      TEXT NOT NULL DEFAULT 'pending' CHECK (review_status IN ('pending', 'accepted', 'rejected')),
  reviewer           TEXT NOT NULL DEFAULT '',
  reviewed_at        TEXT NOT NULL DEFAULT '',
  review_comment     TEXT NOT NULL DEFAULT '',
  user               TEXT NOT NULL DEFAULT '',
  created_at         TEXT NOT NULL
);
INSERT INTO interactions_v4 SELECT * FROM interactions;
DROP TABLE interactions;
ALTER TABLE interactions_v4 RENAME TO interactions;
CREATE INDEX interactions_by_object ON interactions (object_id);
CREATE INDEX interactions_by_intent ON interactions (intent);
CREATE INDEX interactions_by_provenance ON interactions (provenance);
)SQL", true},
  };
  return m;
}

// ---------------------------------------------------------------- sqlite helpers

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
    throw IOError(where_ + ": " + sqlite3_errmsg(db_));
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

void exec(sqlite3* db, const std::string& sql, const std::string& where) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED)
      throw IOError(where + ": the repository is locked by another writer; try again when it has finished");
    if (rc == SQLITE_NOTADB) throw ConsistencyError(where + ": not an SQLite database");
    throw IOError(where + ": " + msg);
  }
}

std::int64_t pragma_int(sqlite3* db, const char* pragma, const std::string& where) {
  Stmt s(db, std::string("PRAGMA ") + pragma, where);
  return s.step() ? s.int64(0) : 0;
}

std::string json_list(const std::vector<std::string>& v) { return nlohmann::json(v).dump(); }
std::vector<std::string> parse_list(const std::string& s) {
  auto j = nlohmann::json::parse(s, nullptr, false);
  std::vector<std::string> out;
  if (j.is_array())
    for (const auto& x : j)
      if (x.is_string()) out.push_back(x.get<std::string>());
  return out;
}

}  // namespace

const std::vector<Migration>& schema_migrations() { return builtin_migrations(); }

int latest_schema_version() { return schema_migrations().back().version; }

std::string default_user() {
  for (const char* v : {"OAKINK_USER", "USER", "LOGNAME"})
    if (const char* s = std::getenv(v); s && *s) return s;
  return "";
}

std::string utc_now() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// ---------------------------------------------------------------- repository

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

  void load_extensions() {
    taxonomy = oak::Taxonomy::builtin();
    vocabulary = oak::Vocabulary::builtin();
    Stmt c(db, "SELECT name, top_class, synset, definition, aliases FROM categories ORDER BY rowid", where);
    while (c.step()) {
      oak::Category cat{c.text(0), oak::parse_top_class(c.text(1)), c.text(2), c.text(3), parse_list(c.text(4)), oak::Origin::User};
      // A later built-in of the same name wins over an old user addition.
      try {
        taxonomy.add(cat);
      } catch (const ConsistencyError&) {
      }
    }
    Stmt p(db, "SELECT name, kind, toolkit, aliases FROM phrases ORDER BY rowid", where);
    while (p.step()) {
      oak::Phrase ph{p.text(0), oak::parse_phrase_kind(p.text(1)), oak::Origin::User, p.text(2), parse_list(p.text(3))};
      try {
        vocabulary.add(ph);
      } catch (const ConsistencyError&) {
      }
    }
  }

  void migrate(bool fresh, const std::vector<Migration>& migrations) {
    for (const auto& m : migrations) {
      if (m.version <= version) continue;
      if (m.foreign_keys_off) exec(db, "PRAGMA foreign_keys = OFF", where);  // a no-op inside a transaction
      struct KeysBackOn {
        sqlite3* db;
        bool on;
        ~KeysBackOn() {
          if (on) sqlite3_exec(db, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
        }
      } keys_back_on{db, m.foreign_keys_off};
      exec(db, "BEGIN IMMEDIATE", where);
      try {
        // Another writer may have migrated between our version check and the lock.
        if (pragma_int(db, "user_version", where) >= m.version) {
          exec(db, "COMMIT", where);
          version = m.version;
          continue;
        }
        exec(db, m.sql, where + ", migration " + std::to_string(m.version) + " (" + m.name + ")");
        if (m.foreign_keys_off) {
          Stmt check(db, "PRAGMA foreign_key_check", where);
          if (check.step())
            throw ConsistencyError(where + ", migration " + std::to_string(m.version) +
                                   ": a foreign key no longer holds (table " + check.text(0) + "); nothing was changed");
        }
        Stmt info(db, "INSERT OR REPLACE INTO repository_info (key, value) VALUES (?, ?)", where);
        info.bind(1, "migration." + std::to_string(m.version)).bind(2, m.name + " (applied " + utc_now() + ")").run();
        if (fresh && m.version == 1) {
          Stmt s(db, "INSERT INTO repository_info (key, value) VALUES (?, ?)", where);
          for (auto [k, v] : std::vector<std::pair<std::string, std::string>>{
                   {"created_at", utc_now()}, {"created_by", default_user()}, {"format", "oakink repository"}}) {
            s.bind(1, k).bind(2, v).run();
            s.reset();
          }
        }
        exec(db, "PRAGMA user_version = " + std::to_string(m.version), where);
        exec(db, "COMMIT", where);
      } catch (...) {
        sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
      version = m.version;
    }
  }
};

Repository::Repository(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Repository::Repository(Repository&&) noexcept = default;
Repository& Repository::operator=(Repository&&) noexcept = default;
Repository::~Repository() = default;

Repository Repository::open(const std::string& dir, OpenMode mode) { return open(dir, mode, schema_migrations()); }

Repository Repository::open(const std::string& dir, OpenMode mode, const std::vector<Migration>& migrations) {
  require(!dir.empty(), "repository path is empty");
  require(!migrations.empty(), "the migration list is empty");
  for (std::size_t i = 0; i < migrations.size(); ++i)
    require(migrations[i].version == int(i) + 1, "migration " + std::to_string(i) + " has version " +
                                                     std::to_string(migrations[i].version) + ", expected " +
                                                     std::to_string(i + 1) + " (versions run 1, 2, ... in order)");
  const int latest = migrations.back().version;
  fs::path root(dir);
  const std::string where = "repository '" + dir + "'";
  std::error_code ec;
  bool created_dir = false;
  if (!fs::exists(root, ec)) {
    if (mode != OpenMode::Create)
      throw ConsistencyError("no oakink repository at '" + dir +
                             "': the directory does not exist (create one with `oakink oak build --out " + dir + "`)");
    fs::create_directories(root, ec);
    if (ec) throw IOError("cannot create repository directory '" + dir + "': " + ec.message());
    created_dir = true;
  } else if (!fs::is_directory(root, ec)) {
    throw ConsistencyError("'" + dir + "' is not a directory, so it cannot be an oakink repository");
  }
  fs::path db_path = root / kDatabaseFile;
  bool fresh = false;
  if (!fs::exists(db_path, ec)) {
    if (mode != OpenMode::Create)
      throw ConsistencyError("'" + dir + "' is not an oakink repository (it has no " + kDatabaseFile +
                             "); create one with `oakink oak build --out DIR`");
    if (!fs::is_empty(root, ec))
      throw ConsistencyError("'" + dir + "' is not empty and holds no " + std::string(kDatabaseFile) +
                             ": it is not an oakink repository, so nothing was written into it");
    fresh = true;
  }
  auto impl = std::make_unique<Impl>();
  impl->root = root.string();
  impl->where = where;
  impl->writable = mode != OpenMode::ReadOnly;
  auto cleanup_fresh = [&] {
    if (impl->db) sqlite3_close_v2(impl->db), impl->db = nullptr;
    if (fresh) {
      fs::remove(db_path, ec);
      fs::remove(root / (std::string(kDatabaseFile) + "-wal"), ec);
      fs::remove(root / (std::string(kDatabaseFile) + "-shm"), ec);
      fs::remove_all(root / kMeshDir, ec);
    }
    if (created_dir) fs::remove_all(root, ec);
  };
  try {
    // Read-only use still opens the file read-write when it can (with PRAGMA query_only):
    // the last connection to close then removes the -wal/-shm files, so reading leaves the
    // directory exactly as it was. A read-only file falls back to a read-only connection.
    int flags = SQLITE_OPEN_READWRITE;
    if (fresh) flags |= SQLITE_OPEN_CREATE;
    if (mode == OpenMode::ReadOnly && ::access(db_path.c_str(), W_OK) != 0) flags = SQLITE_OPEN_READONLY;
    int rc = sqlite3_open_v2(db_path.c_str(), &impl->db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
    if (rc != SQLITE_OK)
      throw IOError("cannot open '" + db_path.string() + "': " + (impl->db ? sqlite3_errmsg(impl->db) : "out of memory"));
    sqlite3_busy_timeout(impl->db, 10000);
    if (!fresh) {
      std::int64_t app = 0, version = 0;
      try {
        app = pragma_int(impl->db, "application_id", where);
        version = pragma_int(impl->db, "user_version", where);
      } catch (const Error&) {
        throw ConsistencyError("'" + db_path.string() + "' is not an SQLite database, so '" + dir +
                               "' is not an oakink repository; it was left untouched");
      }
      if (app != kApplicationId) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "has application_id 0x%08llx, not oakink's 0x%08x",
                      static_cast<unsigned long long>(app), unsigned(kApplicationId));
        throw ConsistencyError("'" + db_path.string() + "' " + buf + ", so '" + dir +
                               "' is not an oakink repository; it was left untouched");
      }
      if (version > latest)
        throw ConsistencyError(where + " has schema version " + std::to_string(version) +
                               ", newer than this oakink understands (" + std::to_string(latest) +
                               "); upgrade oakink");
      if (version < 1) throw ConsistencyError(where + " has no schema (user_version 0); it was left untouched");
      impl->version = int(version);
    }
    exec(impl->db, "PRAGMA foreign_keys = ON", where);
    if (mode == OpenMode::ReadOnly) exec(impl->db, "PRAGMA query_only = ON", where);
    if (fresh) {
      // WAL: readers never block the writer and see the last committed state.
      exec(impl->db, "PRAGMA journal_mode = WAL", where);
      exec(impl->db, "PRAGMA application_id = " + std::to_string(kApplicationId), where);
      fs::create_directories(root / kMeshDir, ec);
      if (ec) throw IOError("cannot create '" + (root / kMeshDir).string() + "': " + ec.message());
    }
    if (impl->writable && !fresh) {
      // Writing into a damaged file would bury the damage under new rows (and SQLite reads
      // around a bad page without complaint): check the b-trees first (PRAGMA quick_check, about
      // 40 ms on the 41 MB default repository) and refuse, before anything is written.
      std::string problems;
      try {
        Stmt check(impl->db, "PRAGMA quick_check(5)", where);
        while (check.step()) {
          std::string line = check.text(0);
          std::replace(line.begin(), line.end(), '\n', ' ');
          if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
        }
      } catch (const Error&) {  // the check itself could not read the file
        problems = sqlite3_errmsg(impl->db);
      }
      if (!problems.empty())
        throw ConsistencyError(where + " is damaged (SQLite's quick_check: " + problems +
                               "); nothing was written. Restore it from a copy, or read what is left with "
                               "`sqlite3 " + db_path.string() + " .recover`");
    }
    if (impl->writable) {
      exec(impl->db, "PRAGMA synchronous = NORMAL", where);
      impl->migrate(fresh, migrations);
      fs::create_directories(root / kMeshDir, ec);
    }
    impl->load_extensions();
  } catch (...) {
    cleanup_fresh();
    throw;
  }
  return Repository(std::move(impl));
}

const std::string& Repository::root() const { return impl_->root; }
void Repository::set_busy_timeout_ms(int ms) { sqlite3_busy_timeout(impl_->db, std::max(0, ms)); }
int Repository::schema_version() const { return impl_->version; }
bool Repository::writable() const { return impl_->writable; }
const oak::Taxonomy& Repository::taxonomy() const { return impl_->taxonomy; }
const oak::Vocabulary& Repository::vocabulary() const { return impl_->vocabulary; }

std::size_t Repository::count_objects() const {
  Stmt s(impl_->db, "SELECT COUNT(*) FROM objects", impl_->where);
  return s.step() ? std::size_t(s.int64(0)) : 0;
}

bool Repository::contains(const std::string& id) const {
  Stmt s(impl_->db, "SELECT 1 FROM objects WHERE id = ?", impl_->where);
  s.bind(1, id);
  return s.step();
}

std::string Repository::mesh_path(const std::string& id) const {
  return (fs::path(impl_->root) / kMeshDir / (id + ".ply")).string();
}

namespace {

constexpr const char* kObjectColumns =
    "o.id, o.name, o.category, o.source, o.scale, o.num_vertices, o.num_faces, o.generator, o.seed, o.params, "
    "o.imported_from, o.user, o.created_at";

oak::Object read_record(const Stmt& s) {
  oak::Object o;
  o.id = s.text(0);
  o.name = s.text(1);
  o.category = s.text(2);
  o.source = oak::parse_source(s.text(3));
  o.scale = s.real(4);
  o.num_vertices = int(s.int64(5));
  o.num_faces = int(s.int64(6));
  o.provenance.generator = s.text(7);
  o.provenance.seed = s.is_null(8) ? 0 : std::uint64_t(s.int64(8));
  auto params = nlohmann::json::parse(s.text(9), nullptr, false);
  if (params.is_object())
    for (auto it = params.begin(); it != params.end(); ++it)
      if (it->is_number()) o.provenance.params[it.key()] = it->get<double>();
  o.provenance.imported_from = s.text(10);
  o.provenance.user = s.text(11);
  o.provenance.created_at = s.text(12);
  return o;
}

}  // namespace

std::vector<oak::Object> Repository::find_objects(const ObjectQuery& q) const {
  std::string sql = " FROM objects o WHERE 1";  // the filters, shared by the queries below
  std::vector<std::string> args;
  if (!q.category.empty()) {
    sql += " AND o.category = ?";
    args.push_back(impl_->taxonomy.at(q.category).name);
  }
  if (!q.top_class.empty()) {
    oak::TopClass tc = oak::parse_top_class(q.top_class);
    std::string in;
    for (const auto& c : impl_->taxonomy.categories())
      if (c.top_class == tc) {
        in += in.empty() ? "?" : ", ?";
        args.push_back(c.name);
      }
    sql += " AND o.category IN (" + (in.empty() ? std::string("NULL") : in) + ")";
  }
  if (!q.phrase.empty()) {
    std::string in;
    for (const oak::Phrase* p : impl_->vocabulary.resolve(q.phrase)) {
      in += in.empty() ? "?" : ", ?";
      args.push_back(p->name);
    }
    sql += " AND o.id IN (SELECT pp.object_id FROM part_phrases pp WHERE pp.phrase IN (" + in + "))";
  }
  if (!q.source.empty()) {
    sql += " AND o.source = ?";
    args.push_back(oak::to_string(oak::parse_source(q.source)));
  }
  const bool filtered = !args.empty() || q.limit > 0;
  sql += " ORDER BY o.rowid";
  if (q.limit > 0) sql += " LIMIT " + std::to_string(q.limit);
  std::vector<oak::Object> out;
  std::map<std::string, std::size_t> index;
  {
    Stmt s(impl_->db, std::string("SELECT ") + kObjectColumns + sql, impl_->where);
    for (std::size_t i = 0; i < args.size(); ++i) s.bind(int(i + 1), args[i]);
    while (s.step()) {
      index[s.text(0)] = out.size();
      out.push_back(read_record(s));
    }
  }
  if (out.empty()) return out;
  // Parts and phrases of the selected objects: the same filters as a subquery, answered from
  // the (object_id, part_index) keys; a plain scan when every object is selected.
  const std::string filter = filtered ? " WHERE object_id IN (SELECT o.id" + sql + ")" : "";
  auto bind_filter = [&](Stmt& st) {
    if (filtered)
      for (std::size_t i = 0; i < args.size(); ++i) st.bind(int(i + 1), args[i]);
  };
  {
    Stmt s(impl_->db, "SELECT object_id, part_index, name, num_vertices FROM parts" + filter + " ORDER BY object_id, part_index",
           impl_->where);
    bind_filter(s);
    while (s.step()) {
      auto it = index.find(s.text(0));
      if (it == index.end()) continue;
      auto& parts = out[it->second].parts;
      std::size_t k = std::size_t(s.int64(1));
      if (parts.size() <= k) parts.resize(k + 1);
      parts[k].name = s.text(2);
      parts[k].vertex_count = int(s.int64(3));
    }
  }
  {
    Stmt s(impl_->db, "SELECT object_id, part_index, phrase FROM part_phrases" + filter + " ORDER BY object_id, part_index, position",
           impl_->where);
    bind_filter(s);
    while (s.step()) {
      auto it = index.find(s.text(0));
      if (it == index.end()) continue;
      auto& parts = out[it->second].parts;
      std::size_t k = std::size_t(s.int64(1));
      if (k < parts.size()) parts[k].phrases.push_back(s.text(2));
    }
  }
  return out;
}

std::optional<oak::Object> Repository::find_object(const std::string& id) const {
  std::string sql = std::string("SELECT ") + kObjectColumns + " FROM objects o WHERE o.id = ?";
  oak::Object o;
  {
    Stmt s(impl_->db, sql, impl_->where);
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    o = read_record(s);
  }
  Stmt p(impl_->db, "SELECT part_index, name, num_vertices FROM parts WHERE object_id = ? ORDER BY part_index", impl_->where);
  p.bind(1, id);
  while (p.step()) o.parts.push_back({p.text(1), {}, {}, int(p.int64(2))});
  Stmt ph(impl_->db, "SELECT part_index, phrase FROM part_phrases WHERE object_id = ? ORDER BY part_index, position",
          impl_->where);
  ph.bind(1, id);
  while (ph.step()) {
    std::size_t k = std::size_t(ph.int64(0));
    if (k < o.parts.size()) o.parts[k].phrases.push_back(ph.text(1));
  }
  return o;
}

oak::Object Repository::load_object(const std::string& id) const {
  auto rec = find_object(id);
  if (!rec) throw ConsistencyError("unknown object id '" + id + "' in " + impl_->where);
  oak::Object o = std::move(*rec);
  std::string path = mesh_path(id);
  if (!fs::exists(path)) throw IOError("mesh file '" + path + "' of object '" + id + "' is missing");
  o.mesh = geom::read_ply(path);
  if (o.mesh.num_vertices() != o.num_vertices)
    throw IOError("mesh file '" + path + "' has " + std::to_string(o.mesh.num_vertices()) + " vertices but the database says " +
                  std::to_string(o.num_vertices));
  if (o.mesh.labels.empty()) o.mesh.labels.assign(std::size_t(o.num_vertices), o.parts.size() == 1 ? 0 : -1);
  oak::parts_from_labels(o.parts, o.mesh.labels);
  return o;
}

oak::KnowledgeBase Repository::knowledge() const {
  oak::KnowledgeBase kb(impl_->taxonomy, impl_->vocabulary);
  for (auto& o : find_objects()) kb.add_object(std::move(o));
  return kb;
}

std::vector<oak::SimilarObject> Repository::similar(const std::string& id, std::size_t k) const {
  auto self = find_object(id);
  if (!self) throw ConsistencyError("unknown object id '" + id + "' in " + impl_->where);
  auto mine = oak::attribute_set(*self);
  std::vector<oak::SimilarObject> all;
  Stmt s(impl_->db,
         "SELECT o.id, o.category, pp.phrase FROM objects o LEFT JOIN part_phrases pp ON pp.object_id = o.id "
         "ORDER BY o.rowid",
         impl_->where);
  std::string current;
  std::string category;
  std::vector<std::string> set;
  auto flush = [&] {
    if (current.empty() || current == id) return;
    std::sort(set.begin(), set.end());
    set.erase(std::unique(set.begin(), set.end()), set.end());
    all.push_back({current, category, oak::jaccard(mine, set)});
  };
  while (s.step()) {
    std::string oid = s.text(0);
    if (oid != current) {
      flush();
      current = oid;
      category = s.text(1);
      set.clear();
    }
    if (!s.is_null(2)) set.push_back(s.text(2));
  }
  flush();
  std::sort(all.begin(), all.end(), [&](const oak::SimilarObject& a, const oak::SimilarObject& b) {
    if (a.similarity != b.similarity) return a.similarity > b.similarity;
    bool sa = a.category == self->category, sb = b.category == self->category;
    if (sa != sb) return sa;
    return a.id < b.id;
  });
  if (all.size() > k) all.resize(k);
  return all;
}

void Repository::add_category(const oak::Category& category, const std::string& user) {
  Transaction t(*this, user);
  t.add_category(category);
  t.commit();
}

void Repository::add_phrase(const oak::Phrase& phrase, const std::string& user) {
  Transaction t(*this, user);
  t.add_phrase(phrase);
  t.commit();
}

std::string Repository::add_object(const oak::Object& object) {
  Transaction t(*this);
  std::string id = t.add_object(object);
  t.commit();
  return id;
}

// ---------------------------------------------------------------- transaction

namespace {

fs::path incoming_root(const std::string& root) { return fs::path(root) / kMeshDir / ".incoming"; }

}  // namespace

Transaction::Transaction(Repository& repo, std::string user) : repo_(repo), user_(std::move(user)) {
  auto& impl = *repo_.impl_;
  if (!impl.writable) throw InvalidInputError(impl.where + " was opened read-only; open it for writing to add to it");
  if (impl.in_transaction) throw InvalidInputError(impl.where + " already has an open transaction");
  if (user_.empty()) user_ = default_user();
  exec(impl.db, "BEGIN IMMEDIATE", impl.where);
  active_ = true;
  impl.in_transaction = true;
  // We hold the write lock: any incoming folder left behind was a killed writer's.
  std::error_code ec;
  fs::remove_all(incoming_root(impl.root), ec);
  kb_ = std::make_unique<oak::KnowledgeBase>(impl.taxonomy, impl.vocabulary);
}

Transaction::~Transaction() {
  if (active_ && !committed_) {
    try {
      rollback();
    } catch (...) {
    }
  }
}

void Transaction::rollback() {
  if (!active_) return;
  auto& impl = *repo_.impl_;
  active_ = false;
  impl.in_transaction = false;
  sqlite3_exec(impl.db, "ROLLBACK", nullptr, nullptr, nullptr);
  std::error_code ec;
  fs::remove_all(incoming_root(impl.root), ec);
  written_.clear();
}

void Transaction::add_category(oak::Category category) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  category.origin = oak::Origin::User;
  kb_->add_category(category);  // validates; throws before any write
  const oak::Category& c = kb_->taxonomy().at(category.name);
  Stmt s(impl.db, "INSERT INTO categories (name, top_class, synset, definition, aliases, user, created_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, c.name).bind(2, oak::to_string(c.top_class)).bind(3, c.synset).bind(4, c.definition).bind(5, json_list(c.aliases));
  s.bind(6, user_).bind(7, utc_now()).run();
}

void Transaction::add_phrase(oak::Phrase phrase) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  phrase.origin = oak::Origin::User;
  kb_->add_phrase(phrase);
  const oak::Phrase* p = kb_->vocabulary().find(phrase.name);
  Stmt s(impl.db, "INSERT INTO phrases (name, kind, toolkit, aliases, user, created_at) VALUES (?, ?, ?, ?, ?, ?)", impl.where);
  s.bind(1, p->name).bind(2, oak::to_string(p->kind)).bind(3, p->toolkit).bind(4, json_list(p->aliases));
  s.bind(5, user_).bind(6, utc_now()).run();
}

std::string Transaction::add_object(const oak::Object& object) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  if (object.mesh.num_vertices() == 0)
    throw InvalidInputError("object '" + object.id + "' has no mesh; the repository stores every object's mesh");
  oak::Object o = kb_->check_object(object);
  {
    Stmt s(impl.db, "SELECT 1 FROM objects WHERE id = ?", impl.where);
    s.bind(1, o.id);
    if (s.step()) throw ConsistencyError("object id '" + o.id + "' already exists in " + impl.where);
  }
  // The mesh goes to the incoming folder first; commit() moves it into place.
  std::error_code ec;
  fs::path dir = incoming_root(impl.root);
  fs::create_directories(dir, ec);
  if (ec) throw IOError("cannot create '" + dir.string() + "': " + ec.message());
  fs::path file = dir / (o.id + ".ply");
  geom::write_ply(file.string(), o.mesh);
  written_.push_back(o.id);
  if (after_mesh_written) after_mesh_written(written_.size() - 1);

  geom::Vec3 ext = o.mesh.V.colwise().maxCoeff() - o.mesh.V.colwise().minCoeff();
  nlohmann::json params = nlohmann::json::object();
  for (const auto& [k, v] : o.provenance.params) params[k] = v;
  Stmt s(impl.db,
         "INSERT INTO objects (id, name, category, source, scale, num_vertices, num_faces, extent_x, extent_y, extent_z, "
         "mesh_file, generator, seed, params, imported_from, user, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, o.id).bind(2, o.name).bind(3, o.category).bind(4, oak::to_string(o.source)).bind(5, o.scale);
  s.bind(6, o.num_vertices).bind(7, o.num_faces).bind(8, ext.x()).bind(9, ext.y()).bind(10, ext.z());
  s.bind(11, std::string(kMeshDir) + "/" + o.id + ".ply").bind(12, o.provenance.generator);
  if (o.provenance.generator.empty())
    s.bind_null(13);
  else
    s.bind(13, std::int64_t(o.provenance.seed));  // bit pattern of the unsigned seed
  s.bind(14, params.dump()).bind(15, o.provenance.imported_from);
  s.bind(16, o.provenance.user.empty() ? user_ : o.provenance.user);
  s.bind(17, o.provenance.created_at.empty() ? utc_now() : o.provenance.created_at);
  s.run();
  Stmt p(impl.db, "INSERT INTO parts (object_id, part_index, name, num_vertices) VALUES (?, ?, ?, ?)", impl.where);
  Stmt ph(impl.db, "INSERT INTO part_phrases (object_id, part_index, position, phrase) VALUES (?, ?, ?, ?)", impl.where);
  for (std::size_t i = 0; i < o.parts.size(); ++i) {
    p.bind(1, o.id).bind(2, int(i)).bind(3, o.parts[i].name).bind(4, o.parts[i].vertex_count).run();
    p.reset();
    for (std::size_t k = 0; k < o.parts[i].phrases.size(); ++k) {
      ph.bind(1, o.id).bind(2, int(i)).bind(3, int(k)).bind(4, o.parts[i].phrases[k]).run();
      ph.reset();
    }
  }
  return o.id;
}

void Transaction::commit() {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  // Meshes into place first (their ids are not in the committed database, so any file already
  // there is an orphan of a killed writer), then the rows: a committed row always has its mesh.
  std::error_code ec;
  fs::path in = incoming_root(impl.root);
  std::vector<fs::path> placed;
  try {
    for (const auto& id : written_) {
      fs::path to = fs::path(impl.root) / kMeshDir / (id + ".ply");
      fs::rename(in / (id + ".ply"), to, ec);
      if (ec) throw IOError("cannot move the mesh of '" + id + "' into '" + to.string() + "': " + ec.message());
      placed.push_back(to);
    }
    exec(impl.db, "COMMIT", impl.where);
  } catch (...) {
    for (const auto& p : placed) fs::remove(p, ec);
    rollback();
    throw;
  }
  committed_ = true;
  active_ = false;
  impl.in_transaction = false;
  fs::remove_all(in, ec);
  impl.taxonomy = kb_->taxonomy();
  impl.vocabulary = kb_->vocabulary();
}

// ---------------------------------------------------------------- interactions

namespace {

static_assert(std::endian::native == std::endian::little, "the stored blobs are little-endian");

constexpr std::size_t kHandParamCount = 48 + 10 + 3;

std::string doubles_blob(const double* v, std::size_t n) {
  std::string b(n * sizeof(double), '\0');
  std::memcpy(b.data(), v, b.size());
  return b;
}

std::string hand_blob(const ink::HandParams& h) {
  double v[kHandParamCount];
  for (int i = 0; i < 48; ++i) v[i] = h.pose[i];
  for (int i = 0; i < 10; ++i) v[48 + i] = h.shape[i];
  for (int i = 0; i < 3; ++i) v[58 + i] = h.tsl[i];
  return doubles_blob(v, kHandParamCount);
}

std::string pose_blob(const Eigen::Matrix4d& m) {
  double v[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[4 * r + c] = m(r, c);
  return doubles_blob(v, 16);
}

std::vector<double> blob_doubles(const std::string& b, std::size_t expected, const std::string& what) {
  if (b.size() != expected * sizeof(double))
    throw ConsistencyError(what + " holds " + std::to_string(b.size()) + " bytes, expected " +
                           std::to_string(expected * sizeof(double)));
  std::vector<double> v(expected);
  std::memcpy(v.data(), b.data(), b.size());
  return v;
}

constexpr const char* kInteractionColumns =
    "i.id, i.object_id, o.category, i.hand_side, i.hand_params, i.object_pose, i.intent, i.subject_id, i.grasp_id, "
    "i.provenance, i.source_interaction, i.provenance_path, i.source_sequence, i.settings, i.metrics, "
    "i.review_status, i.reviewer, i.reviewed_at, i.review_comment";

ink::Interaction read_interaction(const Stmt& s) {
  ink::Interaction x;
  x.id = s.text(0);
  x.object_id = s.text(1);
  x.category = s.text(2);
  const std::string where = "interaction '" + x.id + "'";
  x.hand.side = s.text(3) == "left" ? ink::Side::Left : ink::Side::Right;
  const auto h = blob_doubles(s.blob(4), kHandParamCount, where + " hand_params");
  for (int i = 0; i < 48; ++i) x.hand.pose[i] = h[std::size_t(i)];
  for (int i = 0; i < 10; ++i) x.hand.shape[i] = h[std::size_t(48 + i)];
  for (int i = 0; i < 3; ++i) x.hand.tsl[i] = h[std::size_t(58 + i)];
  const auto p = blob_doubles(s.blob(5), 16, where + " object_pose");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) x.object_pose(r, c) = p[std::size_t(4 * r + c)];
  x.intent = ink::parse_intent(s.text(6));
  x.subject_id = s.text(7);
  x.grasp_id = s.text(8);
  x.provenance.kind = ink::parse_provenance(s.text(9));
  x.provenance.source_interaction = s.text(10);
  x.provenance.path = s.text(11);
  x.provenance.source_sequence = s.text(12);
  x.provenance.settings = nlohmann::json::parse(s.text(13));
  if (!s.is_null(14)) x.quality = nlohmann::json::parse(s.text(14)).get<ink::QualityMetrics>();
  x.review.status = ink::parse_review_status(s.text(15));
  x.review.reviewer = s.text(16);
  x.review.time = s.text(17);
  x.review.comment = s.text(18);
  return x;
}

std::string side_name(ink::Side side) { return side == ink::Side::Left ? "left" : "right"; }

}  // namespace

std::size_t Repository::count_interactions() const {
  Stmt s(impl_->db, "SELECT COUNT(*) FROM interactions", impl_->where);
  return s.step() ? std::size_t(s.int64(0)) : 0;
}

bool Repository::contains_interaction(const std::string& id) const {
  Stmt s(impl_->db, "SELECT 1 FROM interactions WHERE id = ?", impl_->where);
  s.bind(1, id);
  return s.step();
}

std::vector<ink::Interaction> Repository::find_interactions(const InteractionQuery& q) const {
  std::string sql = std::string("SELECT ") + kInteractionColumns + " FROM interactions i JOIN objects o ON o.id = i.object_id WHERE 1";
  std::vector<std::string> args;
  if (!q.object_id.empty()) {
    sql += " AND i.object_id = ?";
    args.push_back(q.object_id);
  }
  if (!q.category.empty()) {
    sql += " AND o.category = ?";
    args.push_back(impl_->taxonomy.at(q.category).name);
  }
  if (!q.intent.empty()) {
    sql += " AND i.intent = ?";
    args.push_back(ink::intent_name(ink::parse_intent(q.intent)));
  }
  if (!q.provenance.empty()) {
    sql += " AND i.provenance = ?";
    args.push_back(ink::provenance_name(ink::parse_provenance(q.provenance)));
  }
  sql += " ORDER BY i.rowid";
  if (q.limit > 0) sql += " LIMIT " + std::to_string(q.limit);
  Stmt s(impl_->db, sql, impl_->where);
  for (std::size_t i = 0; i < args.size(); ++i) s.bind(int(i + 1), args[i]);
  std::vector<ink::Interaction> out;
  while (s.step()) out.push_back(read_interaction(s));
  return out;
}

std::optional<ink::Interaction> Repository::find_interaction(const std::string& id) const {
  Stmt s(impl_->db,
         std::string("SELECT ") + kInteractionColumns + " FROM interactions i JOIN objects o ON o.id = i.object_id WHERE i.id = ?",
         impl_->where);
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_interaction(s);
}

ink::Interaction Repository::load_interaction(const std::string& id) const {
  auto x = find_interaction(id);
  if (!x) throw ConsistencyError("unknown interaction id '" + id + "' in " + impl_->where);
  return std::move(*x);
}

std::optional<StoredContact> Repository::find_contact(const std::string& interaction_id) const {
  Stmt s(impl_->db, "SELECT method, num_points, region, contactness, computed_at FROM contacts WHERE interaction_id = ?",
         impl_->where);
  s.bind(1, interaction_id);
  if (!s.step()) return std::nullopt;
  StoredContact c;
  c.interaction_id = interaction_id;
  c.method = s.text(0);
  c.computed_at = s.text(4);
  const std::size_t n = std::size_t(s.int64(1));
  const std::string region = s.blob(2);
  if (region.size() != n)
    throw ConsistencyError("contact of '" + interaction_id + "' has " + std::to_string(region.size()) + " regions for " +
                           std::to_string(n) + " points");
  c.map.region.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.map.region[i] = int(static_cast<signed char>(region[i]));
  c.map.contactness = blob_doubles(s.blob(3), n, "contact of '" + interaction_id + "' contactness");
  return c;
}

std::vector<ink::HandoverPair> Repository::handover_pairs(const std::string& object_id) const {
  std::string sql = "SELECT give_id, receive_id FROM handover_pairs";
  if (!object_id.empty()) sql += " WHERE object_id = ?";
  sql += " ORDER BY rowid";
  Stmt s(impl_->db, sql, impl_->where);
  if (!object_id.empty()) s.bind(1, object_id);
  std::vector<ink::HandoverPair> out;
  while (s.step()) out.push_back({s.text(0), s.text(1)});
  return out;
}

std::string Repository::add_interaction(const ink::Interaction& interaction) {
  Transaction t(*this);
  std::string id = t.add_interaction(interaction);
  t.commit();
  return id;
}

void Repository::store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method) {
  Transaction t(*this);
  t.store_contact(interaction_id, map, method);
  t.commit();
}

void Repository::add_handover_pair(const ink::HandoverPair& pair) {
  Transaction t(*this);
  t.add_handover_pair(pair);
  t.commit();
}

void Repository::set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality) {
  Transaction t(*this);
  t.set_quality(interaction_id, quality);
  t.commit();
}

void Repository::set_review(const std::string& interaction_id, const ink::Review& review) {
  Transaction t(*this);
  t.set_review(interaction_id, review);
  t.commit();
}

void Repository::store_mapped_contact(const std::string& interaction_id, const MappedContact& contact) {
  Transaction t(*this);
  t.store_mapped_contact(interaction_id, contact);
  t.commit();
}

void Repository::add_review_vote(const ReviewVote& vote) {
  Transaction t(*this);
  t.add_review_vote(vote);
  t.commit();
}

void Repository::set_info(const std::string& key, const std::string& value) {
  Transaction t(*this);
  t.set_info(key, value);
  t.commit();
}

std::optional<MappedContact> Repository::find_mapped_contact(const std::string& interaction_id) const {
  Stmt s(impl_->db, "SELECT method, num_points, points, region, contactness FROM mapped_contacts WHERE interaction_id = ?",
         impl_->where);
  s.bind(1, interaction_id);
  if (!s.step()) return std::nullopt;
  MappedContact c;
  c.interaction_id = interaction_id;
  c.method = s.text(0);
  const std::size_t n = std::size_t(s.int64(1));
  const std::string what = "mapped contact of '" + interaction_id + "'";
  const auto pts = blob_doubles(s.blob(2), 3 * n, what + " points");
  c.points.resize(Eigen::Index(n), 3);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c.points(Eigen::Index(i), k) = pts[3 * i + std::size_t(k)];
  const std::string region = s.blob(3);
  if (region.size() != n) throw ConsistencyError(what + " has " + std::to_string(region.size()) + " regions for " +
                                                 std::to_string(n) + " points");
  c.region.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.region[i] = int(static_cast<signed char>(region[i]));
  c.contactness = blob_doubles(s.blob(4), n, what + " contactness");
  return c;
}

std::vector<ReviewVote> Repository::review_votes(const std::string& interaction_id) const {
  Stmt s(impl_->db,
         "SELECT reviewer, accept, comment, voted_at FROM review_votes WHERE interaction_id = ? ORDER BY voted_at, rowid",
         impl_->where);
  s.bind(1, interaction_id);
  std::vector<ReviewVote> out;
  while (s.step()) out.push_back({interaction_id, s.text(0), s.int64(1) != 0, s.text(2), s.text(3)});
  return out;
}

std::optional<std::string> Repository::info(const std::string& key) const {
  Stmt s(impl_->db, "SELECT value FROM repository_info WHERE key = ?", impl_->where);
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

std::vector<std::pair<std::string, std::string>> Repository::info_with_prefix(const std::string& prefix) const {
  Stmt s(impl_->db, "SELECT key, value FROM repository_info WHERE substr(key, 1, ?) = ? ORDER BY key", impl_->where);
  s.bind(1, std::int64_t(prefix.size())).bind(2, prefix);
  std::vector<std::pair<std::string, std::string>> out;
  while (s.step()) out.emplace_back(s.text(0), s.text(1));
  return out;
}

std::string Transaction::add_interaction(const ink::Interaction& x) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  ink::validate(x);
  const std::string what = "interaction '" + x.id + "'";
  {
    const int k = int(x.intent);
    if (k < int(ink::Intent::Use) || k > int(ink::Intent::Receive))
      throw InvalidInputError(what + " has an invalid intent (" + std::to_string(k) + ")");
  }
  if (x.hand.side != ink::Side::Left && x.hand.side != ink::Side::Right)
    throw InvalidInputError(what + " has an invalid hand side");
  std::string category;
  {
    Stmt s(impl.db, "SELECT category FROM objects WHERE id = ?", impl.where);
    s.bind(1, x.object_id);
    if (!s.step())
      throw ConsistencyError(what + " is on object '" + x.object_id + "', which is not in " + impl.where +
                             "; add the object first");
    category = s.text(0);
  }
  if (!x.category.empty()) {
    const oak::Category* c = kb_->taxonomy().find(x.category);
    if (!c || c->name != category)
      throw ConsistencyError(what + " names category '" + x.category + "' but object '" + x.object_id + "' is a '" +
                             category + "'");
  }
  {
    Stmt s(impl.db, "SELECT 1 FROM interactions WHERE id = ?", impl.where);
    s.bind(1, x.id);
    if (s.step()) throw ConsistencyError(what + " already exists in " + impl.where);
  }
  if (x.provenance.kind == ink::ProvenanceKind::Transferred && x.provenance.source_interaction == x.id)
    throw InvalidInputError(what + " names itself as its transfer source");
  Stmt s(impl.db,
         "INSERT INTO interactions (id, object_id, hand_side, hand_params, object_pose, intent, subject_id, grasp_id, "
         "provenance, source_interaction, provenance_path, source_sequence, settings, metrics, review_status, reviewer, "
         "reviewed_at, review_comment, user, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  const std::string hb = hand_blob(x.hand), pb = pose_blob(x.object_pose);
  s.bind(1, x.id).bind(2, x.object_id).bind(3, side_name(x.hand.side)).bind_blob(4, hb.data(), hb.size());
  s.bind_blob(5, pb.data(), pb.size()).bind(6, ink::intent_name(x.intent)).bind(7, x.subject_id).bind(8, x.grasp_id);
  s.bind(9, ink::provenance_name(x.provenance.kind)).bind(10, x.provenance.source_interaction).bind(11, x.provenance.path);
  s.bind(12, x.provenance.source_sequence);
  s.bind(13, (x.provenance.settings.is_null() ? nlohmann::json::object() : x.provenance.settings).dump());
  if (x.quality)
    s.bind(14, nlohmann::json(*x.quality).dump());
  else
    s.bind_null(14);
  s.bind(15, ink::review_status_name(x.review.status)).bind(16, x.review.reviewer).bind(17, x.review.time);
  s.bind(18, x.review.comment).bind(19, user_).bind(20, utc_now());
  s.run();
  ++interactions_added_;
  return x.id;
}

void Transaction::store_contact(const std::string& interaction_id, const ink::ContactMap& map, const std::string& method) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "contact of interaction '" + interaction_id + "'";
  if (method != "paper" && method != "tink")
    throw InvalidInputError(what + ": unknown method '" + method + "' (paper or tink)");
  std::int64_t num_vertices = 0;
  {
    Stmt s(impl.db, "SELECT o.num_vertices FROM interactions i JOIN objects o ON o.id = i.object_id WHERE i.id = ?", impl.where);
    s.bind(1, interaction_id);
    if (!s.step()) throw ConsistencyError(what + ": no such interaction in " + impl.where);
    num_vertices = s.int64(0);
  }
  const std::size_t n = map.region.size();
  if (map.contactness.size() != n)
    throw InvalidInputError(what + ": " + std::to_string(n) + " regions but " + std::to_string(map.contactness.size()) +
                            " contactness values");
  if (std::int64_t(n) != num_vertices)
    throw InvalidInputError(what + ": " + std::to_string(n) + " points, but the object has " + std::to_string(num_vertices) +
                            " vertices");
  std::string region(n, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    const int r = map.region[i];
    const double c = map.contactness[i];
    if (r < -1 || r >= hand::kNumRegions)
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has region " + std::to_string(r) + " (valid: -1..16)");
    if (!(c >= 0 && c <= 1) || (r == -1 && c != 0))
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has contactness " + std::to_string(c) +
                              " (valid: [0, 1], 0 where no region)");
    region[i] = char(static_cast<signed char>(r));
  }
  const std::string cb = doubles_blob(map.contactness.data(), n);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO contacts (interaction_id, method, num_points, region, contactness, computed_at) "
         "VALUES (?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, interaction_id).bind(2, method).bind(3, std::int64_t(n)).bind_blob(4, region.data(), region.size());
  s.bind_blob(5, cb.data(), cb.size()).bind(6, utc_now()).run();
}

namespace {

// Throws ConsistencyError unless the interaction is stored.
void require_interaction(Repository::Impl& impl, const std::string& id, const std::string& what);

}  // namespace

void Transaction::set_quality(const std::string& interaction_id, const ink::QualityMetrics& quality) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "metrics of interaction '" + interaction_id + "'";
  for (const ink::Metric& m : quality.values) {
    if (m.name.empty()) throw InvalidInputError(what + ": a metric without a name");
    if (!std::isfinite(m.value))
      throw InvalidInputError(what + ": '" + m.name + "' is not a finite number (leave it out instead)");
  }
  require_interaction(impl, interaction_id, what);
  Stmt s(impl.db, "UPDATE interactions SET metrics = ? WHERE id = ?", impl.where);
  s.bind(1, nlohmann::json(quality).dump()).bind(2, interaction_id).run();
}

void Transaction::set_review(const std::string& interaction_id, const ink::Review& review) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "review of interaction '" + interaction_id + "'";
  require_interaction(impl, interaction_id, what);
  Stmt s(impl.db,
         "UPDATE interactions SET review_status = ?, reviewer = ?, reviewed_at = ?, review_comment = ? WHERE id = ?",
         impl.where);
  const std::string time = review.time.empty() && review.status != ink::ReviewStatus::Pending ? utc_now() : review.time;
  s.bind(1, ink::review_status_name(review.status)).bind(2, review.reviewer).bind(3, time).bind(4, review.comment);
  s.bind(5, interaction_id).run();
}

void Transaction::store_mapped_contact(const std::string& interaction_id, const MappedContact& contact) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "mapped contact of interaction '" + interaction_id + "'";
  const std::size_t n = contact.region.size();
  if (contact.contactness.size() != n || std::size_t(contact.points.rows()) != n)
    throw InvalidInputError(what + ": " + std::to_string(contact.points.rows()) + " points, " + std::to_string(n) +
                            " regions and " + std::to_string(contact.contactness.size()) + " contactness values");
  if (contact.method.empty()) throw InvalidInputError(what + ": no mapping method named");
  std::string region(n, '\0');
  std::vector<double> pts(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const int r = contact.region[i];
    const double c = contact.contactness[i];
    if (r < 0 || r >= hand::kNumRegions)
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has region " + std::to_string(r) + " (valid: 0..16)");
    if (!(c >= 0 && c <= 1))
      throw InvalidInputError(what + ": point " + std::to_string(i) + " has contactness " + std::to_string(c) +
                              " (valid: [0, 1])");
    for (int k = 0; k < 3; ++k) {
      pts[3 * i + std::size_t(k)] = contact.points(Eigen::Index(i), k);
      if (!std::isfinite(pts[3 * i + std::size_t(k)]))
        throw InvalidInputError(what + ": point " + std::to_string(i) + " is not finite");
    }
    region[i] = char(static_cast<signed char>(r));
  }
  require_interaction(impl, interaction_id, what);
  const std::string pb = doubles_blob(pts.data(), pts.size());
  const std::string cb = doubles_blob(contact.contactness.data(), n);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO mapped_contacts (interaction_id, method, num_points, points, region, contactness, "
         "computed_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, interaction_id).bind(2, contact.method).bind(3, std::int64_t(n)).bind_blob(4, pb.data(), pb.size());
  s.bind_blob(5, region.data(), region.size()).bind_blob(6, cb.data(), cb.size()).bind(7, utc_now()).run();
}

void Transaction::add_review_vote(const ReviewVote& vote) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "review vote on interaction '" + vote.interaction_id + "'";
  if (vote.reviewer.empty()) throw InvalidInputError(what + ": no reviewer name (--reviewer or $OAKINK_USER)");
  require_interaction(impl, vote.interaction_id, what);
  Stmt s(impl.db,
         "INSERT OR REPLACE INTO review_votes (interaction_id, reviewer, accept, comment, voted_at) VALUES (?, ?, ?, ?, ?)",
         impl.where);
  s.bind(1, vote.interaction_id).bind(2, vote.reviewer).bind(3, vote.accept ? 1 : 0).bind(4, vote.comment);
  s.bind(5, vote.time.empty() ? utc_now() : vote.time).run();
}

void Transaction::set_info(const std::string& key, const std::string& value) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  if (key.empty() || key.rfind("migration.", 0) == 0 || key == "application" || key == "format" ||
      key == "created_at" || key == "created_by")
    throw InvalidInputError("repository info key '" + key + "' is reserved for the store");
  Stmt s(impl.db, "INSERT OR REPLACE INTO repository_info (key, value) VALUES (?, ?)", impl.where);
  s.bind(1, key).bind(2, value).run();
}

namespace {

void require_interaction(Repository::Impl& impl, const std::string& id, const std::string& what) {
  Stmt s(impl.db, "SELECT 1 FROM interactions WHERE id = ?", impl.where);
  s.bind(1, id);
  if (!s.step()) throw ConsistencyError(what + ": no such interaction in " + impl.where);
}

}  // namespace

void Transaction::add_handover_pair(const ink::HandoverPair& pair) {
  require(active_, "the transaction is no longer active");
  auto& impl = *repo_.impl_;
  const std::string what = "handover pair ('" + pair.giver + "', '" + pair.receiver + "')";
  auto lookup = [&](const std::string& id, const char* role) {
    Stmt s(impl.db, "SELECT intent, object_id FROM interactions WHERE id = ?", impl.where);
    s.bind(1, id);
    if (!s.step()) throw ConsistencyError(what + ": the " + role + " '" + id + "' is not in " + impl.where);
    return std::pair<std::string, std::string>(s.text(0), s.text(1));
  };
  const auto [give_intent, give_object] = lookup(pair.giver, "giver");
  const auto [recv_intent, recv_object] = lookup(pair.receiver, "receiver");
  if (give_intent != ink::intent_name(ink::Intent::HandOut))
    throw InvalidInputError(what + ": the giver's intent is '" + give_intent + "', not 'hand-out'");
  if (recv_intent != ink::intent_name(ink::Intent::Receive))
    throw InvalidInputError(what + ": the receiver's intent is '" + recv_intent + "', not 'receive'");
  if (give_object != recv_object)
    throw InvalidInputError(what + ": the giver is on object '" + give_object + "' but the receiver on '" + recv_object + "'");
  {
    Stmt s(impl.db, "SELECT give_id, receive_id FROM handover_pairs WHERE give_id IN (?, ?) OR receive_id IN (?, ?)", impl.where);
    s.bind(1, pair.giver).bind(2, pair.receiver).bind(3, pair.giver).bind(4, pair.receiver);
    if (s.step())
      throw ConsistencyError(what + ": already paired (stored pair '" + s.text(0) + "' -> '" + s.text(1) + "')");
  }
  Stmt s(impl.db, "INSERT INTO handover_pairs (give_id, receive_id, object_id, created_at) VALUES (?, ?, ?, ?)", impl.where);
  s.bind(1, pair.giver).bind(2, pair.receiver).bind(3, give_object).bind(4, utc_now()).run();
}

// ---------------------------------------------------------------- export

std::string export_object(const Repository& repo, const std::string& id, const std::string& out_ply) {
  oak::Object o = repo.load_object(id);
  fs::path out(out_ply);
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  require(ext == ".ply", "export writes a PLY file (with a per-vertex label); '" + out_ply + "' does not end in .ply");
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  geom::write_ply(out.string(), o.mesh);
  nlohmann::json j;
  j["id"] = o.id;
  j["name"] = o.name;
  j["category"] = o.category;
  j["top_class"] = oak::to_string(repo.taxonomy().at(o.category).top_class);
  j["source"] = oak::to_string(o.source);
  j["scale"] = 1.0;  // the exported mesh is in metres
  j["recenter"] = false;
  j["units"] = "m";
  j["parts"] = nlohmann::json::array();
  for (std::size_t i = 0; i < o.parts.size(); ++i)
    j["parts"].push_back({{"name", o.parts[i].name}, {"label", int(i)}, {"phrases", o.parts[i].phrases},
                          {"num_vertices", o.parts[i].vertex_count}});
  nlohmann::json prov;
  prov["generator"] = o.provenance.generator;
  if (!o.provenance.generator.empty()) prov["seed"] = o.provenance.seed;
  prov["params"] = o.provenance.params;
  prov["imported_from"] = o.provenance.imported_from;
  prov["user"] = o.provenance.user;
  prov["created_at"] = o.provenance.created_at;
  j["provenance"] = prov;
  fs::path sidecar = out;
  sidecar.replace_extension(".json");
  std::FILE* f = std::fopen(sidecar.c_str(), "wb");
  if (!f) throw IOError("cannot write '" + sidecar.string() + "'");
  std::string text = j.dump(2) + "\n";
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw IOError("cannot write '" + sidecar.string() + "'");
  return sidecar.string();
}

}  // namespace oakink::repo
