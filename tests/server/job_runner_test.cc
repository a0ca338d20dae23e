// Tests of the JobRunner against a store, without a gRPC server: restart recovery.
#include "server/job_runner.h"

#include <memory>
#include <string>

#include "calib/storage/store.h"
#include "calib/v1/job.pb.h"
#include "gtest/gtest.h"
#include "server/config.h"
#include "server/robot_registry.h"

namespace calib::server {
namespace {

class JobRunnerRecoveryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::unique_ptr<storage::Store>> store = storage::Store::Open(":memory:");
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
    storage::SessionRecord session;
    session.robot_model = "rb5-850";
    session.joint_count = 6;
    absl::StatusOr<storage::SessionRecord> s = store_->CreateSession(session);
    ASSERT_TRUE(s.ok()) << s.status();
    session_id_ = s->session_id;
  }

  // A stored job, QUEUED.
  std::string NewJob() {
    storage::JobRecord rec;
    rec.session_id = session_id_;
    calib::v1::SubmitCalibrationRequest req;
    req.set_session_id(session_id_);
    req.SerializeToString(&rec.request_data);
    absl::StatusOr<storage::JobRecord> job = store_->CreateJob(rec);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? job->job_id : "";
  }

  // What a restarted server does first: a new runner over the same store recovers.
  absl::StatusOr<int> RecoverInANewRunner() {
    RobotRegistry robots(store_.get());
    JobRunner runner(store_.get(), &robots, config_);
    return runner.Recover();
  }

  storage::JobRecord Job(const std::string& id) {
    absl::StatusOr<storage::JobRecord> job = store_->GetJob(id);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? *job : storage::JobRecord{};
  }

  ServerConfig config_;
  std::unique_ptr<storage::Store> store_;
  std::string session_id_;
};

TEST_F(JobRunnerRecoveryTest, ARunningJobWithACancelRequestEndsCancelled) {
  // CancelJob answered for a RUNNING job, then the server died before the job stopped.
  const std::string id = NewJob();
  ASSERT_TRUE(store_->StartJob(id).ok());
  absl::StatusOr<storage::JobRecord> cancelled = store_->RequestCancel(id);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  ASSERT_EQ(cancelled->state, storage::JobState::kRunning);
  ASSERT_TRUE(cancelled->cancel_requested);

  absl::StatusOr<int> queued = RecoverInANewRunner();
  ASSERT_TRUE(queued.ok()) << queued.status();
  EXPECT_EQ(*queued, 0);
  const storage::JobRecord job = Job(id);
  EXPECT_EQ(job.state, storage::JobState::kCancelled);
  EXPECT_EQ(job.error_code, static_cast<int>(absl::StatusCode::kCancelled));
  EXPECT_EQ(job.attempt, 1);  // not started again
}

TEST_F(JobRunnerRecoveryTest, AQueuedJobWithACancelRequestEndsCancelled) {
  // A job re-queued (e.g. by a shutdown) after its cancel was requested.
  const std::string id = NewJob();
  ASSERT_TRUE(store_->StartJob(id).ok());
  ASSERT_TRUE(store_->RequestCancel(id).ok());
  ASSERT_TRUE(store_->RequeueJob(id, "test").ok());
  ASSERT_EQ(Job(id).state, storage::JobState::kQueued);

  absl::StatusOr<int> queued = RecoverInANewRunner();
  ASSERT_TRUE(queued.ok()) << queued.status();
  EXPECT_EQ(*queued, 0);
  EXPECT_EQ(Job(id).state, storage::JobState::kCancelled);
}

TEST_F(JobRunnerRecoveryTest, JobsWithoutACancelRequestAreQueuedAgain) {
  const std::string running = NewJob();
  ASSERT_TRUE(store_->StartJob(running).ok());
  const std::string queued = NewJob();
  const std::string exhausted = NewJob();
  for (int i = 0; i < config_.max_job_attempts; ++i) {
    ASSERT_TRUE(store_->StartJob(exhausted).ok());
    if (i + 1 < config_.max_job_attempts) {
      ASSERT_TRUE(store_->RequeueJob(exhausted, "t").ok());
    }
  }

  absl::StatusOr<int> n = RecoverInANewRunner();
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_EQ(*n, 2);
  EXPECT_EQ(Job(running).state, storage::JobState::kQueued);
  EXPECT_EQ(Job(queued).state, storage::JobState::kQueued);
  EXPECT_EQ(Job(exhausted).state, storage::JobState::kFailed);
  EXPECT_EQ(Job(exhausted).error_code, static_cast<int>(absl::StatusCode::kAborted));
}

}  // namespace
}  // namespace calib::server
