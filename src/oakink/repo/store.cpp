#include "oakink/repo/store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/repo/store_impl.hpp"

namespace fs = std::filesystem;

namespace oakink::repo {

using namespace detail;

std::string default_repository_dir() {
  if (const char* env = std::getenv("OAKINK_REPO"); env && *env) return env;
  return "oakink-repo";
}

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
    if (!fresh && fs::exists(db_path, ec) && !fs::is_regular_file(db_path, ec))
      throw ConsistencyError("'" + db_path.string() + "' is " + (fs::is_directory(db_path, ec) ? "a directory" : "not a file") +
                             ", not a repository's database, so '" + dir + "' is not an oakink repository; it was left "
                             "untouched");
    int rc = sqlite3_open_v2(db_path.c_str(), &impl->db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
    if (rc != SQLITE_OK)
      throw IOError("cannot open '" + db_path.string() + "': " + (impl->db ? explain(rc, impl->db) : "out of memory"));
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

std::size_t Repository::count_objects() const { return impl_->count_rows("objects"); }

bool Repository::contains(const std::string& id) const { return impl_->has_row("objects", id); }

std::vector<std::string> Repository::check_integrity(std::size_t max_problems) const {
  std::vector<std::string> out;
  auto note = [&](const std::string& line) {
    if (out.size() < max_problems) out.push_back(line);
  };
  {
    Stmt s(impl_->db, "PRAGMA integrity_check(" + std::to_string(std::max<std::size_t>(1, max_problems)) + ")", impl_->where);
    while (s.step())
      if (s.text(0) != "ok") note("integrity_check: " + s.text(0));
  }
  {
    Stmt s(impl_->db, "PRAGMA foreign_key_check", impl_->where);
    while (s.step())
      note("foreign key: a row of " + s.text(0) + " (rowid " + std::to_string(s.int64(1)) + ") refers to a missing row of " +
           s.text(2));
  }
  std::error_code ec;
  for (const oak::Object& o : find_objects())
    if (!fs::is_regular_file(mesh_path(o.id), ec)) note("object '" + o.id + "' has no mesh file " + mesh_path(o.id));
  return out;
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
  if (impl.has_row("objects", o.id)) throw ConsistencyError("object id '" + o.id + "' already exists in " + impl.where);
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

}  // namespace oakink::repo
