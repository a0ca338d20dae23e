#include "calib/storage/store.h"

#include <sqlite3.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace calib::storage {
namespace {

using ::testing::HasSubstr;

class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            absl::StrCat("calib_store_test_", ::getpid(), "_", counter_++);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

std::unique_ptr<Store> OpenOrDie(const std::string& path, const OpenOptions& o = {}) {
  absl::StatusOr<std::unique_ptr<Store>> s = Store::Open(path, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

SessionRecord NewSession() {
  SessionRecord s;
  s.robot_model = "rb5-850";
  s.joint_count = 6;
  s.jig_leg_length_mm = 50;
  s.display_name = "cell 3";
  return s;
}

CaptureRecord NewCapture(const std::string& session, int pose) {
  CaptureRecord c;
  c.session_id = session;
  c.pose_id = pose;
  c.joints_deg = {0.1 * pose, -90.25, 1e-17, 45, -0.3333333333333333, 180};
  c.apex_mm[0] = 1.5;
  c.apex_mm[1] = -2.25;
  c.apex_mm[2] = 700.125;
  c.feature_data = std::string("\0\x01\x02 feature", 11);
  c.point_count = 4;
  return c;
}

// A scan that looks like a real one: points on a plane patch with noise.
std::string SyntheticScan(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.02f);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::string bytes(static_cast<size_t>(n) * 12, '\0');
  for (int i = 0; i < n; ++i) {
    float p[3] = {u(rng), u(rng), 0};
    p[2] = 700.f + 0.3f * p[0] + noise(rng);
    std::memcpy(bytes.data() + 12 * i, p, 12);
  }
  return bytes;
}

int CountRows(const std::string& db_path, const std::string& table) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  const std::string sql = "SELECT COUNT(*) FROM " + table;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_step(st), SQLITE_ROW);
  const int n = sqlite3_column_int(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return n;
}

TEST(ScanCodec, RoundTripsAndCompresses) {
  const std::string raw = SyntheticScan(20000, 7);
  absl::StatusOr<std::string> c = CompressScan(raw, 1);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_LT(c->size(), raw.size());  // byte shuffling makes float data compressible
  absl::StatusOr<std::string> back = DecompressScan(*c, static_cast<int64_t>(raw.size()));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, raw);
  // A tail that is not a whole float survives too.
  const std::string odd = raw.substr(0, 1001);
  absl::StatusOr<std::string> c2 = CompressScan(odd, 6);
  ASSERT_TRUE(c2.ok());
  EXPECT_EQ(*DecompressScan(*c2, 1001), odd);
}

TEST(ScanCodec, CorruptDataIsDataLoss) {
  absl::StatusOr<std::string> c = CompressScan(SyntheticScan(100, 1), 1);
  ASSERT_TRUE(c.ok());
  std::string bad = *c;
  bad[bad.size() / 2] ^= 0x5a;
  bad.resize(bad.size() - 3);
  EXPECT_EQ(DecompressScan(bad, 1200).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecompressScan(*c, 1199).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(CompressScan("x", 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Store, FreshDatabaseIsMigratedToLatestInWalMode) {
  TempDir dir;
  auto store = OpenOrDie(dir.File("calib.db"));
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(CountRows(dir.File("calib.db"), "schema_version"), kLatestSchemaVersion);
  EXPECT_TRUE(std::filesystem::exists(dir.File("calib.db-wal")));
}

TEST(Store, MigratesAnOldDatabaseKeepingItsData) {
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
  EXPECT_EQ(*store->SchemaVersion(), 2);
  EXPECT_EQ(store->GetCapture(id, 3)->pose_id, 3);
  // The v2 indexes exist.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT COUNT(*) FROM sqlite_master WHERE type='index' AND "
                               "name IN ('jobs_by_state','jobs_by_session')",
                               -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 2);
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST(Store, RefusesNewerSchemaAndBadFiles) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  { ASSERT_NE(OpenOrDie(path), nullptr); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO schema_version VALUES(99, 0)", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto newer = Store::Open(path);
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(newer.status().message(), HasSubstr("99"));

  auto missing_dir = Store::Open(dir.File("no/such/dir/calib.db"));
  EXPECT_EQ(missing_dir.status().code(), absl::StatusCode::kInternal);
  OpenOptions bad;
  bad.target_schema_version = 0;
  EXPECT_EQ(Store::Open(dir.File("x.db"), bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Store, RobotCrud) {
  auto store = OpenOrDie(":memory:");
  ASSERT_TRUE(store->CreateRobot({"my-arm", "model text", "desc", 0}).ok());
  EXPECT_EQ(store->CreateRobot({"my-arm", "other", "", 0}).code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(store->GetRobot("my-arm")->model_text, "model text");
  EXPECT_EQ(store->GetRobot("nope").status().code(), absl::StatusCode::kNotFound);
  ASSERT_TRUE(store->CreateRobot({"a-arm", "t", "", 0}).ok());
  auto all = store->ListRobots();
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "a-arm");
}

TEST(Store, SessionCrudPaginationAndLimit) {
  auto store = OpenOrDie(":memory:");
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    auto s = store->CreateSession(NewSession(), /*max_sessions=*/5);
    ASSERT_TRUE(s.ok()) << s.status();
    ids.push_back(s->session_id);
  }
  EXPECT_EQ(ids[0], "s-000001");
  auto over = store->CreateSession(NewSession(), 5);
  EXPECT_EQ(over.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.status().message(), HasSubstr("5 sessions"));

  // Pages of 2, newest first, cover all five exactly once.
  std::vector<std::string> seen;
  std::string token;
  int pages = 0;
  do {
    auto page = store->ListSessions(2, token);
    ASSERT_TRUE(page.ok()) << page.status();
    for (const auto& s : page->items) seen.push_back(s.session_id);
    token = page->next_page_token;
    ++pages;
  } while (!token.empty());
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(seen, (std::vector<std::string>{ids[4], ids[3], ids[2], ids[1], ids[0]}));
  EXPECT_EQ(store->ListSessions(2, "garbage").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->ListSessions(0, "").status().code(), absl::StatusCode::kInvalidArgument);

  auto got = store->GetSession(ids[2]);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->robot_model, "rb5-850");
  EXPECT_EQ(got->joint_count, 6);
  EXPECT_DOUBLE_EQ(got->jig_leg_length_mm, 50);
  ASSERT_TRUE(store->DeleteSession(ids[2]).ok());
  EXPECT_EQ(store->GetSession(ids[2]).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteSession(ids[2]).code(), absl::StatusCode::kNotFound);
  // Ids are never reused.
  EXPECT_EQ(store->CreateSession(NewSession())->session_id, "s-000006");
}

TEST(Store, CaptureCrudWithScan) {
  auto store = OpenOrDie(":memory:");
  const std::string sid = store->CreateSession(NewSession())->session_id;
  const std::string scan = SyntheticScan(5000, 3);
  CaptureRecord c = NewCapture(sid, 7);
  c.point_count = 5000;
  ASSERT_TRUE(store->CreateCapture(c, scan).ok());
  auto got = store->GetCapture(sid, 7);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->joints_deg, c.joints_deg);  // exact round trip of doubles
  EXPECT_EQ(got->apex_mm[2], 700.125);
  EXPECT_EQ(got->feature_data, c.feature_data);
  EXPECT_EQ(got->point_count, 5000);
  EXPECT_EQ(got->state, CaptureState::kAccepted);
  EXPECT_EQ(*store->GetCaptureScan(sid, 7), scan);

  // Same pose again: ALREADY_EXISTS.
  auto dup = store->CreateCapture(NewCapture(sid, 7));
  EXPECT_EQ(dup.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(dup.status().message(), HasSubstr("pose_id 7"));
  // Unknown session / negative pose.
  EXPECT_EQ(store->CreateCapture(NewCapture("s-999", 1)).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(store->CreateCapture(NewCapture(sid, -1)).status().code(),
            absl::StatusCode::kInvalidArgument);

  // A rejected capture is replaced by a new upload.
  CaptureRecord rej = NewCapture(sid, 2);
  rej.state = CaptureState::kRejected;
  rej.rejection_reason = "no jig";
  ASSERT_TRUE(store->CreateCapture(rej, SyntheticScan(100, 1)).ok());
  EXPECT_EQ(store->GetSession(sid)->capture_count, 2);
  EXPECT_EQ(store->GetSession(sid)->accepted_capture_count, 1);
  EXPECT_EQ(store->ListAcceptedCaptures(sid)->size(), 1u);
  CaptureRecord again = NewCapture(sid, 2);
  again.source = CaptureSource::kMeasured;
  ASSERT_TRUE(store->CreateCapture(again).ok());
  EXPECT_EQ(store->GetCapture(sid, 2)->state, CaptureState::kAccepted);
  EXPECT_EQ(store->GetCaptureScan(sid, 2).status().code(), absl::StatusCode::kNotFound);

  // Listing by pose id, paginated.
  for (int p : {0, 1, 5, 9}) ASSERT_TRUE(store->CreateCapture(NewCapture(sid, p)).ok());
  std::vector<int> poses;
  std::string token;
  do {
    auto page = store->ListCaptures(sid, 4, token);
    ASSERT_TRUE(page.ok()) << page.status();
    for (const auto& x : page->items) poses.push_back(x.pose_id);
    token = page->next_page_token;
  } while (!token.empty());
  EXPECT_EQ(poses, (std::vector<int>{0, 1, 2, 5, 7, 9}));
  EXPECT_EQ(store->ListCaptures("s-404", 4, "").status().code(), absl::StatusCode::kNotFound);

  // Re-processing replaces the outcome only.
  CaptureRecord upd = NewCapture(sid, 7);
  upd.state = CaptureState::kRejected;
  upd.rejection_reason = "re-run: face 2 has 37 points";
  upd.apex_mm[0] = 9;
  upd.feature_data.clear();
  upd.joints_deg = {1};  // ignored
  auto updated = store->UpdateCaptureFeature(upd);
  ASSERT_TRUE(updated.ok()) << updated.status();
  EXPECT_EQ(updated->state, CaptureState::kRejected);
  EXPECT_EQ(updated->rejection_reason, "re-run: face 2 has 37 points");
  EXPECT_EQ(updated->apex_mm[0], 9);
  EXPECT_EQ(updated->joints_deg, c.joints_deg);
  EXPECT_EQ(updated->point_count, 5000);
  EXPECT_EQ(*store->GetCaptureScan(sid, 7), scan);
  upd.pose_id = 77;
  EXPECT_EQ(store->UpdateCaptureFeature(upd).status().code(), absl::StatusCode::kNotFound);

  ASSERT_TRUE(store->DeleteCapture(sid, 7).ok());
  EXPECT_EQ(store->GetCapture(sid, 7).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->GetCaptureScan(sid, 7).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->DeleteCapture(sid, 7).code(), absl::StatusCode::kNotFound);
}

TEST(Store, FailedWriteLeavesNothing) {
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
  auto fin = store->FinishJob(jid, JobState::kSucceeded, absl::OkStatus(),
                              ResultRecord{jid, "result", "{}"});
  EXPECT_FALSE(fin.ok());
  EXPECT_EQ(store->GetJob(jid)->state, JobState::kRunning);
  EXPECT_EQ(store->GetResult(jid).status().code(), absl::StatusCode::kNotFound);
}

TEST(Store, JobLifecycle) {
  auto store = OpenOrDie(":memory:");
  const std::string sid = store->CreateSession(NewSession())->session_id;
  JobRecord j;
  j.session_id = sid;
  j.request_data = "req";
  j.capture_count = 12;
  auto created = store->CreateJob(j);
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->job_id, "j-000001");
  EXPECT_EQ(created->state, JobState::kQueued);
  JobRecord bad = j;
  bad.session_id = "s-nope";
  EXPECT_EQ(store->CreateJob(bad).status().code(), absl::StatusCode::kNotFound);

  // An active job blocks deleting its session.
  EXPECT_EQ(store->DeleteSession(sid).code(), absl::StatusCode::kFailedPrecondition);

  auto started = store->StartJob(created->job_id);
  ASSERT_TRUE(started.ok());
  EXPECT_EQ(started->state, JobState::kRunning);
  EXPECT_EQ(started->attempt, 1);
  EXPECT_EQ(store->StartJob(created->job_id).status().code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(store->UpdateJobProgress(created->job_id, 3, 30, 0.125, "identifying").ok());
  auto mid = store->GetJob(created->job_id);
  EXPECT_EQ(mid->iteration, 3);
  EXPECT_DOUBLE_EQ(mid->rms_mm, 0.125);
  EXPECT_EQ(mid->stage, "identifying");
  EXPECT_EQ(store->ListJobsInState({JobState::kRunning})->size(), 1u);

  // Interrupted: back to QUEUED, attempt kept, started again -> attempt 2.
  ASSERT_TRUE(store->RequeueJob(created->job_id, "requeued after restart").ok());
  EXPECT_EQ(store->GetJob(created->job_id)->state, JobState::kQueued);
  EXPECT_EQ(store->StartJob(created->job_id)->attempt, 2);
  EXPECT_EQ(store->GetJob(created->job_id)->iteration, 0);  // progress restarts
  ASSERT_TRUE(store->UpdateJobProgress(created->job_id, 4, 30, 0.1, "identifying").ok());

  auto done = store->FinishJob(created->job_id, JobState::kSucceeded, absl::OkStatus(),
                               ResultRecord{created->job_id, "bytes", "{\"a\":1}"});
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state, JobState::kSucceeded);
  EXPECT_GT(done->end_time_ms, 0);
  EXPECT_EQ(store->GetResult(created->job_id)->result_json, "{\"a\":1}");
  EXPECT_EQ(
      store->FinishJob(created->job_id, JobState::kFailed, absl::InternalError("x"), std::nullopt)
          .status()
          .code(),
      absl::StatusCode::kFailedPrecondition);
  // Progress updates of a finished job are ignored.
  ASSERT_TRUE(store->UpdateJobProgress(created->job_id, 9, 30, 9, "late").ok());
  EXPECT_EQ(store->GetJob(created->job_id)->iteration, 4);

  // Cancelling a queued job ends it at once; cancelling a running job only flags it.
  auto q = store->CreateJob(j);
  auto cq = store->RequestCancel(q->job_id);
  EXPECT_EQ(cq->state, JobState::kCancelled);
  EXPECT_EQ(cq->error_code, static_cast<int>(absl::StatusCode::kCancelled));
  auto r = store->CreateJob(j);
  ASSERT_TRUE(store->StartJob(r->job_id).ok());
  auto cr = store->RequestCancel(r->job_id);
  EXPECT_EQ(cr->state, JobState::kRunning);
  EXPECT_TRUE(cr->cancel_requested);
  auto fr = store->FinishJob(r->job_id, JobState::kCancelled,
                             absl::CancelledError("cancelled by request"), std::nullopt);
  EXPECT_EQ(fr->state, JobState::kCancelled);
  EXPECT_EQ(fr->error_message, "cancelled by request");
  EXPECT_EQ(store->GetJob("j-404").status().code(), absl::StatusCode::kNotFound);

  // Listing newest first, filtered by session.
  const std::string sid2 = store->CreateSession(NewSession())->session_id;
  JobRecord other;
  other.session_id = sid2;
  ASSERT_TRUE(store->CreateJob(other).ok());
  auto all = store->ListJobs("", 10, "");
  ASSERT_EQ(all->items.size(), 4u);
  EXPECT_EQ(all->items[0].session_id, sid2);
  auto mine = store->ListJobs(sid, 2, "");
  ASSERT_EQ(mine->items.size(), 2u);
  EXPECT_FALSE(mine->next_page_token.empty());
  auto rest = store->ListJobs(sid, 2, mine->next_page_token);
  ASSERT_EQ(rest->items.size(), 1u);
  EXPECT_EQ(rest->items[0].job_id, "j-000001");
  EXPECT_TRUE(rest->next_page_token.empty());

  // Deleting the session takes its jobs and results with it.
  ASSERT_TRUE(store->DeleteSession(sid).ok());
  EXPECT_EQ(store->GetJob("j-000001").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->GetResult("j-000001").status().code(), absl::StatusCode::kNotFound);
}

TEST(Store, ReopenPersistsEverything) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  const std::string scan = SyntheticScan(3000, 11);
  std::string sid;
  std::string jid;
  {
    auto store = OpenOrDie(path);
    sid = store->CreateSession(NewSession())->session_id;
    ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 4), scan).ok());
    ASSERT_TRUE(store->CreateRobot({"arm", "text", "", 0}).ok());
    JobRecord j;
    j.session_id = sid;
    jid = store->CreateJob(j)->job_id;
    ASSERT_TRUE(store->StartJob(jid).ok());
  }
  auto store = OpenOrDie(path);
  EXPECT_EQ(store->GetSession(sid)->capture_count, 1);
  EXPECT_EQ(*store->GetCaptureScan(sid, 4), scan);
  EXPECT_EQ(store->GetRobot("arm")->model_text, "text");
  EXPECT_EQ(store->GetJob(jid)->state, JobState::kRunning);  // recovery is the server's
}

TEST(Store, ConcurrentWritersAreSerialized) {
  TempDir dir;
  auto store = OpenOrDie(dir.File("calib.db"));
  const std::string sid = store->CreateSession(NewSession())->session_id;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 25; ++i) {
        if (!store->CreateCapture(NewCapture(sid, t * 100 + i), SyntheticScan(50, t)).ok()) {
          ++failures;
        }
        if (!store->GetSession(sid).ok()) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(store->GetSession(sid)->capture_count, 100);
}

}  // namespace
}  // namespace calib::storage
