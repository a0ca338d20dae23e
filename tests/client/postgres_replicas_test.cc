// Two calibd replicas on one PostgreSQL database (issue 11, "Store and replicas"): the
// captures uploaded through A, the job submitted through B; whichever replica runs it is
// killed with SIGKILL, and the other takes it over when its lease expires and finishes
// it: SUCCEEDED once (attempt 2, one result), no job lost. A cancel sent to the replica
// that does not run the job stops it, and WatchJob on that replica follows the progress
// made on the other and sees the end. Runs under scripts/with-postgres.sh (CTest does);
// without CALIB_TEST_POSTGRES_URL it fails saying so.
#include <gtest/gtest.h>

#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "calib/client/client.h"
#include "calib/sim/cell.h"
#include "process_test.h"
#include "support/postgres_test_fixture.h"

namespace calib {
namespace {

using client::Client;

// The lease of the test's replicas: a dead replica's job is taken over after it.
constexpr const char* kLeaseSeconds = "1";

class PostgresReplicasTest : public testing::PostgresTest {
 protected:
  void SetUp() override {
    ASSERT_NO_FATAL_FAILURE(PostgresTest::SetUp());
    for (int r = 0; r < 2; ++r) {
      ASSERT_NO_FATAL_FAILURE(StartReplica(r));
    }
  }
  void TearDown() override {
    if (!HasFailure()) return;
    for (int r = 0; r < 2; ++r) {
      const std::string log = replica_[r].ReadLog();
      std::cerr << "---- replica "
                << "AB"[r] << " log (end) ----\n"
                << log.substr(log.size() > 6000 ? log.size() - 6000 : 0) << "\n";
    }
  }

  void StartReplica(int r) {
    const absl::Status s =
        replica_[r].Start(kCalibd, absl::StrCat(root_.path(), "/data-", r),
                          {"--database-url", url_, "--job-lease-seconds", kLeaseSeconds,
                           "--workers", "1", "--log-level", "info"});
    ASSERT_TRUE(s.ok()) << s;
    absl::StatusOr<Client> c = Client::Connect(replica_[r].address());
    ASSERT_TRUE(c.ok()) << c.status();
    client_[r] = std::make_unique<Client>(*c);
  }

  // A session of `poses` measured apexes of a simulated cell, added through replica A.
  std::string UploadThroughA(int poses) {
    sim::CellOptions options;
    options.num_poses = poses;
    options.seed = 8;
    absl::StatusOr<sim::VirtualCell> cell = sim::SimulateCell(options);
    EXPECT_TRUE(cell.ok()) << cell.status();
    if (!cell.ok()) return "";
    absl::StatusOr<v1::Session> session = client_[0]->CreateSession("rb5-850", "replicas");
    EXPECT_TRUE(session.ok()) << session.status();
    if (!session.ok()) return "";
    for (size_t i = 0; i < cell->poses.size(); ++i) {
      const Eigen::Vector3d& a = cell->poses[i].measured_apex_mm;
      absl::StatusOr<v1::Capture> c =
          client_[0]->AddMeasuredCapture(session->session_id(), static_cast<int>(i),
                                         cell->poses[i].joints_deg, a.x(), a.y(), a.z());
      EXPECT_TRUE(c.ok()) << c.status();
    }
    return session->session_id();
  }

  // A job that runs for seconds (many poses, many k-fold fits), submitted through B.
  std::string SubmitThroughB(const std::string& session, int k_folds) {
    v1::SubmitCalibrationRequest req;
    req.set_session_id(session);
    req.mutable_options()->set_k_folds(k_folds);
    absl::StatusOr<v1::Job> job = client_[1]->SubmitCalibration(req);
    EXPECT_TRUE(job.ok()) << job.status();
    return job.ok() ? job->job_id() : "";
  }

  // Which replica (0 = A, 1 = B) logged the start of attempt `attempt` of `job_id`; -1
  // when none did within 30 s.
  int RunnerOf(const std::string& job_id, int attempt) {
    const std::string line = absl::StrCat("job ", job_id, " QUEUED -> RUNNING (session ");
    const std::string nth = absl::StrCat("attempt ", attempt, ", replica ");
    const absl::Time deadline = absl::Now() + absl::Seconds(30);
    while (absl::Now() < deadline) {
      for (int r = 0; r < 2; ++r) {
        if (!replica_[r].running()) continue;
        const std::string log = replica_[r].ReadLog();
        for (size_t at = log.find(line); at != std::string::npos; at = log.find(line, at + 1)) {
          const size_t eol = log.find('\n', at);
          if (log.substr(at, eol - at).find(nth) != std::string::npos) return r;
        }
      }
      absl::SleepFor(absl::Milliseconds(10));
    }
    return -1;
  }

  // A job of `k_folds` folds on a 120-pose session uploaded through A, submitted through
  // B: its id in *job_id, the replica that runs its first attempt in *runner.
  void StartJobThroughB(int k_folds, std::string* job_id, int* runner) {
    const std::string session = UploadThroughA(120);
    ASSERT_FALSE(session.empty());
    *job_id = SubmitThroughB(session, k_folds);
    ASSERT_FALSE(job_id->empty());
    *runner = RunnerOf(*job_id, 1);
    ASSERT_GE(*runner, 0) << "no replica started the job";
  }

  CalibdProcess replica_[2];
  std::unique_ptr<Client> client_[2];
};

TEST_F(PostgresReplicasTest, AKilledReplicasJobIsFinishedOnceByTheOther) {
  std::string job_id;
  int runner = -1;
  ASSERT_NO_FATAL_FAILURE(StartJobThroughB(40, &job_id, &runner));
  const int other = 1 - runner;
  replica_[runner].Kill9();
  absl::StatusOr<v1::Job> at_kill = client_[other]->GetJob(job_id);
  ASSERT_TRUE(at_kill.ok()) << at_kill.status();
  ASSERT_EQ(at_kill->state(), v1::JOB_STATE_RUNNING)
      << "the job ended before the kill: the test proves nothing; make it longer";

  // The survivor claims it once the dead replica's lease expires, and runs it again.
  EXPECT_EQ(RunnerOf(job_id, 2), other);
  client::WaitOptions wait;
  wait.timeout = absl::Seconds(120);
  absl::StatusOr<v1::Job> done = client_[other]->Wait(job_id, {}, wait);
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
  EXPECT_EQ(done->attempt(), 2);
  EXPECT_TRUE(client_[other]->GetResult(job_id).ok());
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM jobs"), 1) << "one job, not lost, not duplicated";
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM results"), 1) << "finished exactly once";
  EXPECT_NE(replica_[other].ReadLog().find(absl::StrCat("job ", job_id, " taken over")),
            std::string::npos);

  // The killed replica comes back as a new replica: the job stays done.
  ASSERT_NO_FATAL_FAILURE(StartReplica(runner));
  absl::StatusOr<v1::Job> later = client_[runner]->GetJob(job_id);
  ASSERT_TRUE(later.ok()) << later.status();
  EXPECT_EQ(later->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(later->attempt(), 2);
}

TEST_F(PostgresReplicasTest, TheOtherReplicaWatchesAndCancelsTheJob) {
  std::string job_id;
  int runner = -1;
  ASSERT_NO_FATAL_FAILURE(StartJobThroughB(100, &job_id, &runner));
  Client& other = *client_[1 - runner];

  // WatchJob on the replica that does not run the job: the progress it reads from the
  // store, until the end.
  std::vector<v1::JobProgress> seen;
  bool cancel_sent = false;
  absl::Status cancel_status;
  absl::StatusOr<v1::Job> watched = other.Watch(job_id, [&](const v1::JobProgress& p) {
    seen.push_back(p);
    if (!cancel_sent && p.stage().rfind("cross-validating", 0) == 0) {
      cancel_sent = true;  // mid-run: cancel through the same (non-running) replica
      cancel_status = other.CancelJob(job_id).status();
    }
    return true;
  });
  ASSERT_TRUE(watched.ok()) << watched.status();
  ASSERT_TRUE(cancel_sent) << "the watch saw no k-fold progress";
  EXPECT_TRUE(cancel_status.ok()) << cancel_status;
  EXPECT_EQ(watched->state(), v1::JOB_STATE_CANCELLED) << v1::JobState_Name(watched->state());
  EXPECT_EQ(watched->error().code(), static_cast<int>(absl::StatusCode::kCancelled));
  EXPECT_EQ(watched->attempt(), 1);
  // Progress messages of the running job (made on the other replica), then the end.
  int running = 0;
  for (const v1::JobProgress& p : seen) running += p.state() == v1::JOB_STATE_RUNNING;
  EXPECT_GE(running, 2) << "seen " << seen.size() << " messages";
  EXPECT_NE(replica_[runner].ReadLog().find(
                absl::StrCat("job ", job_id, ": cancel requested (seen in the store)")),
            std::string::npos);
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM results"), 0);
}

}  // namespace
}  // namespace calib
