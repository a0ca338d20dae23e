// The PostgreSQL backend: the Store contract suite (store_contract.h) on it, and what is
// PostgreSQL's own (migrations, URLs, values it refuses, several stores on one database).
// Needs the cluster of scripts/with-postgres.sh: CTest runs this binary under it; without
// CALIB_TEST_POSTGRES_URL every test fails saying so.
#include "calib/storage/postgres_store.h"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"
#include "store_contract.h"
#include "support/postgres_test_db.h"
#include "support/postgres_test_fixture.h"

namespace calib::storage {
namespace {

using ::calib::testing::PostgresDatabaseNameFor;
using ::calib::testing::PostgresExec;
using ::calib::testing::PostgresTestDatabase;
using ::testing::HasSubstr;
using ::testing::Not;
using testutil::NewCapture;
using testutil::NewSession;

// The store of the database named after `dir` (one database per test directory).
absl::StatusOr<std::unique_ptr<Store>> OpenForDir(const std::string& dir) {
  ASSIGN_OR_RETURN(const std::string url, PostgresTestDatabase(PostgresDatabaseNameFor(dir)));
  return OpenPostgresStore(url);
}

INSTANTIATE_TEST_SUITE_P(Postgres, StoreContractTest,
                         ::testing::Values(StoreBackend{"postgres", OpenForDir}), StoreBackendName);

// A fresh database of this test and its URL (url_), QueryInt on it.
using PostgresStoreTest = ::calib::testing::PostgresTest;

TEST_F(PostgresStoreTest, FreshDatabaseIsMigratedToLatestOnce) {
  {
    auto store = OpenPostgresStore(url_);
    ASSERT_TRUE(store.ok()) << store.status();
    EXPECT_EQ(*(*store)->SchemaVersion(), kLatestPostgresSchemaVersion);
  }
  auto again = OpenPostgresStore(url_);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM schema_version"), kLatestPostgresSchemaVersion);
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM information_schema.tables WHERE table_name IN "
                     "('robots', 'sessions', 'captures', 'scans', 'jobs', 'results')"),
            6);
}

TEST_F(PostgresStoreTest, StoresOpeningAtOnceMigrateOnce) {
  std::vector<absl::Status> opened(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] { opened[t] = OpenPostgresStore(url_).status(); });
  }
  for (std::thread& th : threads) th.join();
  for (const absl::Status& s : opened) EXPECT_TRUE(s.ok()) << s;
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM schema_version"), kLatestPostgresSchemaVersion);
}

TEST_F(PostgresStoreTest, RefusesANewerSchema) {
  ASSERT_TRUE(OpenPostgresStore(url_).ok());
  ASSERT_TRUE(PostgresExec(url_, "INSERT INTO schema_version VALUES (99, 0)").ok());
  auto newer = OpenPostgresStore(url_);
  EXPECT_EQ(newer.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(newer.status().message(), HasSubstr("schema version 99"));
}

TEST(PostgresStore, BadUrlsGetPreciseErrorsWithoutThePassword) {
  auto malformed = OpenPostgresStore("postgresql://calib:s3cret@/db?nosuchoption=1");
  EXPECT_EQ(malformed.status().code(), absl::StatusCode::kInvalidArgument) << malformed.status();
  EXPECT_THAT(malformed.status().message(), Not(HasSubstr("s3cret")));

  auto unreachable = OpenPostgresStore("postgresql://calib:s3cret@/db?host=/nonexistent/dir");
  EXPECT_EQ(unreachable.status().code(), absl::StatusCode::kUnavailable) << unreachable.status();
  EXPECT_THAT(unreachable.status().message(), HasSubstr("calib:***@"));
  EXPECT_THAT(unreachable.status().message(), Not(HasSubstr("s3cret")));

  OpenOptions bad;
  bad.scan_compression_level = 10;
  EXPECT_EQ(OpenPostgresStore("postgresql://calib@/db", bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(IsPostgresUrl("postgres://h/db"));
  EXPECT_TRUE(IsPostgresUrl("postgresql://h/db"));
  EXPECT_FALSE(IsPostgresUrl("/var/lib/calibd/calib.db"));
}

// PostgreSQL text cannot hold a NUL byte or invalid UTF-8 (SQLite's can): the write is
// refused with InvalidArgument and stores nothing, instead of storing a cut string.
TEST_F(PostgresStoreTest, TextPostgresCannotHoldIsRefusedWhole) {
  auto store = OpenPostgresStore(url_);
  ASSERT_TRUE(store.ok()) << store.status();
  const std::string nul("a\0b", 3);
  const absl::Status s = (*store)->CreateRobot({"arm", "model", nul, 0});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_EQ((*store)->GetRobot("arm").status().code(), absl::StatusCode::kNotFound);
  // Nor can it hold invalid UTF-8 (the database is UTF8).
  const absl::Status utf8 = (*store)->CreateRobot({"arm", "model", "\xff\xfe", 0});
  EXPECT_EQ(utf8.code(), absl::StatusCode::kInvalidArgument) << utf8;
  EXPECT_EQ((*store)->GetRobot("arm").status().code(), absl::StatusCode::kNotFound);
}

// Doubles are sent as text; every one must come back bit for bit.
TEST_F(PostgresStoreTest, DoublesRoundTripExactly) {
  auto opened = OpenPostgresStore(url_);
  ASSERT_TRUE(opened.ok()) << opened.status();
  Store& store = **opened;
  const std::string sid = store.CreateSession(NewSession())->session_id;
  const double values[][3] = {{1.0 / 3, -2.0 / 7, 1e300},
                              {DBL_MIN, DBL_TRUE_MIN, -DBL_MAX},
                              {0.1, 123.456789012345678, -0.0}};
  for (int pose = 0; pose < 3; ++pose) {
    CaptureRecord c = NewCapture(sid, pose);
    for (int a = 0; a < 3; ++a) c.apex_mm[a] = values[pose][a];
    ASSERT_TRUE(store.CreateCapture(c).ok());
    auto got = store.GetCapture(sid, pose);
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(std::memcmp(got->apex_mm, values[pose], sizeof(values[pose])), 0) << pose;
    EXPECT_EQ(got->joints_deg, c.joints_deg);
  }
}

// Two stores (two calibd) on one database see each other's writes; ids stay unique.
TEST_F(PostgresStoreTest, TwoStoresShareOneDatabase) {
  auto a = OpenPostgresStore(url_);
  auto b = OpenPostgresStore(url_);
  ASSERT_TRUE(a.ok() && b.ok());
  const std::string s1 = (*a)->CreateSession(NewSession())->session_id;
  const std::string s2 = (*b)->CreateSession(NewSession())->session_id;
  EXPECT_NE(s1, s2);
  ASSERT_TRUE((*a)->CreateCapture(NewCapture(s2, 3), testutil::SyntheticScan(200, 5)).ok());
  EXPECT_EQ((*b)->GetSession(s2)->capture_count, 1);
  EXPECT_EQ(*(*b)->GetCaptureScan(s2, 3), testutil::SyntheticScan(200, 5));
  EXPECT_EQ((*b)->CreateCapture(NewCapture(s2, 3)).status().code(),
            absl::StatusCode::kAlreadyExists);
}

// The server drops the store's connection (a restart, a failover, an idle timeout): the
// call that meets the dropped connection fails with UNAVAILABLE at worst, a write in it
// stores nothing, and the store reconnects by itself at the next call.
TEST_F(PostgresStoreTest, ReconnectsAfterTheServerDropsTheConnection) {
  auto opened = OpenPostgresStore(url_);
  ASSERT_TRUE(opened.ok()) << opened.status();
  Store& store = **opened;
  const std::string sid = store.CreateSession(NewSession())->session_id;
  const std::string db = PostgresDatabaseNameFor(root_.path());
  const std::string drop =
      "SELECT COUNT(*) FROM (SELECT pg_terminate_backend(pid, 5000) FROM "
      "pg_stat_activity WHERE datname = '" +
      db + "' AND pid <> pg_backend_pid()) t";
  ASSERT_EQ(QueryInt(drop), 1) << "the store holds one connection";
  absl::StatusOr<SessionRecord> read = store.GetSession(sid);
  if (!read.ok()) {
    EXPECT_EQ(read.status().code(), absl::StatusCode::kUnavailable) << read.status();
  }
  absl::StatusOr<SessionRecord> again = store.GetSession(sid);
  ASSERT_TRUE(again.ok()) << again.status() << " (first: " << read.status() << ")";

  ASSERT_EQ(QueryInt(drop), 1);
  const std::string scan = testutil::SyntheticScan(300, 2);
  absl::StatusOr<CaptureRecord> write = store.CreateCapture(NewCapture(sid, 1), scan);
  if (!write.ok()) {
    EXPECT_EQ(write.status().code(), absl::StatusCode::kUnavailable) << write.status();
    EXPECT_EQ(store.GetCapture(sid, 1).status().code(), absl::StatusCode::kNotFound);
    ASSERT_TRUE(store.CreateCapture(NewCapture(sid, 1), scan).ok());
  }
  EXPECT_EQ(*store.GetCaptureScan(sid, 1), scan);
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM scans"), 1);
}

}  // namespace
}  // namespace calib::storage
