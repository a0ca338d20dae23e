// Tests of the JobRunner against a store, without a gRPC server: restart recovery, and
// replicas sharing one store under job leases.
#include "server/job_runner.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/time/clock.h"
#include "calib/base/sync.h"
#include "calib/sim/cell.h"
#include "calib/storage/store.h"
#include "calib/v1/job.pb.h"
#include "gtest/gtest.h"
#include "server/config.h"
#include "server/robot_registry.h"
#include "support/temp_dir.h"
#include "test_util.h"

namespace calib::server {
namespace {

// A store with one rb5-850 session (session_id_) that the tests' jobs are of.
class JobStoreTest : public ::testing::Test {
 protected:
  // Opens store_ at `path` and creates the session in it.
  void OpenStoreWithSession(const std::string& path) {
    store_ = testutil::OpenStore(path);
    ASSERT_NE(store_, nullptr);
    session_id_ = testutil::CreateRb5Session(*store_);
    ASSERT_FALSE(session_id_.empty());
  }

  // A stored job of the session, QUEUED.
  std::string NewJob() {
    storage::JobRecord rec;
    rec.session_id = session_id_;
    calib::v1::SubmitCalibrationRequest req;
    req.set_session_id(session_id_);
    req.SerializeToString(&rec.request_data);
    return testutil::CreateJob(*store_, rec);
  }

  storage::JobRecord Job(const std::string& id) {
    absl::StatusOr<storage::JobRecord> job = store_->GetJob(id);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? *job : storage::JobRecord{};
  }

  calib::testing::TempDir dir_;  // for a store in a file; outlives it
  ServerConfig config_;
  std::unique_ptr<storage::Store> store_;
  std::string session_id_;
};

class JobRunnerRecoveryTest : public JobStoreTest {
 protected:
  void SetUp() override { ASSERT_NO_FATAL_FAILURE(OpenStoreWithSession(":memory:")); }

  // What a restarted server does first: a new runner over the same store recovers.
  absl::StatusOr<int> RecoverInANewRunner() {
    RobotRegistry robots(store_.get());
    JobRunner runner(store_.get(), &robots, config_);
    return runner.Recover();
  }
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

// --- Replicas sharing one store (JobSharing::kLeased) ----------------------------------
//
// Each "replica" is a JobRunner with its own Store handle on one SQLite file, as separate
// calibd processes on one database would be (the claims are the store's, so SQLite's
// serialized writes stand in for PostgreSQL's row locks here; tests/client/
// postgres_replicas_test.cc runs two calibd processes on PostgreSQL).
using storage::JobState;

class LeasedRunnersTest : public JobStoreTest {
 protected:
  void SetUp() override {
    config_.job_lease_seconds = 1;
    config_.workers = 1;
    ASSERT_NO_FATAL_FAILURE(OpenStoreWithSession(DbPath()));
    // A small measured session: 12 apexes of the simulated cell (true arm = Table 3).
    ASSERT_NO_FATAL_FAILURE(
        testutil::StoreSimulatedMeasuredCaptures(*store_, session_id_, 12, /*seed=*/3));
  }

  // The SQLite file that every replica opens a handle on.
  std::string DbPath() const { return dir_.path() + "/db"; }

  // A replica: a runner on its own store handle.
  struct Replica {
    std::unique_ptr<storage::Store> store;
    std::unique_ptr<RobotRegistry> robots;
    std::unique_ptr<JobRunner> runner;
  };
  std::unique_ptr<Replica> NewReplica(RunnerHooks hooks = {}) {
    auto r = std::make_unique<Replica>();
    r->store = testutil::OpenStore(DbPath());
    r->robots = std::make_unique<RobotRegistry>(r->store.get());
    r->runner = std::make_unique<JobRunner>(r->store.get(), r->robots.get(), config_,
                                            std::move(hooks), JobSharing::kLeased);
    return r;
  }

  // Waits (at most 60 s) until job `id` is in a terminal state; returns it.
  storage::JobRecord WaitDone(const std::string& id) {
    const absl::Time deadline = absl::Now() + absl::Seconds(60);
    storage::JobRecord job = Job(id);
    while (!storage::IsTerminal(job.state) && absl::Now() < deadline) {
      absl::SleepFor(absl::Milliseconds(10));
      job = Job(id);
    }
    return job;
  }
};

TEST_F(LeasedRunnersTest, TwoReplicasRunEveryJobOnce) {
  std::unique_ptr<Replica> a = NewReplica();
  std::unique_ptr<Replica> b = NewReplica();
  EXPECT_NE(a->runner->replica_id(), b->runner->replica_id());
  EXPECT_EQ(a->runner->Recover().value_or(-1), 0) << "replicas do not recover at start";
  a->runner->Start();
  b->runner->Start();
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) {
    ids.push_back(NewJob());
    (i % 2 == 0 ? a : b)->runner->Enqueue(ids.back());
  }
  for (const std::string& id : ids) {
    const storage::JobRecord job = WaitDone(id);
    EXPECT_EQ(job.state, JobState::kSucceeded) << id << ": " << job.error_message;
    EXPECT_EQ(job.attempt, 1) << id;
    EXPECT_TRUE(store_->GetResult(id).ok()) << id;
  }
}

TEST_F(LeasedRunnersTest, ADeadReplicasJobIsTakenOverAfterItsLease) {
  // A replica claimed the job, then died (it never renews).
  const std::string id = NewJob();
  ASSERT_TRUE(store_->ClaimJob("dead-replica", 1000).ok());
  ASSERT_EQ(Job(id).state, JobState::kRunning);
  std::unique_ptr<Replica> b = NewReplica();
  b->runner->Start();
  const storage::JobRecord job = WaitDone(id);
  EXPECT_EQ(job.state, JobState::kSucceeded) << job.error_message;
  EXPECT_EQ(job.attempt, 2);
  EXPECT_TRUE(store_->GetResult(id).ok());
}

TEST_F(LeasedRunnersTest, AJobWhoseReplicasKeptDyingFailsAborted) {
  const std::string id = NewJob();
  for (int i = 0; i < config_.max_job_attempts; ++i) {
    // The last dead holder's lease lasts until the next job is claimed too.
    const bool last = i + 1 == config_.max_job_attempts;
    ASSERT_TRUE(store_->ClaimJob("dead-" + std::to_string(i), last ? 500 : 1).ok());
    if (!last) absl::SleepFor(absl::Milliseconds(5));  // past the 1 ms lease
  }
  // A cancelled job whose replica died is not run again either.
  const std::string cancelled = NewJob();
  absl::StatusOr<std::optional<storage::JobRecord>> c = store_->ClaimJob("dead-c", 1);
  ASSERT_TRUE(c.ok() && c->has_value() && (*c)->job_id == cancelled);
  ASSERT_TRUE(store_->RequestCancel(cancelled).ok());
  std::unique_ptr<Replica> b = NewReplica();
  b->runner->Start();
  const storage::JobRecord job = WaitDone(id);
  EXPECT_EQ(job.state, JobState::kFailed);
  EXPECT_EQ(job.error_code, static_cast<int>(absl::StatusCode::kAborted)) << job.error_message;
  EXPECT_EQ(job.attempt, config_.max_job_attempts + 1);
  const storage::JobRecord other = WaitDone(cancelled);
  EXPECT_EQ(other.state, JobState::kCancelled);
  EXPECT_EQ(other.attempt, 2) << "claimed, not run";
}

TEST_F(LeasedRunnersTest, ACancelSentToAnotherReplicaStopsTheJob) {
  base::Notification cancel_seen;
  base::Notification at_first_iteration;
  RunnerHooks hooks;
  // The job waits at its first iteration until replica A registered the cancel, which it
  // can only have read from the store (the CancelJob went to B).
  hooks.on_progress = [&](const std::string&, int iteration) {
    if (iteration != 1) return;
    at_first_iteration.Notify();
    cancel_seen.WaitForNotificationWithTimeout(absl::Seconds(30));
  };
  hooks.on_cancel_seen = [&](const std::string&) { cancel_seen.Notify(); };
  std::unique_ptr<Replica> a = NewReplica(std::move(hooks));
  std::unique_ptr<Replica> b = NewReplica();  // not started: it only answers the cancel
  a->runner->Start();
  const std::string id = NewJob();
  a->runner->Enqueue(id);
  ASSERT_TRUE(at_first_iteration.WaitForNotificationWithTimeout(absl::Seconds(30)));
  ASSERT_EQ(Job(id).state, JobState::kRunning);
  absl::StatusOr<storage::JobRecord> answered = b->runner->Cancel(id);
  ASSERT_TRUE(answered.ok()) << answered.status();
  EXPECT_EQ(answered->state, JobState::kRunning) << "B answers at once; A stops the job";
  const storage::JobRecord job = WaitDone(id);
  EXPECT_TRUE(cancel_seen.HasBeenNotified());
  EXPECT_EQ(job.state, JobState::kCancelled);
  EXPECT_EQ(job.error_code, static_cast<int>(absl::StatusCode::kCancelled));
  EXPECT_EQ(job.attempt, 1);
}

TEST_F(LeasedRunnersTest, AReplicaThatLostItsLeaseStoresNothing) {
  // Replica A cannot reach the database for its renewals (a partition): after a lease
  // without renewal it counts the job as lost and stops it. The job is claimed again (by
  // B, or by A's own next claim: claims still reach the store here) and ends once.
  base::Notification lost;
  RunnerHooks hooks;
  hooks.on_progress = [&](const std::string&, int iteration) {
    if (iteration == 1) lost.WaitForNotificationWithTimeout(absl::Seconds(30));
  };
  hooks.on_lease_lost = [&](const std::string&) { lost.Notify(); };
  hooks.lease_renewal_fault = [](const std::string&) {
    return absl::UnavailableError("test: the database cannot be reached");
  };
  std::unique_ptr<Replica> a = NewReplica(std::move(hooks));
  a->runner->Start();
  const std::string id = NewJob();
  a->runner->Enqueue(id);
  ASSERT_TRUE(lost.WaitForNotificationWithTimeout(absl::Seconds(30)));
  std::unique_ptr<Replica> b = NewReplica();
  b->runner->Start();
  const storage::JobRecord job = WaitDone(id);
  ASSERT_EQ(job.state, JobState::kSucceeded) << job.error_message;
  EXPECT_EQ(job.attempt, 2);
  a->runner->Shutdown(absl::Seconds(10));  // A's worker has stopped, storing nothing
  const storage::JobRecord after = Job(id);
  EXPECT_EQ(after.state, JobState::kSucceeded);
  EXPECT_EQ(after.end_time_ms, job.end_time_ms);
  EXPECT_EQ(after.attempt, 2);
}

TEST_F(LeasedRunnersTest, AShutdownReleasesTheJobToAnotherReplicaAtOnce) {
  base::Notification running;
  JobRunner* runner = nullptr;
  RunnerHooks hooks;
  // At its first iteration the job waits for the shutdown (which interrupts it at once).
  hooks.on_progress = [&](const std::string&, int iteration) {
    if (iteration != 1) return;
    running.Notify();
    const absl::Time deadline = absl::Now() + absl::Seconds(30);
    while (!runner->shutting_down() && absl::Now() < deadline) {
      absl::SleepFor(absl::Milliseconds(1));
    }
  };
  std::unique_ptr<Replica> a = NewReplica(std::move(hooks));
  runner = a->runner.get();
  a->runner->Start();
  const std::string id = NewJob();
  a->runner->Enqueue(id);
  ASSERT_TRUE(running.WaitForNotificationWithTimeout(absl::Seconds(30)));
  a->runner->Shutdown(absl::ZeroDuration());  // interrupted at its next iteration
  storage::JobRecord job = Job(id);
  EXPECT_EQ(job.state, JobState::kQueued);
  EXPECT_EQ(job.attempt, 0) << "a start the replica ended itself is not an attempt";
  std::unique_ptr<Replica> b = NewReplica();
  b->runner->Start();
  job = WaitDone(id);
  EXPECT_EQ(job.state, JobState::kSucceeded) << job.error_message;
  EXPECT_EQ(job.attempt, 1);
}

}  // namespace
}  // namespace calib::server
