// calibd's process-level guarantees, with real calibd processes (posix_spawn, 127.0.0.1,
// a free port, a temporary data directory): one calibd per data directory (the LOCK
// file), and a cancel answered before a kill -9 survives the restart.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "calib/client/client.h"
#include "calib/sim/cell.h"
#include "process_test.h"

namespace calib {
namespace {

using client::Client;

class CalibdProcessTest : public ::testing::Test {
 protected:
  void TearDown() override {
    if (!HasFailure()) return;
    const std::string log = calibd_.ReadLog();
    std::cerr << "---- calibd log (end) ----\n"
              << log.substr(log.size() > 4000 ? log.size() - 4000 : 0) << "\n";
  }

  // Starts calibd_ on data_dir_ and connects client_ to it.
  void Start(const std::vector<std::string>& args = {}) {
    ASSERT_TRUE(calibd_.Start(kCalibd, data_dir_, args).ok());
    absl::StatusOr<Client> c = Client::Connect(calibd_.address());
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::make_unique<Client>(*c);
  }

  TempDir root_;
  const std::string data_dir_ = root_.path() + "/data";
  CalibdProcess calibd_;
  std::unique_ptr<Client> client_;
};

TEST_F(CalibdProcessTest, ASecondCalibdOnTheSameDataDirExits2NamingTheHolder) {
  Start();
  const RunResult second =
      RunProcess(kCalibd, {"--data-dir", data_dir_, "--bind", "127.0.0.1", "--port", "0"}, {}, 30);
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_NE(second.err.find(absl::StrCat("pid ", calibd_.pid())), std::string::npos) << second.err;
  EXPECT_NE(second.err.find(data_dir_), std::string::npos) << second.err;
  EXPECT_EQ(second.out.find("listening"), std::string::npos) << second.out;
  // The first one is unharmed.
  EXPECT_TRUE(client_->ListSessions().ok());

  // kill -9 releases the lock (the kernel drops it with the process): a new calibd starts.
  calibd_.Kill9();
  Start();
  // So does a normal exit.
  absl::StatusOr<int> code = calibd_.Stop();
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 0);
  Start();
}

TEST_F(CalibdProcessTest, ACancelAnsweredBeforeAKill9IsKeptAfterTheRestart) {
  Start({"--workers", "1"});
  // A job that runs for seconds: many poses, many folds.
  sim::CellOptions options;
  options.num_poses = 200;
  options.seed = 8;
  absl::StatusOr<sim::VirtualCell> cell = sim::SimulateCell(options);
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<v1::Session> session = client_->CreateSession("rb5-850", "cancel-crash");
  ASSERT_TRUE(session.ok()) << session.status();
  for (size_t i = 0; i < cell->poses.size(); ++i) {
    const Eigen::Vector3d& a = cell->poses[i].measured_apex_mm;
    ASSERT_TRUE(client_
                    ->AddMeasuredCapture(session->session_id(), static_cast<int>(i),
                                         cell->poses[i].joints_deg, a.x(), a.y(), a.z())
                    .ok());
  }
  v1::SubmitCalibrationRequest req;
  req.set_session_id(session->session_id());
  req.mutable_options()->set_k_folds(100);
  absl::StatusOr<v1::Job> job = client_->SubmitCalibration(req);
  ASSERT_TRUE(job.ok()) << job.status();
  // Wait until it runs (bounded), then cancel it and kill calibd at once.
  const absl::Time deadline = absl::Now() + absl::Seconds(60);
  while (job->state() == v1::JOB_STATE_QUEUED && absl::Now() < deadline) {
    absl::SleepFor(absl::Milliseconds(20));
    job = client_->GetJob(job->job_id());
    ASSERT_TRUE(job.ok()) << job.status();
  }
  ASSERT_EQ(job->state(), v1::JOB_STATE_RUNNING);
  absl::StatusOr<v1::Job> cancelled = client_->CancelJob(job->job_id());
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  calibd_.Kill9();
  // The runner may have stopped the job before the kill (CANCELLED already): fine, but
  // the interesting case, and the usual one, is a job still RUNNING in the store.
  RecordProperty("running_at_kill", cancelled->state() == v1::JOB_STATE_RUNNING ? "yes" : "no");

  Start({"--workers", "1"});
  // Recovery happens before calibd listens: the job is over, not re-run.
  absl::StatusOr<v1::Job> after = client_->GetJob(job->job_id());
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->state(), v1::JOB_STATE_CANCELLED) << v1::JobState_Name(after->state());
  EXPECT_EQ(after->attempt(), 1);
  EXPECT_EQ(after->error().code(), static_cast<int>(absl::StatusCode::kCancelled));
}

}  // namespace
}  // namespace calib
