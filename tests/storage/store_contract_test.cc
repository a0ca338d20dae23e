// The Store contract (store_contract.h), against the interface only.
#include "store_contract.h"

#include <atomic>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "calib/storage/scan_codec.h"
#include "calib/storage/store.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"

namespace calib::storage {
namespace {

using ::testing::HasSubstr;
using testutil::NewCapture;
using testutil::NewSession;
using testutil::SyntheticScan;

TEST_P(StoreContractTest, RobotCrud) {
  Store* store = store_.get();
  ASSERT_TRUE(store->CreateRobot({"my-arm", "model text", "desc", 0}).ok());
  EXPECT_EQ(store->CreateRobot({"my-arm", "other", "", 0}).code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(store->GetRobot("my-arm")->model_text, "model text");
  EXPECT_GT(store->GetRobot("my-arm")->create_time_ms, 0);
  EXPECT_EQ(store->GetRobot("nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->CreateRobot({"", "t", "", 0}).code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(store->CreateRobot({"a-arm", "t", "", 0}).ok());
  auto all = store->ListRobots();
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "a-arm");
}

TEST_P(StoreContractTest, SessionCrudPaginationAndLimit) {
  Store* store = store_.get();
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

TEST_P(StoreContractTest, SessionLimitBoundaries) {
  Store* store = store_.get();
  constexpr int kLimit = 3;
  // N-1 sessions exist: one more is allowed, reaching the limit.
  for (int i = 0; i < kLimit; ++i) {
    ASSERT_TRUE(store->CreateSession(NewSession(), kLimit).ok()) << "session " << i + 1;
  }
  // N exist: refused, and nothing is stored.
  auto at_limit = store->CreateSession(NewSession(), kLimit);
  EXPECT_EQ(at_limit.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(at_limit.status().message(), HasSubstr("max_sessions 3"));
  EXPECT_EQ(store->ListSessions(1000, "")->items.size(), 3u);
  // A limit of N+1 admits one more; then N+1 exist and a limit of N refuses too.
  ASSERT_TRUE(store->CreateSession(NewSession(), kLimit + 1).ok());
  EXPECT_EQ(store->CreateSession(NewSession(), kLimit + 1).status().code(),
            absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(store->CreateSession(NewSession(), kLimit).status().code(),
            absl::StatusCode::kResourceExhausted);
  // Deleting one frees a place.
  ASSERT_TRUE(store->DeleteSession("s-000001").ok());
  auto freed = store->CreateSession(NewSession(), kLimit + 1);
  ASSERT_TRUE(freed.ok()) << freed.status();
  EXPECT_EQ(freed->session_id, "s-000005");
  // 0 and negative mean no limit.
  EXPECT_TRUE(store->CreateSession(NewSession(), 0).ok());
  EXPECT_TRUE(store->CreateSession(NewSession(), -1).ok());
  EXPECT_EQ(store->ListSessions(1000, "")->items.size(), 6u);
}

TEST_P(StoreContractTest, PageSizeBoundaries) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  for (int p = 0; p < 3; ++p) ASSERT_TRUE(store->CreateCapture(NewCapture(sid, p)).ok());
  JobRecord j;
  j.session_id = sid;
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(store->CreateJob(j).ok());
  AddSession();
  AddSession();  // 3 sessions, 3 captures, 2 jobs

  for (int bad : {-1, 0, 1001}) {
    SCOPED_TRACE(bad);
    EXPECT_EQ(store->ListSessions(bad, "").status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(store->ListCaptures(sid, bad, "").status().code(),
              absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(store->ListJobs("", bad, "").status().code(), absl::StatusCode::kInvalidArgument);
  }
  EXPECT_EQ(store->ListCaptures(sid, 2, "-1").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->ListJobs("", 2, "x").status().code(), absl::StatusCode::kInvalidArgument);

  // The largest page holds everything and is the last.
  auto big = store->ListCaptures(sid, 1000, "");
  ASSERT_TRUE(big.ok()) << big.status();
  EXPECT_EQ(big->items.size(), 3u);
  EXPECT_TRUE(big->next_page_token.empty());
  // A page exactly as large as what is left is the last page.
  auto exact_sessions = store->ListSessions(3, "");
  ASSERT_TRUE(exact_sessions.ok());
  EXPECT_EQ(exact_sessions->items.size(), 3u);
  EXPECT_TRUE(exact_sessions->next_page_token.empty());
  auto exact_jobs = store->ListJobs(sid, 2, "");
  ASSERT_TRUE(exact_jobs.ok());
  EXPECT_EQ(exact_jobs->items.size(), 2u);
  EXPECT_TRUE(exact_jobs->next_page_token.empty());
  // One fewer: a full page and a token to a last page of one.
  auto first = store->ListCaptures(sid, 2, "");
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->items.size(), 2u);
  ASSERT_FALSE(first->next_page_token.empty());
  auto last = store->ListCaptures(sid, 2, first->next_page_token);
  ASSERT_TRUE(last.ok()) << last.status();
  ASSERT_EQ(last->items.size(), 1u);
  EXPECT_EQ(last->items[0].pose_id, 2);
  EXPECT_TRUE(last->next_page_token.empty());
  // Pages of one walk every item once.
  std::vector<std::string> jobs;
  std::string token;
  do {
    auto page = store->ListJobs("", 1, token);
    ASSERT_TRUE(page.ok()) << page.status();
    ASSERT_EQ(page->items.size(), 1u);
    jobs.push_back(page->items[0].job_id);
    token = page->next_page_token;
  } while (!token.empty());
  EXPECT_EQ(jobs, (std::vector<std::string>{"j-000002", "j-000001"}));
}

// A scan encoded by the caller (calibd's ingest encodes while it estimates) and one in
// the codec of older calibd versions (zlib) both read back as the raw bytes; a scan of an
// unknown codec is refused and nothing is stored.
TEST_P(StoreContractTest, PreEncodedScansOfEitherCodecReadBack) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  const std::string raw = SyntheticScan(3000, 8);
  absl::StatusOr<EncodedScan> zstd = EncodeScan(raw, 3);
  absl::StatusOr<EncodedScan> zlib = EncodeScanZlib(raw, 1);
  ASSERT_TRUE(zstd.ok() && zlib.ok());
  ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 1), *zstd).ok());
  ASSERT_TRUE(store->CreateCapture(NewCapture(sid, 2), *zlib).ok());
  EXPECT_EQ(*store->GetCaptureScan(sid, 1), raw);
  EXPECT_EQ(*store->GetCaptureScan(sid, 2), raw);
  EncodedScan unknown = *zstd;
  unknown.codec = "lz4";
  absl::StatusOr<CaptureRecord> bad = store->CreateCapture(NewCapture(sid, 3), unknown);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("lz4"));
  EXPECT_EQ(store->GetCapture(sid, 3).status().code(), absl::StatusCode::kNotFound);
}

TEST_P(StoreContractTest, CaptureCrudWithScan) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  const std::string scan = SyntheticScan(5000, 3);
  const CaptureRecord c = AddScanCapture(sid, 7, scan);
  ASSERT_EQ(c.point_count, 5000);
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

// A second upload at an accepted pose is refused and changes nothing: not the listing,
// not the record, not the stored scan bytes, not the session's counts.
TEST_P(StoreContractTest, DuplicateCaptureChangesNothing) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  const std::string scan = SyntheticScan(2000, 5);
  const CaptureRecord first = AddScanCapture(sid, 4, scan);
  AddScanCapture(sid, 8, "");

  CaptureRecord second = NewCapture(sid, 4);
  second.joints_deg = {1, 2, 3, 4, 5, 6};
  second.apex_mm[0] = -77;
  second.feature_data = "other feature";
  second.point_count = 10;
  second.state = CaptureState::kRejected;
  second.rejection_reason = "should not be stored";
  for (const std::string& other_scan : {SyntheticScan(10, 99), std::string()}) {
    auto dup = store->CreateCapture(second, other_scan);
    EXPECT_EQ(dup.status().code(), absl::StatusCode::kAlreadyExists) << dup.status();
  }

  auto page = store->ListCaptures(sid, 1000, "");
  ASSERT_TRUE(page.ok()) << page.status();
  ASSERT_EQ(page->items.size(), 2u);
  const CaptureRecord& kept = page->items[0];
  EXPECT_EQ(kept.pose_id, 4);
  EXPECT_EQ(kept.joints_deg, first.joints_deg);
  EXPECT_EQ(kept.apex_mm[0], first.apex_mm[0]);
  EXPECT_EQ(kept.feature_data, first.feature_data);
  EXPECT_EQ(kept.point_count, 2000);
  EXPECT_EQ(kept.state, CaptureState::kAccepted);
  EXPECT_EQ(kept.rejection_reason, "");
  auto stored_scan = store->GetCaptureScan(sid, 4);
  ASSERT_TRUE(stored_scan.ok()) << stored_scan.status();
  EXPECT_EQ(*stored_scan, scan);
  EXPECT_EQ(store->GetSession(sid)->capture_count, 2);
  EXPECT_EQ(store->GetSession(sid)->accepted_capture_count, 2);
}

// The owner (the creating token's name) is stored with the session, read back by Get and
// List, and stays empty for a session created without one; a session with an owner is
// one write (a failing statement leaves no session).
TEST_P(StoreContractTest, SessionOwnerRoundTrips) {
  Store* store = store_.get();
  SessionRecord owned = NewSession();
  owned.owner = "cell-07";
  auto a = store->CreateSession(owned);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->owner, "cell-07");
  auto b = store->CreateSession(NewSession());
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(store->GetSession(a->session_id)->owner, "cell-07");
  EXPECT_EQ(store->GetSession(b->session_id)->owner, "");
  auto page = store->ListSessions(10, "");
  ASSERT_TRUE(page.ok()) << page.status();
  ASSERT_EQ(page->items.size(), 2u);
  EXPECT_EQ(page->items[0].owner, "");  // newest first
  EXPECT_EQ(page->items[1].owner, "cell-07");

  owned.owner = "cell-08";
  int failures = 0;
  for (int k = 0; k < 10; ++k) {
    store->FailNextWriteForTesting(k);
    auto c = store->CreateSession(owned);
    if (c.ok()) {
      EXPECT_EQ(store->GetSession(c->session_id)->owner, "cell-08");
      break;
    }
    ++failures;
    EXPECT_EQ(store->ListSessions(10, "")->items.size(), 2u) << k;
  }
  EXPECT_GE(failures, 1);
}

// A measured capture's other markers are stored exactly, read back by Get and the lists,
// and go with the capture when a failing statement rolls it back.
TEST_P(StoreContractTest, CaptureMarkersRoundTripExactly) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  CaptureRecord c = NewCapture(sid, 4);
  c.source = CaptureSource::kMeasured;
  c.markers = {{2, {1.0 / 3.0, -1e-300, 700.125}}, {1, {-0.1, 2e17, 5}}};
  for (int k = 0; k < 10; ++k) {
    store->FailNextWriteForTesting(k);
    if (store->CreateCapture(c).ok()) break;
    EXPECT_EQ(store->GetCapture(sid, 4).status().code(), absl::StatusCode::kNotFound) << k;
  }
  const CaptureRecord plain = NewCapture(sid, 5);
  ASSERT_TRUE(store->CreateCapture(plain).ok());
  for (const CaptureRecord& got :
       {*store->GetCapture(sid, 4), store->ListAcceptedCaptures(sid)->at(0),
        store->ListCaptures(sid, 10, "")->items.at(0)}) {
    ASSERT_EQ(got.markers.size(), 2u);
    EXPECT_EQ(got.markers[0].marker, 2);
    EXPECT_EQ(got.markers[1].marker, 1);
    for (int i = 0; i < 2; ++i) {
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(got.markers[static_cast<size_t>(i)].position_mm[a],
                  c.markers[static_cast<size_t>(i)].position_mm[a]);  // bit for bit
      }
    }
  }
  EXPECT_TRUE(store->GetCapture(sid, 5)->markers.empty());
}

// Whatever statement of a write fails, the write leaves nothing; the first call that
// gets through stores everything.
TEST_P(StoreContractTest, WriteFailingAtAnyStatementLeavesNothing) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  const std::string scan = SyntheticScan(500, 8);
  int failures = 0;
  for (int k = 0; k < 20; ++k) {
    store->FailNextWriteForTesting(k);
    auto r = store->CreateCapture(NewCapture(sid, 1), scan);
    if (r.ok()) break;
    ++failures;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal) << r.status();
    EXPECT_EQ(store->GetCapture(sid, 1).status().code(), absl::StatusCode::kNotFound) << k;
    EXPECT_EQ(store->GetCaptureScan(sid, 1).status().code(), absl::StatusCode::kNotFound) << k;
    EXPECT_EQ(store->GetSession(sid)->capture_count, 0) << k;
  }
  EXPECT_GE(failures, 2) << "a capture with a scan is more than one statement";
  auto stored_scan = store->GetCaptureScan(sid, 1);
  ASSERT_TRUE(stored_scan.ok()) << stored_scan.status();
  EXPECT_EQ(*stored_scan, scan);

  JobRecord j;
  j.session_id = sid;
  const std::string jid = store->CreateJob(j)->job_id;
  ASSERT_TRUE(store->StartJob(jid).ok());
  failures = 0;
  for (int k = 0; k < 20; ++k) {
    store->FailNextWriteForTesting(k);
    auto fin = store->FinishJob(jid, JobState::kSucceeded, absl::OkStatus(),
                                ResultRecord{jid, "result bytes"});
    if (fin.ok()) break;
    ++failures;
    EXPECT_EQ(store->GetJob(jid)->state, JobState::kRunning) << k;
    EXPECT_EQ(store->GetResult(jid).status().code(), absl::StatusCode::kNotFound) << k;
  }
  EXPECT_GE(failures, 2) << "a job end with its result is more than one statement";
  EXPECT_EQ(store->GetJob(jid)->state, JobState::kSucceeded);
  auto result = store->GetResult(jid);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->result_data, "result bytes");
}

TEST_P(StoreContractTest, JobLifecycle) {
  Store* store = store_.get();
  const std::string sid = AddSession();
  JobRecord j;
  j.session_id = sid;
  j.request_data = "req";
  j.capture_count = 12;
  auto created = store->CreateJob(j);
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->job_id, "j-000001");
  EXPECT_EQ(created->state, JobState::kQueued);
  EXPECT_EQ(store->GetJob(created->job_id)->request_data, "req");
  EXPECT_EQ(store->GetJob(created->job_id)->capture_count, 12);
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
                               ResultRecord{created->job_id, std::string("by\0tes", 6)});
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state, JobState::kSucceeded);
  EXPECT_GT(done->end_time_ms, 0);
  EXPECT_EQ(store->GetResult(created->job_id)->result_data, std::string("by\0tes", 6));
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
  const std::string sid2 = AddSession();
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
  EXPECT_EQ(store->ListJobs("s-404", 2, "").status().code(), absl::StatusCode::kNotFound);

  // Deleting the session takes its jobs and results with it.
  ASSERT_TRUE(store->DeleteSession(sid).ok());
  EXPECT_EQ(store->GetJob("j-000001").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->GetResult("j-000001").status().code(), absl::StatusCode::kNotFound);
}

TEST_P(StoreContractTest, ReopenPersistsEverything) {
  const std::string scan = SyntheticScan(3000, 11);
  const std::string sid = AddSession();
  ASSERT_TRUE(store_->CreateCapture(NewCapture(sid, 4), scan).ok());
  ASSERT_TRUE(store_->CreateRobot({"arm", "text", "", 0}).ok());
  JobRecord j;
  j.session_id = sid;
  const std::string jid = store_->CreateJob(j)->job_id;
  ASSERT_TRUE(store_->StartJob(jid).ok());
  Reopen();
  EXPECT_EQ(store_->GetSession(sid)->capture_count, 1);
  EXPECT_EQ(*store_->GetCaptureScan(sid, 4), scan);
  EXPECT_EQ(store_->GetRobot("arm")->model_text, "text");
  EXPECT_EQ(store_->GetJob(jid)->state, JobState::kRunning);  // recovery is the server's
}

TEST_P(StoreContractTest, ConcurrentWritersAreSerialized) {
  Store* store = store_.get();
  const std::string sid = AddSession();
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
