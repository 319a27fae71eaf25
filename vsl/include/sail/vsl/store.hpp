// The VSL feed's store: one SQLite file in WAL mode holding the gantries and the
// append-only posting log (the paper's pipeline stage 1, the database mirror). The
// program creates and migrates the schema itself (table schema_version). Every SQL
// statement uses bound parameters only.
//
// Durability: synchronous=FULL, so a posting whose transaction committed is on disk
// (the WAL fsynced) before append_postings returns; it survives the process being killed
// and a power loss. (NORMAL with WAL would survive SIGKILL but could lose the last
// commits on power loss; one fsync per POST is cheap at traffic-operations rates.)
//
// A Store is one connection: use one per thread (the server has a writer and a reader).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sail/vsl/snapshot.hpp"

struct sqlite3;

namespace sail::vsl {

// Any database failure: the message names the operation and SQLite's reason.
struct StoreError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct StoreOptions {
  bool create = false;         // create the file when missing (init); otherwise it must exist
  int busy_timeout_ms = 5000;  // how long to wait for another connection's lock
};

class Store {
 public:
  static constexpr int kSchemaVersion = 2;

  // Opens (or with options.create, creates) the database and migrates its schema to
  // kSchemaVersion. Throws StoreError: `no database at F (create it with sail-vsl init
  // --db F)`, `F: schema version 9 is newer than this program's (2)`, ...
  explicit Store(const std::string& path, StoreOptions options = {});
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return path_; }
  int schema_version();

  // Inserts the gantries, or updates those whose id exists (so init can be re-run after
  // the corridor table changes). Returns the number written.
  std::size_t upsert_gantries(const std::vector<Gantry>& gantries);
  std::vector<Gantry> gantries();

  // Validates every request against the stored gantries and `rules`, then appends them
  // all in one transaction stamped posted_at_ns (or none: throws std::invalid_argument
  // `posting N: ...` as PostingLog::append). Returns them with their ids; when it returns
  // they are durable.
  std::vector<Posting> append_postings(const std::vector<PostingRequest>& requests, std::int64_t posted_at_ns,
                                       const PostingRules& rules = {});
  // Appends postings with their own times (a CSV import); their ids are ignored (the
  // store assigns new ones). Same validation, all or none (`line N` is not known here:
  // errors say `posting N: `).
  std::size_t import_postings(const std::vector<Posting>& postings, const PostingRules& rules = {});
  std::vector<Posting> postings();  // all, in id order
  std::int64_t posting_count();

  // The snapshot at now_ns from one consistent read: gantries in id order (eastbound
  // 1-33, then westbound 41-74), each with its latest posting in the window. Throws
  // StoreError when the database is locked or a row is corrupt (`gantries row 41:
  // direction must be "e" or "w", got "x"`).
  Snapshot snapshot(std::int64_t now_ns, std::int64_t window_ns = kDefaultWindowNs);

 private:
  void exec(const char* sql, const char* what);
  void migrate();
  std::vector<Posting> insert_postings(const std::vector<Posting>& postings);

  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace sail::vsl
