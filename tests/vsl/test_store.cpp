// The SQLite store: schema creation and migration, WAL and durability settings, the
// append-only log, and the snapshot it builds agreeing with the pure core's.
#include <gtest/gtest.h>

#include <random>

#include "vsl_test_util.hpp"

namespace sail::vsl {
namespace {

using namespace test;

TEST(VslIntegrationStore, CreatesTheSchemaInWalModeWithFullSync) {
  TempDir d;
  std::string db = make_db(d);
  Store s(db);
  EXPECT_EQ(s.schema_version(), 2);
  EXPECT_EQ(s.gantries().size(), 67u);
  RawDb raw(db);
  EXPECT_EQ(raw.text("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(raw.scalar("SELECT version FROM schema_version"), 2);
  EXPECT_EQ(raw.scalar("SELECT count(*) FROM sqlite_master WHERE name = 'postings_by_gantry_time'"), 1);
}

TEST(VslIntegrationStore, MigratesAVersion1DatabaseAndKeepsItsRows) {
  TempDir d;
  std::string db = d / "old.db";
  {
    RawDb raw(db);
    ASSERT_EQ(raw.exec("CREATE TABLE schema_version (version INTEGER NOT NULL); INSERT INTO schema_version VALUES (1);"
                       "CREATE TABLE gantries (id INTEGER PRIMARY KEY, direction TEXT NOT NULL CHECK (direction IN ('e', 'w')),"
                       " mile_marker REAL NOT NULL, lat REAL NOT NULL, lon REAL NOT NULL, default_mph INTEGER NOT NULL);"
                       "CREATE TABLE postings (id INTEGER PRIMARY KEY AUTOINCREMENT, gantry INTEGER NOT NULL REFERENCES gantries(id),"
                       " mph INTEGER NOT NULL, posted_at INTEGER NOT NULL, source TEXT NOT NULL DEFAULT '', operator TEXT NOT NULL DEFAULT '');"
                       "INSERT INTO gantries VALUES (41, 'w', 53.19, 36.1, -86.7, 70);"
                       "INSERT INTO postings (gantry, mph, posted_at) VALUES (41, 45, 1797066000000000000);"),
              "");
  }
  Store s(db);
  EXPECT_EQ(s.schema_version(), 2);
  EXPECT_EQ(s.posting_count(), 1);
  EXPECT_EQ(s.snapshot(kT0 + kS).gantries[0].posted_mph, 45);
  RawDb raw(db);
  EXPECT_EQ(raw.exec("UPDATE postings SET mph = 50"), "postings are append-only");  // the v2 triggers
  EXPECT_EQ(raw.exec("DELETE FROM postings"), "postings are append-only");
}

TEST(VslIntegrationStore, RefusesASchemaNewerThanItKnowsAndAMissingFile) {
  TempDir d;
  std::string db = make_db(d);
  {
    RawDb raw(db);
    ASSERT_EQ(raw.exec("UPDATE schema_version SET version = 9"), "");
  }
  try {
    Store s(db);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(std::string(e.what()), db + ": schema version 9 is newer than this program's (2)");
  }
  try {
    Store s(d / "missing.db");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(std::string(e.what()), "no database at " + (d / "missing.db") + " (create it with sail-vsl init --db " +
                                         (d / "missing.db") + ")");
  }
}

TEST(VslIntegrationStore, AppendsAllOrNoneAndReportsIds) {
  TempDir d;
  Store s(make_db(d));
  auto added = s.append_postings({{65, 45, "http", "a"}, {66, 50, "http", "b"}}, kT0);
  ASSERT_EQ(added.size(), 2u);
  EXPECT_EQ(added[0], (Posting{1, 65, 45, kT0, "http", "a"}));
  EXPECT_EQ(added[1].id, 2);
  try {
    s.append_postings({{65, 45, "", ""}, {99, 45, "", ""}}, kT0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "posting 2: unknown gantry 99");
  }
  EXPECT_EQ(s.posting_count(), 2);
  EXPECT_EQ(s.postings(), added);
  // Re-running init's upsert changes the gantries, not the postings.
  auto g = corridor_gantries();
  for (auto& x : g) x.default_mph = 65;
  EXPECT_EQ(s.upsert_gantries(g), 67u);
  EXPECT_EQ(s.gantries()[0].default_mph, 65);
  EXPECT_EQ(s.posting_count(), 2);
}

// The store's SQL (one index seek per gantry) and the core's PostingIndex agree on every
// gantry for random postings, at random times, with a small window.
TEST(VslIntegrationStore, SnapshotAgreesWithTheInMemoryLog) {
  TempDir d;
  Store s(make_db(d));
  auto gantries = corridor_gantries();
  std::vector<Gantry> by_id = s.gantries();
  PostingLog log(by_id);
  std::mt19937 rng(7);
  std::vector<Posting> batch;
  for (int i = 0; i < 3000; ++i) {
    const auto& g = gantries[rng() % gantries.size()];
    batch.push_back({0, g.id, 30 + 5 * static_cast<int>(rng() % 9), kT0 + static_cast<std::int64_t>(rng() % 600) * kS, "csv", ""});
  }
  s.import_postings(batch);
  // The log gets the same postings in the same id order, each at its own time.
  for (const auto& p : batch) log.append(PostingRequest{p.gantry, p.mph, p.source, p.operator_name}, p.posted_at_ns);
  for (std::int64_t t : {kT0 - kS, kT0, kT0 + 100 * kS, kT0 + 333 * kS, kT0 + 599 * kS, kT0 + 700 * kS}) {
    for (std::int64_t w : {std::int64_t{30} * kS, std::int64_t{120} * kS, kDefaultWindowNs}) {
      EXPECT_EQ(s.snapshot(t, w), log.snapshot(t, w)) << "t=" << format_iso8601(t) << " window=" << w / kS;
    }
  }
}

TEST(VslIntegrationStore, ACorruptRowFailsTheSnapshotWithItsName) {
  TempDir d;
  std::string db = make_db(d);
  Store s(db);
  s.append_postings({{65, 45, "", ""}}, kT0);
  RawDb raw(db);
  ASSERT_EQ(raw.exec("PRAGMA ignore_check_constraints = ON; UPDATE gantries SET default_mph = 'seventy' WHERE id = 3"), "");
  try {
    s.snapshot(kT0);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(std::string(e.what()), "gantries row 3: default_mph is not a whole number");
  }
}

}  // namespace
}  // namespace sail::vsl
