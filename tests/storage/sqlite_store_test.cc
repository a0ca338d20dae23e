// The SQLite backend: the contract suite on it, and what only SQLite has (the file, WAL,
// migrations of old databases, transactions seen from a second connection).
#include "calib/storage/sqlite_store.h"

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/base/file.h"
#include "calib/storage/store.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"
#include "store_contract.h"

namespace calib::storage {
namespace {

using ::testing::HasSubstr;
using testutil::CountRows;
using testutil::NewCapture;
using testutil::NewSession;
using testutil::RawExec;
using testutil::RawQueryInt;
using testutil::RawQueryText;
using testutil::SyntheticScan;
using testutil::TempDir;

INSTANTIATE_TEST_SUITE_P(Sqlite, StoreContractTest,
                         ::testing::Values(StoreBackend{"sqlite",
                                                        [](const std::string& dir) {
                                                          return OpenSqliteStore(dir + "/calib.db");
                                                        }}),
                         StoreBackendName);

std::unique_ptr<Store> OpenOrDie(const std::string& path, const OpenOptions& o = {}) {
  absl::StatusOr<std::unique_ptr<Store>> s = Store::Open(path, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

TEST(SqliteStore, FreshDatabaseIsMigratedToLatestInWalMode) {
  TempDir dir;
  auto store = OpenOrDie(dir.File("calib.db"));
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(CountRows(dir.File("calib.db"), "schema_version"), kLatestSchemaVersion);
  EXPECT_TRUE(std::filesystem::exists(dir.File("calib.db-wal")));
}

// The WAL is checkpointed on the store's own thread: the database file grows while the
// store is open and a commit never crossed the fallback autocheckpoint (1 GiB), which
// only the background checkpointer can explain (SQLite alone would checkpoint at close).
// Schema 5 keeps the scans in the database (later ones write them beside it), which
// makes commits big enough to see.
TEST(SqliteStore, WalIsCheckpointedInTheBackground) {
  TempDir dir;
  OpenOptions v5;
  v5.target_schema_version = 5;
  auto store = OpenOrDie(dir.File("calib.db"), v5);
  ASSERT_NE(store, nullptr);
  const std::string session = store->CreateSession(NewSession())->session_id;
  const std::string scan = SyntheticScan(400'000, 7);  // 4.8 MB
  for (int pose = 0; pose < 4; ++pose) {
    CaptureRecord capture = NewCapture(session, pose);
    capture.source = CaptureSource::kScan;
    capture.point_count = 400'000;
    ASSERT_TRUE(store->CreateCapture(capture, scan).ok());
  }
  const std::uintmax_t written = 4 * scan.size() / 2;  // compressed, at least half
  std::uintmax_t size = 0;
  for (int i = 0; i < 100 && size < written; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    size = std::filesystem::file_size(dir.File("calib.db"));
  }
  EXPECT_GE(size, written) << "calib.db did not grow while the store was open";
}

TEST(SqliteStore, InMemoryDatabaseWorks) {
  auto store = OpenOrDie(":memory:");
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->CreateSession(NewSession())->session_id, "s-000001");
}

TEST(SqliteStore, MigratesAnOldDatabaseKeepingItsData) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  std::string id;
  {
    OpenOptions v1;
    v1.target_schema_version = 1;
    auto store = OpenOrDie(path, v1);
    ASSERT_NE(store, nullptr);
    EXPECT_EQ(*store->SchemaVersion(), 1);
    id = store->CreateSession(NewSession())->session_id;
    ASSERT_TRUE(store->CreateCapture(NewCapture(id, 3)).ok());
  }
  auto store = OpenOrDie(path);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(store->GetCapture(id, 3)->pose_id, 3);
  // The v2 indexes exist.
  EXPECT_EQ(RawQueryInt(path,
                        "SELECT COUNT(*) FROM sqlite_master WHERE type='index' AND "
                        "name IN ('jobs_by_state','jobs_by_session')"),
            2);
}

// Opens (creating) the database at `path` at schema `version`, creates one session there
// and returns it as read back at that version.
absl::StatusOr<SessionRecord> SessionAtSchema(const std::string& path, int version) {
  OpenOptions options;
  options.target_schema_version = version;
  absl::StatusOr<std::unique_ptr<Store>> store = Store::Open(path, options);
  if (!store.ok()) return store.status();
  absl::StatusOr<SessionRecord> created = (*store)->CreateSession(NewSession());
  if (!created.ok()) return created.status();
  return (*store)->GetSession(created->session_id);
}

// Sessions of a database from before schema v4 keep working and have no owner; new ones
// get theirs.
TEST(SqliteStore, MigratesVersion3SessionsToOwnerless) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  absl::StatusOr<SessionRecord> old_session = SessionAtSchema(path, 3);
  ASSERT_TRUE(old_session.ok()) << old_session.status();
  EXPECT_EQ(old_session->owner, "");
  const std::string old_id = old_session->session_id;
  ASSERT_EQ(RawQueryInt(path,
                        "SELECT COUNT(*) FROM pragma_table_info('sessions') "
                        "WHERE name = 'owner'"),
            0);
  auto store = OpenOrDie(path);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(store->GetSession(old_id)->owner, "");
  SessionRecord owned = NewSession();
  owned.owner = "cell-07";
  const std::string new_id = store->CreateSession(owned)->session_id;
  EXPECT_EQ(RawQueryInt(path, "SELECT COUNT(*) FROM sessions WHERE owner = 'cell-07'"), 1);
  EXPECT_EQ(store->GetSession(new_id)->owner, "cell-07");
}

// testdata/calib_v2.db stands for a database written by the old code of schema version 2:
// a frozen file, independent of the code under test. It was made once, with python3's
// sqlite3 module (SQLite 3.40.1), from that version's DDL (migrations 1 and 2 verbatim)
// plus a session "s-000001", its capture at pose 3, the SUCCEEDED job "j-000001" and its
// result, stored twice (results.result_data and results.result_json); then VACUUM. The
// test works on a copy in its own directory: the committed file is never modified.
TEST(SqliteStore, OpensAVersion2DatabaseAndReadsItsResult) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  std::error_code ec;
  std::filesystem::copy_file(CALIB_STORAGE_TESTDATA_DIR "/calib_v2.db", path, ec);
  ASSERT_FALSE(ec) << ec.message();
  ASSERT_EQ(RawQueryInt(path, "SELECT MAX(version) FROM schema_version"), 2);
  ASSERT_EQ(RawQueryText(path,
                         "SELECT dflt_value FROM pragma_table_info('results') "
                         "WHERE name = 'result_json' AND type = 'TEXT' AND \"notnull\" = 1"),
            "''");

  auto store = OpenOrDie(path);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(RawQueryInt(path,
                        "SELECT COUNT(*) FROM pragma_table_info('results') "
                        "WHERE name = 'result_json'"),
            0);
  auto result = store->GetResult("j-000001");
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->job_id, "j-000001");
  EXPECT_EQ(result->result_data, std::string("\x0a\x03"
                                             "abc\x00\x12\xff",
                                             8));
  auto job = store->GetJob("j-000001");
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->state, JobState::kSucceeded);
  EXPECT_EQ(job->iteration, 12);
  EXPECT_DOUBLE_EQ(job->rms_mm, 0.0421);
  EXPECT_EQ(job->end_time_ms, 1700000004000);
  auto session = store->GetSession("s-000001");
  ASSERT_TRUE(session.ok()) << session.status();
  EXPECT_EQ(session->display_name, "old cell");
  EXPECT_EQ(session->accepted_capture_count, 1);
  auto capture = store->GetCapture("s-000001", 3);
  ASSERT_TRUE(capture.ok()) << capture.status();
  EXPECT_EQ(capture->joints_deg,
            (std::vector<double>{0.1, -90.25, 1e-17, 45, -0.3333333333333333, 180}));
  EXPECT_EQ(capture->apex_mm[2], 700.125);
  // New writes continue the old id sequences and store one copy of a result.
  JobRecord j;
  j.session_id = "s-000001";
  auto next = store->CreateJob(j);
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_EQ(next->job_id, "j-000002");
  ASSERT_TRUE(store->StartJob(next->job_id).ok());
  ASSERT_TRUE(store
                  ->FinishJob(next->job_id, JobState::kSucceeded, absl::OkStatus(),
                              ResultRecord{next->job_id, "new"})
                  .ok());
  EXPECT_EQ(store->GetResult(next->job_id)->result_data, "new");
}

TEST(SqliteStore, RefusesNewerSchemaAndBadFiles) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  { ASSERT_NE(OpenOrDie(path), nullptr); }
  ASSERT_EQ(RawExec(path, "INSERT INTO schema_version VALUES(99, 0)"), "");
  auto newer = Store::Open(path);
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(newer.status().message(), HasSubstr("99"));

  auto missing_dir = Store::Open(dir.File("no/such/dir/calib.db"));
  EXPECT_EQ(missing_dir.status().code(), absl::StatusCode::kInternal);
  std::filesystem::create_directories(dir.File("garbage"));
  std::FILE* f = std::fopen(dir.File("garbage/calib.db").c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fputs("this is not an SQLite database, it is long enough to have a header....", f);
  std::fclose(f);
  EXPECT_EQ(OpenSqliteStore(dir.File("garbage/calib.db")).status().code(),
            absl::StatusCode::kInternal);
  OpenOptions bad;
  bad.target_schema_version = 0;
  EXPECT_EQ(Store::Open(dir.File("x.db"), bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad.target_schema_version = kLatestSchemaVersion + 1;
  EXPECT_EQ(Store::Open(dir.File("x.db"), bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(SqliteStore, FailedWriteLeavesNothing) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  auto store = OpenOrDie(path);
  const std::string sid = store->CreateSession(NewSession())->session_id;
  // CreateCapture's statements: 0 session check, 1 pose check, 2 insert capture,
  // 3 insert scan. Failing before the scan insert must undo the capture row too.
  store->FailNextWriteForTesting(3);
  auto r = store->CreateCapture(NewCapture(sid, 1), SyntheticScan(1000, 2));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal);
  EXPECT_EQ(store->GetCapture(sid, 1).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(CountRows(path, "captures"), 0);
  EXPECT_EQ(CountRows(path, "scans"), 0);
  // The next write works (the failure was one-shot and the transaction is closed).
  ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 1), SyntheticScan(1000, 2)).ok());
  EXPECT_EQ(CountRows(path, "captures"), 1);
  EXPECT_EQ(CountRows(path, "scans"), 1);

  // A job that fails while storing its result stays RUNNING without a result row.
  JobRecord j;
  j.session_id = sid;
  const std::string jid = store->CreateJob(j)->job_id;
  ASSERT_TRUE(store->StartJob(jid).ok());
  store->FailNextWriteForTesting(2);  // 0 load, 1 update state, 2 insert result
  auto fin =
      store->FinishJob(jid, JobState::kSucceeded, absl::OkStatus(), ResultRecord{jid, "result"});
  EXPECT_FALSE(fin.ok());
  EXPECT_EQ(store->GetJob(jid)->state, JobState::kRunning);
  EXPECT_EQ(store->GetResult(jid).status().code(), absl::StatusCode::kNotFound);
}

// The transaction seen from outside, without the testing hook: SQLite itself refuses the
// last row of a multi-row write (a trigger installed through a second connection), and
// the raw tables show that the rows written before it are gone too.
TEST(SqliteStore, ConstraintFailureInAMultiRowWriteRollsBackTheEarlierRows) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  auto store = OpenOrDie(path);
  const std::string sid = store->CreateSession(NewSession())->session_id;
  JobRecord j;
  j.session_id = sid;
  const std::string jid = store->CreateJob(j)->job_id;
  ASSERT_TRUE(store->StartJob(jid).ok());
  ASSERT_EQ(RawExec(path,
                    "CREATE TRIGGER refuse_scans BEFORE INSERT ON scans BEGIN "
                    "SELECT RAISE(ABORT, 'scan refused by test'); END;"
                    "CREATE TRIGGER refuse_results BEFORE INSERT ON results BEGIN "
                    "SELECT RAISE(ABORT, 'result refused by test'); END;"),
            "");

  // Capture row, then scan row (refused).
  auto r = store->CreateCapture(NewCapture(sid, 5), SyntheticScan(300, 4));
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("scan refused by test"));
  EXPECT_EQ(CountRows(path, "captures"), 0);
  EXPECT_EQ(CountRows(path, "scans"), 0);
  // Job state, then result row (refused).
  auto fin =
      store->FinishJob(jid, JobState::kSucceeded, absl::OkStatus(), ResultRecord{jid, "bytes"});
  ASSERT_FALSE(fin.ok());
  EXPECT_THAT(fin.status().message(), HasSubstr("result refused by test"));
  EXPECT_EQ(RawQueryInt(path, "SELECT state FROM jobs WHERE job_id = 'j-000001'"),
            static_cast<int>(JobState::kRunning));
  EXPECT_EQ(RawQueryInt(path, "SELECT end_time_ms FROM jobs WHERE job_id = 'j-000001'"), 0);
  EXPECT_EQ(CountRows(path, "results"), 0);

  // Without the triggers the same writes land whole.
  ASSERT_EQ(RawExec(path, "DROP TRIGGER refuse_scans; DROP TRIGGER refuse_results;"), "");
  ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 5), SyntheticScan(300, 4)).ok());
  ASSERT_TRUE(
      store->FinishJob(jid, JobState::kSucceeded, absl::OkStatus(), ResultRecord{jid, "bytes"})
          .ok());
  EXPECT_EQ(CountRows(path, "captures"), 1);
  EXPECT_EQ(CountRows(path, "scans"), 1);
  EXPECT_EQ(CountRows(path, "results"), 1);
}

// A duplicate upload, checked in the raw tables: the stored capture row and scan blob are
// byte for byte what the first upload wrote.
TEST(SqliteStore, DuplicateCaptureLeavesTheStoredRowsUntouched) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  auto store = OpenOrDie(path);
  const std::string sid = store->CreateSession(NewSession())->session_id;
  ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 2), SyntheticScan(400, 1)).ok());
  const std::string capture_row =
      "SELECT quote(joints_deg) || quote(state) || quote(apex_x_mm) || quote(feature_data) || "
      "quote(point_count) || quote(create_time_ms) FROM captures";
  const std::string scan_row =
      "SELECT codec || raw_size || hex(data) || ifnull(file_name, '') FROM scans";
  const std::string file =
      dir.File("calib.db-scans/") + RawQueryText(path, "SELECT file_name FROM scans");
  const std::string file_before = *base::ReadFileToString(file, "scan file");
  const std::string capture_before = RawQueryText(path, capture_row);
  const std::string scan_before = RawQueryText(path, scan_row);
  CaptureRecord again = NewCapture(sid, 2);
  again.point_count = 99;
  again.apex_mm[0] = 1234;
  EXPECT_EQ(store->CreateCapture(again, SyntheticScan(900, 2)).status().code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(CountRows(path, "captures"), 1);
  EXPECT_EQ(CountRows(path, "scans"), 1);
  EXPECT_EQ(RawQueryText(path, capture_row), capture_before);
  EXPECT_EQ(RawQueryText(path, scan_row), scan_before);
  EXPECT_EQ(*base::ReadFileToString(file, "scan file"), file_before);
}

}  // namespace
}  // namespace calib::storage
