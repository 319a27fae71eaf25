#include "sail/vsl/store.hpp"

#include <sqlite3.h>

#include <filesystem>
#include <utility>

namespace sail::vsl {

namespace {

// One prepared statement; finalized on scope exit so an exception never leaks it.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql, std::string what) : db_(db), what_(std::move(what)) {
    if (sqlite3_prepare_v2(db, sql, -1, &st_, nullptr) != SQLITE_OK) fail();
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, std::int64_t v) {
    if (sqlite3_bind_int64(st_, i, v) != SQLITE_OK) fail();
    return *this;
  }
  Stmt& bind(int i, double v) {
    if (sqlite3_bind_double(st_, i, v) != SQLITE_OK) fail();
    return *this;
  }
  Stmt& bind(int i, const std::string& v) {
    if (sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT) != SQLITE_OK) fail();
    return *this;
  }
  // True while there is a row; false when done.
  bool step() {
    int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail();
  }
  void reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }
  int type(int col) const { return sqlite3_column_type(st_, col); }
  std::int64_t i64(int col) const { return sqlite3_column_int64(st_, col); }
  double dbl(int col) const { return sqlite3_column_double(st_, col); }
  std::string text(int col) const {
    auto p = sqlite3_column_text(st_, col);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, col))) : "";
  }
  [[noreturn]] void fail() const { throw StoreError(what_ + ": " + sqlite3_errmsg(db_)); }

 private:
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
  std::string what_;
};

// Rolls back unless committed, so a throw mid-transaction leaves nothing behind.
class Transaction {
 public:
  Transaction(sqlite3* db, const char* begin) : db_(db) {
    char* err = nullptr;
    if (sqlite3_exec(db_, begin, nullptr, nullptr, &err) != SQLITE_OK) {
      std::string m = err ? err : sqlite3_errmsg(db_);
      sqlite3_free(err);
      throw StoreError(std::string("begin transaction: ") + m);
    }
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    char* err = nullptr;
    if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, &err) != SQLITE_OK) {
      std::string m = err ? err : sqlite3_errmsg(db_);
      sqlite3_free(err);
      throw StoreError("commit: " + m);
    }
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

// Each step takes the schema from version i to i + 1; append, never edit, once released.
const char* const kMigrations[] = {
    // 0 -> 1: the tables.
    "CREATE TABLE gantries ("
    "  id INTEGER PRIMARY KEY,"
    "  direction TEXT NOT NULL CHECK (direction IN ('e', 'w')),"
    "  mile_marker REAL NOT NULL,"
    "  lat REAL NOT NULL,"
    "  lon REAL NOT NULL,"
    "  default_mph INTEGER NOT NULL);"
    "CREATE TABLE postings ("
    "  id INTEGER PRIMARY KEY AUTOINCREMENT,"
    "  gantry INTEGER NOT NULL REFERENCES gantries(id),"
    "  mph INTEGER NOT NULL,"
    "  posted_at INTEGER NOT NULL,"  // ns since the Unix epoch, UTC
    "  source TEXT NOT NULL DEFAULT '',"
    "  operator TEXT NOT NULL DEFAULT '');",
    // 1 -> 2: the snapshot's per-gantry lookup, and the log made append-only in the
    // database itself so no tool can rewrite history.
    "CREATE INDEX postings_by_gantry_time ON postings (gantry, posted_at, id);"
    "CREATE TRIGGER postings_no_update BEFORE UPDATE ON postings"
    "  BEGIN SELECT RAISE(ABORT, 'postings are append-only'); END;"
    "CREATE TRIGGER postings_no_delete BEFORE DELETE ON postings"
    "  BEGIN SELECT RAISE(ABORT, 'postings are append-only'); END;",
};
static_assert(std::size(kMigrations) == Store::kSchemaVersion);

}  // namespace

Store::Store(const std::string& path, StoreOptions options) : path_(path) {
  if (!options.create && !std::filesystem::exists(path))
    throw StoreError("no database at " + path + " (create it with sail-vsl init --db " + path + ")");
  int flags = SQLITE_OPEN_READWRITE | (options.create ? SQLITE_OPEN_CREATE : 0);
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    std::string m = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot open " + path + ": " + m);
  }
  try {
    sqlite3_busy_timeout(db_, options.busy_timeout_ms);
    {
      Stmt wal(db_, "PRAGMA journal_mode = WAL", path + ": journal_mode");
      if (!wal.step() || wal.text(0) != "wal") throw StoreError(path + ": cannot switch to WAL mode (got " + wal.text(0) + ")");
    }
    exec("PRAGMA synchronous = FULL", "synchronous");
    exec("PRAGMA foreign_keys = ON", "foreign_keys");
    migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Store::~Store() { sqlite3_close(db_); }

void Store::exec(const char* sql, const char* what) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw StoreError(path_ + ": " + what + ": " + m);
  }
}

int Store::schema_version() {
  Stmt has(db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'", path_ + ": schema_version");
  has.step();
  if (has.i64(0) == 0) return 0;
  Stmt v(db_, "SELECT version FROM schema_version", path_ + ": schema_version");
  return v.step() ? static_cast<int>(v.i64(0)) : 0;
}

void Store::migrate() {
  // IMMEDIATE: two programs opening a fresh file at once must not both migrate it.
  Transaction tx(db_, "BEGIN IMMEDIATE");
  exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)", "create schema_version");
  int v = schema_version();
  if (v > kSchemaVersion)
    throw StoreError(path_ + ": schema version " + std::to_string(v) + " is newer than this program's (" +
                     std::to_string(kSchemaVersion) + ")");
  if (v == kSchemaVersion) {
    tx.commit();
    return;
  }
  for (int i = v; i < kSchemaVersion; ++i) exec(kMigrations[i], ("migrate to schema version " + std::to_string(i + 1)).c_str());
  exec("DELETE FROM schema_version", "schema_version");
  Stmt set(db_, "INSERT INTO schema_version (version) VALUES (?1)", path_ + ": schema_version");
  set.bind(1, std::int64_t{kSchemaVersion}).step();
  tx.commit();
}

std::size_t Store::upsert_gantries(const std::vector<Gantry>& gantries) {
  Transaction tx(db_, "BEGIN IMMEDIATE");
  Stmt st(db_,
          "INSERT INTO gantries (id, direction, mile_marker, lat, lon, default_mph) VALUES (?1, ?2, ?3, ?4, ?5, ?6) "
          "ON CONFLICT (id) DO UPDATE SET direction = excluded.direction, mile_marker = excluded.mile_marker, "
          "lat = excluded.lat, lon = excluded.lon, default_mph = excluded.default_mph",
          path_ + ": write gantries");
  for (const auto& g : gantries) {
    st.bind(1, std::int64_t{g.id}).bind(2, std::string(1, g.direction)).bind(3, g.mile_marker).bind(4, g.lat).bind(5, g.lon)
        .bind(6, std::int64_t{g.default_mph});
    st.step();
    st.reset();
  }
  tx.commit();
  return gantries.size();
}

namespace {

std::vector<Gantry> read_gantries(sqlite3* db, const std::string& path) {
  Stmt st(db, "SELECT id, direction, mile_marker, lat, lon, default_mph FROM gantries ORDER BY id", path + ": read gantries");
  std::vector<Gantry> out;
  while (st.step()) {
    Gantry g;
    g.id = static_cast<int>(st.i64(0));
    const std::string where = "gantries row " + std::to_string(g.id);
    std::string dir = st.text(1);
    if (dir != "e" && dir != "w") throw StoreError(where + ": direction must be \"e\" or \"w\", got \"" + dir + "\"");
    g.direction = dir[0];
    for (int c : {2, 3, 4})
      if (st.type(c) != SQLITE_FLOAT && st.type(c) != SQLITE_INTEGER)
        throw StoreError(where + ": " + (c == 2 ? "mile_marker" : c == 3 ? "lat" : "lon") + " is not a number");
    if (st.type(5) != SQLITE_INTEGER) throw StoreError(where + ": default_mph is not a whole number");
    g.mile_marker = st.dbl(2);
    g.lat = st.dbl(3);
    g.lon = st.dbl(4);
    g.default_mph = static_cast<int>(st.i64(5));
    out.push_back(g);
  }
  return out;
}

}  // namespace

std::vector<Gantry> Store::gantries() { return read_gantries(db_, path_); }

std::vector<Posting> Store::insert_postings(const std::vector<Posting>& postings) {
  Transaction tx(db_, "BEGIN IMMEDIATE");
  Stmt st(db_, "INSERT INTO postings (gantry, mph, posted_at, source, operator) VALUES (?1, ?2, ?3, ?4, ?5)",
          path_ + ": append postings");
  std::vector<Posting> out;
  out.reserve(postings.size());
  for (const auto& p : postings) {
    st.bind(1, std::int64_t{p.gantry}).bind(2, std::int64_t{p.mph}).bind(3, p.posted_at_ns).bind(4, p.source).bind(5, p.operator_name);
    st.step();
    st.reset();
    Posting q = p;
    q.id = sqlite3_last_insert_rowid(db_);
    out.push_back(std::move(q));
  }
  tx.commit();
  return out;
}

std::vector<Posting> Store::append_postings(const std::vector<PostingRequest>& requests, std::int64_t posted_at_ns,
                                            const PostingRules& rules) {
  GantryTable table(gantries());
  std::vector<Posting> rows;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    std::string err = validate_posting(requests[i], table, rules);
    if (!err.empty()) throw std::invalid_argument("posting " + std::to_string(i + 1) + ": " + err);
    rows.push_back({0, requests[i].gantry, requests[i].mph, posted_at_ns, requests[i].source, requests[i].operator_name});
  }
  return insert_postings(rows);
}

std::size_t Store::import_postings(const std::vector<Posting>& postings, const PostingRules& rules) {
  GantryTable table(gantries());
  for (std::size_t i = 0; i < postings.size(); ++i) {
    const auto& p = postings[i];
    std::string err = validate_posting({p.gantry, p.mph, p.source, p.operator_name}, table, rules);
    if (!err.empty()) throw std::invalid_argument("posting " + std::to_string(i + 1) + ": " + err);
  }
  return insert_postings(postings).size();
}

std::vector<Posting> Store::postings() {
  Stmt st(db_, "SELECT id, gantry, mph, posted_at, source, operator FROM postings ORDER BY id", path_ + ": read postings");
  std::vector<Posting> out;
  while (st.step())
    out.push_back({st.i64(0), static_cast<int>(st.i64(1)), static_cast<int>(st.i64(2)), st.i64(3), st.text(4), st.text(5)});
  return out;
}

std::int64_t Store::posting_count() {
  Stmt st(db_, "SELECT count(*) FROM postings", path_ + ": count postings");
  st.step();
  return st.i64(0);
}

Snapshot Store::snapshot(std::int64_t now_ns, std::int64_t window_ns) {
  // One read transaction: the gantries and the postings come from the same state.
  Transaction tx(db_, "BEGIN");
  std::vector<Gantry> gantries = read_gantries(db_, path_);
  PostingIndex index;
  // Per gantry one index seek for its latest posting in (now - window, now].
  Stmt st(db_,
          "SELECT g.id, p.mph, p.posted_at, p.id FROM gantries g JOIN postings p ON p.id = ("
          "  SELECT q.id FROM postings q WHERE q.gantry = g.id AND q.posted_at > ?1 AND q.posted_at <= ?2"
          "  ORDER BY q.posted_at DESC, q.id DESC LIMIT 1)",
          path_ + ": read latest postings");
  st.bind(1, now_ns - window_ns).bind(2, now_ns);
  while (st.step()) {
    if (st.type(1) != SQLITE_INTEGER)
      throw StoreError("postings row " + std::to_string(st.i64(3)) + ": mph is not a whole number");
    index.add(static_cast<int>(st.i64(0)), static_cast<int>(st.i64(1)), st.i64(2), st.i64(3));
  }
  tx.commit();
  return build_snapshot(gantries, index, now_ns, window_ns);
}

}  // namespace sail::vsl
