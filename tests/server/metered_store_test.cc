// MeteredStore over a real (in-memory) SQLite store: every call is forwarded and counted
// under its operation, errors by code, and each job's end by outcome with the run time the
// store recorded (its start and end times, an independent clock reading).
#include "server/metered_store.h"

#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/storage/store.h"
#include "gtest/gtest.h"
#include "metrics_text.h"
#include "server/metrics.h"
#include "test_util.h"

namespace calib::server {
namespace {

using testutil::MetricsText;
using testutil::ParseMetricsText;

class MeteredStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::unique_ptr<storage::Store> inner = testutil::OpenStore(":memory:");
    ASSERT_NE(inner, nullptr);
    store_ = std::make_unique<MeteredStore>(std::move(inner), &metrics_);
  }

  MetricsText Scrape() const {
    MetricsText text = ParseMetricsText(metrics_.Serialize());
    EXPECT_TRUE(text.errors.empty()) << text.errors.front();
    return text;
  }
  static double Calls(const MetricsText& t, const std::string& op) {
    return t.Value("calib_store_operation_duration_seconds_count", {{"operation", op}}).value_or(0);
  }
  static double Errors(const MetricsText& t, const std::string& op, const std::string& code) {
    return t.Value("calib_store_errors_total", {{"operation", op}, {"code", code}}).value_or(0);
  }
  static double Finished(const MetricsText& t, const std::string& outcome) {
    return t.Value("calib_jobs_finished_total", {{"outcome", outcome}}).value_or(0);
  }

  std::string NewSession() { return testutil::CreateRb5Session(*store_); }
  std::string NewJob(const std::string& session_id) {
    storage::JobRecord j;
    j.session_id = session_id;
    j.request_data = "request";
    return testutil::CreateJob(*store_, j);
  }

  Metrics metrics_;
  std::unique_ptr<storage::Store> store_;
};

TEST_F(MeteredStoreTest, CountsEveryCallByOperationAndErrorsByCode) {
  const std::string sid = NewSession();
  const std::string sid2 = NewSession();
  EXPECT_NE(sid, sid2);  // forwarded: the inner store assigned two ids

  absl::StatusOr<storage::SessionRecord> missing = store_->GetSession("s-999999");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  absl::StatusOr<storage::SessionRecord> got = store_->GetSession(sid);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->robot_model, "rb5-850");

  store_->FailNextWriteForTesting(0);  // forwarded too: the next write fails
  storage::SessionRecord s;
  s.robot_model = "rb5-850";
  s.joint_count = 6;
  EXPECT_EQ(store_->CreateSession(s).status().code(), absl::StatusCode::kInternal);

  const MetricsText t = Scrape();
  EXPECT_EQ(Calls(t, "create_session"), 3);
  EXPECT_EQ(Calls(t, "get_session"), 2);
  EXPECT_EQ(Calls(t, "list_sessions"), 0);
  EXPECT_EQ(Errors(t, "get_session", "NOT_FOUND"), 1);
  EXPECT_EQ(Errors(t, "create_session", "INTERNAL"), 1);
  EXPECT_EQ(t.All("calib_store_errors_total").size(), 2u);
  // Each call is one observation: two get_session calls, both in the +Inf bucket.
  EXPECT_EQ(*t.Value("calib_store_operation_duration_seconds_bucket",
                     {{"operation", "get_session"}, {"le", "+Inf"}}),
            2);
}

TEST_F(MeteredStoreTest, TimesAreWithinTheWallTimeAroundTheCalls) {
  const std::string sid = NewSession();
  const absl::Time t0 = absl::Now();
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(store_->ListSessions(10, "").ok());
  const double wall_s = absl::ToDoubleSeconds(absl::Now() - t0);
  const MetricsText t = Scrape();
  EXPECT_EQ(Calls(t, "list_sessions"), 5);
  const double sum =
      *t.Value("calib_store_operation_duration_seconds_sum", {{"operation", "list_sessions"}});
  EXPECT_GT(sum, 0);
  EXPECT_LE(sum, wall_s);
}

TEST_F(MeteredStoreTest, AFinishedJobIsCountedByOutcomeWithTheRunTimeTheStoreRecorded) {
  const std::string sid = NewSession();
  const std::string jid = NewJob(sid);
  ASSERT_TRUE(store_->StartJob(jid).ok());
  absl::SleepFor(absl::Milliseconds(20));
  storage::ResultRecord result;
  result.job_id = jid;
  result.result_data = "result";
  absl::StatusOr<storage::JobRecord> done =
      store_->FinishJob(jid, storage::JobState::kSucceeded, absl::OkStatus(), result);
  ASSERT_TRUE(done.ok()) << done.status();
  ASSERT_GT(done->start_time_ms, 0);

  MetricsText t = Scrape();
  EXPECT_EQ(Finished(t, "succeeded"), 1);
  EXPECT_EQ(Finished(t, "failed"), 0);
  EXPECT_EQ(*t.Value("calib_job_duration_seconds_count", {{"outcome", "succeeded"}}), 1);
  EXPECT_NEAR(*t.Value("calib_job_duration_seconds_sum", {{"outcome", "succeeded"}}),
              (done->end_time_ms - done->start_time_ms) / 1000.0, 1e-9);
  EXPECT_GE(*t.Value("calib_job_duration_seconds_sum", {{"outcome", "succeeded"}}), 0.019);

  // Finishing it again is refused by the store: an error, not a second end.
  EXPECT_EQ(
      store_->FinishJob(jid, storage::JobState::kFailed, absl::InternalError("x"), std::nullopt)
          .status()
          .code(),
      absl::StatusCode::kFailedPrecondition);
  t = Scrape();
  EXPECT_EQ(Finished(t, "succeeded"), 1);
  EXPECT_EQ(Finished(t, "failed"), 0);
  EXPECT_EQ(Errors(t, "finish_job", "FAILED_PRECONDITION"), 1);
}

TEST_F(MeteredStoreTest, AJobCancelledWhileQueuedEndsOnceWithoutARunTime) {
  const std::string sid = NewSession();
  const std::string queued = NewJob(sid);
  absl::StatusOr<storage::JobRecord> cancelled = store_->RequestCancel(queued);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  ASSERT_EQ(cancelled->state, storage::JobState::kCancelled);
  absl::SleepFor(absl::Milliseconds(5));
  ASSERT_TRUE(store_->RequestCancel(queued).ok());  // again: already ended

  MetricsText t = Scrape();
  EXPECT_EQ(Finished(t, "cancelled"), 1);
  EXPECT_FALSE(t.Value("calib_job_duration_seconds_count", {{"outcome", "cancelled"}}));

  // A running job: the cancel is only a request; the job ends with FinishJob.
  const std::string running = NewJob(sid);
  ASSERT_TRUE(store_->StartJob(running).ok());
  absl::StatusOr<storage::JobRecord> requested = store_->RequestCancel(running);
  ASSERT_TRUE(requested.ok()) << requested.status();
  EXPECT_EQ(requested->state, storage::JobState::kRunning);
  EXPECT_EQ(Finished(Scrape(), "cancelled"), 1);
  ASSERT_TRUE(store_
                  ->FinishJob(running, storage::JobState::kCancelled,
                              absl::CancelledError("cancelled"), std::nullopt)
                  .ok());
  t = Scrape();
  EXPECT_EQ(Finished(t, "cancelled"), 2);
  EXPECT_EQ(*t.Value("calib_job_duration_seconds_count", {{"outcome", "cancelled"}}), 1);
  EXPECT_EQ(Calls(t, "request_cancel"), 3);
}

}  // namespace
}  // namespace calib::server
