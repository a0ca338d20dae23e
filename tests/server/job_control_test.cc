// In-process tests of calibration job control: what SubmitCalibration refuses up front
// (deadline and k-fold limits), and that a job can be stopped in every phase, the k-fold
// cross-validation included (cancel, deadline, shutdown), with DeleteSession meanwhile;
// and GetJobReport in every job state.
// Hooks (ServerHooks / RunnerHooks) say where the worker is; no test sleeps to find out.
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/base/sync.h"
#include "calib/storage/store.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/server.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace v1 = ::calib::v1;

constexpr absl::Duration kPatience = absl::Seconds(30);

class JobControlTest : public testutil::TestWithTempDir {
 protected:
  static void SetUpTestSuite() { spdlog::set_level(spdlog::level::off); }

  JobControlTest() {
    config_ = LocalServerConfig();
    config_.max_job_deadline_seconds = 3600;
  }
  ~JobControlTest() override {
    if (!release_.HasBeenNotified()) release_.Notify();  // never leave a worker waiting
    server_.reset();                                     // before the hooks' captures go
  }

  // The worker stops in the hook at the start of k-fold fold 1 (in_folds_) until the test
  // lets it go on (release_).
  void HoldTheFirstFold() {
    hooks_.runner.on_fold = [this](const std::string&, int fold) {
      if (fold != 1) return;
      in_folds_.Notify();
      release_.WaitForNotification();
    };
  }

  // HoldTheFirstFold, Start, then a 20-fold job on a 40-pose session (*sid, *job) that the
  // worker now holds at the start of fold 1.
  void StartAJobHeldInTheFolds(std::string* sid, v1::Job* job) {
    HoldTheFirstFold();
    Start();
    *sid = SessionWithPoses(40);
    ASSERT_TRUE(Submit(*sid, 0, 20, job).ok());
    ASSERT_TRUE(in_folds_.WaitForNotificationWithTimeout(kPatience))
        << "the k-fold fits never reported to the runner";
  }

  void Start() {
    std::shared_ptr<grpc::Channel> channel;
    const absl::Status started = testutil::StartLocalServer(config_, hooks_, &server_, &channel);
    ASSERT_TRUE(started.ok()) << started;
    sessions_ = v1::SessionService::NewStub(channel);
    captures_ = v1::CaptureService::NewStub(channel);
    jobs_ = v1::CalibrationService::NewStub(channel);
  }

  // A session with `poses` accepted measured captures of a simulated cell.
  std::string SessionWithPoses(int poses) {
    v1::CreateSessionRequest create;
    create.set_robot_model("rb5-850");
    v1::Session session;
    grpc::ClientContext ctx;
    EXPECT_TRUE(sessions_->CreateSession(&ctx, create, &session).ok());
    testutil::AddSimulatedMeasuredCaptures(*captures_, session.session_id(), poses, 21);
    return session.session_id();
  }

  grpc::Status Submit(const std::string& session_id, double deadline_seconds, int k_folds,
                      v1::Job* job = nullptr) {
    v1::SubmitCalibrationRequest req;
    req.set_session_id(session_id);
    req.set_deadline_seconds(deadline_seconds);
    req.mutable_options()->set_k_folds(k_folds);
    v1::Job ignored;
    grpc::ClientContext ctx;
    return jobs_->SubmitCalibration(&ctx, req, job != nullptr ? job : &ignored);
  }

  template <typename Request, typename Response>
  using Rpc = grpc::Status (v1::CalibrationService::Stub::*)(grpc::ClientContext*, const Request&,
                                                             Response*);
  // GetJob or CancelJob of `job_id`.
  template <typename Request>
  v1::Job Call(Rpc<Request, v1::Job> rpc, const std::string& job_id) {
    Request req;
    req.set_job_id(job_id);
    v1::Job job;
    grpc::ClientContext ctx;
    const grpc::Status st = (jobs_.get()->*rpc)(&ctx, req, &job);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return job;
  }

  // The job once it is done, from its watch stream (the stream is the notification).
  v1::Job WaitDone(const std::string& job_id) {
    grpc::ClientContext ctx;
    ctx.set_deadline(absl::ToChronoTime(absl::Now() + kPatience));
    v1::WatchJobRequest req;
    req.set_job_id(job_id);
    std::unique_ptr<grpc::ClientReader<v1::WatchJobResponse>> stream = jobs_->WatchJob(&ctx, req);
    v1::WatchJobResponse msg;
    while (stream->Read(&msg) && !msg.done()) {
    }
    EXPECT_TRUE(msg.done()) << "job " << job_id
                            << " not done: " << stream->Finish().error_message();
    return msg.job();
  }

  // GetJobReport of `job_id`.
  grpc::Status Report(const std::string& job_id, v1::JobReport* report) {
    v1::GetJobReportRequest req;
    req.set_job_id(job_id);
    grpc::ClientContext ctx;
    return jobs_->GetJobReport(&ctx, req, report);
  }

  ServerConfig config_;
  ServerHooks hooks_;
  base::Notification in_folds_;
  base::Notification release_;
  std::unique_ptr<CalibServer> server_;
  std::unique_ptr<v1::SessionService::Stub> sessions_;
  std::unique_ptr<v1::CaptureService::Stub> captures_;
  std::unique_ptr<v1::CalibrationService::Stub> jobs_;
};

TEST_F(JobControlTest, DeadlineSecondsIsBoundedAtSubmit) {
  Start();
  const std::string sid = SessionWithPoses(12);
  EXPECT_TRUE(Submit(sid, 3600, 0).ok());  // at the limit
  const grpc::Status over = Submit(sid, 3601, 0);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(over.error_message(), HasSubstr("deadline_seconds 3601 exceeds"));
  EXPECT_THAT(over.error_message(), HasSubstr("3600 s (max_job_deadline_seconds)"));
  EXPECT_THAT(Submit(sid, 1e300, 0).error_message(), HasSubstr("deadline_seconds 1e+300"));
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(Submit(sid, bad, 0).error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
  }
  EXPECT_TRUE(Submit(sid, 0, 0).ok());  // 0: the server's default
}

TEST_F(JobControlTest, KFoldsBeyondThePosesAreRefusedAtSubmit) {
  Start();
  const std::string sid = SessionWithPoses(12);  // 11 poses besides the reference
  v1::Job job;
  ASSERT_TRUE(Submit(sid, 0, 11, &job).ok());  // at the limit: one held-out pose a fold
  const grpc::Status over = Submit(sid, 0, 12);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(over.error_message(),
              HasSubstr("k_folds 12 exceeds the 11 non-reference poses of session"));
  EXPECT_THAT(over.error_message(), HasSubstr("12 accepted captures"));
  // Nothing was stored for the refused one; the accepted one runs its folds to the end.
  const v1::Job done = WaitDone(job.job_id());
  EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  EXPECT_EQ(done.result().kfold().folds_size(), 11);
  v1::ListJobsRequest list;
  list.set_session_id(sid);
  v1::ListJobsResponse jobs;
  grpc::ClientContext ctx;
  ASSERT_TRUE(jobs_->ListJobs(&ctx, list, &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 1);
}

grpc::Status DeleteSession(v1::SessionService::Stub& stub, const std::string& session_id) {
  v1::DeleteSessionRequest req;
  req.set_session_id(session_id);
  v1::DeleteSessionResponse resp;
  grpc::ClientContext ctx;
  return stub.DeleteSession(&ctx, req, &resp);
}

using Stub = v1::CalibrationService::Stub;

TEST_F(JobControlTest, CancelDuringTheKFoldsStopsTheJob) {
  std::string sid;
  v1::Job job;
  ASSERT_NO_FATAL_FAILURE(StartAJobHeldInTheFolds(&sid, &job));
  const v1::Job running = Call<v1::GetJobRequest>(&Stub::GetJob, job.job_id());
  EXPECT_EQ(running.state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ(running.progress().stage(), "cross-validating: fold 1 of 20");
  // While the job runs its session cannot be deleted (docs/server.md).
  const grpc::Status busy = DeleteSession(*sessions_, sid);
  EXPECT_EQ(busy.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(busy.error_message(), HasSubstr("CancelJob"));

  EXPECT_EQ(Call<v1::CancelJobRequest>(&Stub::CancelJob, job.job_id()).state(),
            v1::JOB_STATE_RUNNING);
  release_.Notify();
  const v1::Job done = WaitDone(job.job_id());
  EXPECT_EQ(done.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(done.error().code(), static_cast<int>(grpc::StatusCode::CANCELLED));
  EXPECT_FALSE(done.has_result());
  EXPECT_EQ(done.attempt(), 1);
  EXPECT_TRUE(DeleteSession(*sessions_, sid).ok());
}

TEST_F(JobControlTest, TheDeadlineStopsTheKFolds) {
  // Atomic: the test reads it after WaitDone, ordered only through gRPC (which TSan cannot see).
  std::atomic<bool> reached_folds{false};
  hooks_.runner.on_fold = [&](const std::string&, int fold) {
    if (fold != 1) return;
    reached_folds = true;
    absl::SleepFor(absl::Milliseconds(2200));  // wall time past the job's 2 s deadline
  };
  Start();
  const std::string sid = SessionWithPoses(40);
  v1::Job job;
  ASSERT_TRUE(Submit(sid, 2, 20, &job).ok());
  const v1::Job done = WaitDone(job.job_id());
  EXPECT_TRUE(reached_folds.load());
  EXPECT_EQ(done.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(done.error().code(), static_cast<int>(grpc::StatusCode::DEADLINE_EXCEEDED));
  EXPECT_THAT(done.error().message(), HasSubstr("deadline of 2 s"));
}

TEST_F(JobControlTest, AShutdownDuringTheKFoldsRequeuesTheJob) {
  hooks_.on_drain_started = [this] {
    if (!release_.HasBeenNotified()) release_.Notify();
  };
  std::string sid;
  v1::Job job;
  ASSERT_NO_FATAL_FAILURE(StartAJobHeldInTheFolds(&sid, &job));
  server_->Shutdown(0);  // SIGTERM with no grace: running jobs are interrupted at once
  server_.reset();
  // As docs/server.md says: back to QUEUED, to run again after the next start.
  absl::StatusOr<std::unique_ptr<storage::Store>> store =
      storage::Store::Open(config_.data_dir + "/calib.db");
  ASSERT_TRUE(store.ok()) << store.status();
  absl::StatusOr<storage::JobRecord> after = (*store)->GetJob(job.job_id());
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->state, storage::JobState::kQueued) << storage::JobStateName(after->state);
  EXPECT_EQ(after->attempt, 1);
}

// The report of a running or queued job is refused (FAILED_PRECONDITION, saying how to
// wait); a succeeded job's has the result's charts (the correlation heat map too), a
// cancelled or failed job's says what happened and carries no charts; unknown ids are
// NOT_FOUND.
TEST_F(JobControlTest, GetJobReportInEveryJobState) {
  std::string sid;
  v1::Job ok_job, queued, late;
  ASSERT_NO_FATAL_FAILURE(StartAJobHeldInTheFolds(&sid, &ok_job));
  ASSERT_TRUE(Submit(sid, 0, 0, &queued).ok());  // the one worker is busy: stays QUEUED
  v1::JobReport report;
  grpc::Status st = Report(ok_job.job_id(), &report);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("is RUNNING (stage 'cross-validating: fold 1 of 20'"));
  EXPECT_THAT(st.error_message(), HasSubstr("calibctl report " + ok_job.job_id() + " --wait"));
  st = Report(queued.job_id(), &report);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("is QUEUED"));
  EXPECT_EQ(Call<v1::CancelJobRequest>(&Stub::CancelJob, queued.job_id()).state(),
            v1::JOB_STATE_CANCELLED);
  release_.Notify();
  ASSERT_EQ(WaitDone(ok_job.job_id()).state(), v1::JOB_STATE_SUCCEEDED);
  ASSERT_TRUE(Submit(sid, 1e-9, 0, &late).ok());  // over at its first progress report
  ASSERT_EQ(WaitDone(late.job_id()).state(), v1::JOB_STATE_FAILED);

  st = Report(ok_job.job_id(), &report);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(report.job_id(), ok_job.job_id());
  EXPECT_EQ(report.content_type(), "text/html; charset=utf-8");
  EXPECT_EQ(report.file_name(), "report-" + ok_job.job_id() + ".html");
  EXPECT_THAT(report.content(), HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(report.content(), HasSubstr("class=\"verdict "));
  for (const char* chart : {"errors_train", "params_mm", "correlation", "kfold"}) {
    EXPECT_THAT(report.content(), HasSubstr(std::string("data-vega-target=\"chart-") + chart))
        << chart;
  }
  EXPECT_THAT(report.content(), HasSubstr(sid));  // the session is named

  ASSERT_TRUE(Report(queued.job_id(), &report).ok());
  EXPECT_THAT(report.content(), HasSubstr("What happened"));
  EXPECT_THAT(report.content(), HasSubstr("CANCELLED"));
  EXPECT_THAT(report.content(), Not(HasSubstr("data-vega-target")));
  ASSERT_TRUE(Report(late.job_id(), &report).ok());
  EXPECT_THAT(report.content(), HasSubstr("DEADLINE_EXCEEDED"));
  EXPECT_THAT(report.content(), Not(HasSubstr("data-vega-target")));

  EXPECT_EQ(Report("j-404", &report).error_code(), grpc::StatusCode::NOT_FOUND);
  st = Report("", &report);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("job_id"));
}

}  // namespace
}  // namespace calib::server
