#include "server/job_runner.h"

#include <spdlog/spdlog.h>

#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "calib/base/status_macros.h"
#include "calib/base/sync.h"
#include "calib/base/text.h"
#include "calib/calibration/calibrate.h"
#include "calib/v1/job.pb.h"
#include "server/convert.h"

namespace calib::server {
namespace {

// A message (a job's error, an exception) as one log line: control characters escaped,
// cut at 512 bytes. It may quote what a client sent (a parameter name, a display name).
std::string Escaped(absl::string_view message) { return base::QuoteForMessage(message, 512); }

}  // namespace

JobRunner::JobRunner(storage::Store* store, const RobotRegistry* robots, const ServerConfig& config,
                     RunnerHooks hooks)
    : store_(store), robots_(robots), config_(config), hooks_(std::move(hooks)) {}

JobRunner::~JobRunner() { Shutdown(absl::ZeroDuration()); }

void JobRunner::Bump() {
  std::lock_guard<std::mutex> lock(mu_);
  ++version_;
  change_cv_.notify_all();
}

uint64_t JobRunner::version() {
  std::lock_guard<std::mutex> lock(mu_);
  return version_;
}

uint64_t JobRunner::WaitForChange(uint64_t seen, absl::Duration timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  const absl::Time deadline = absl::Now() + timeout;
  while (version_ == seen && !stopping_) {
    if (base::WaitUntil(change_cv_, lock, deadline)) break;
  }
  return version_;
}

bool JobRunner::shutting_down() {
  std::lock_guard<std::mutex> lock(mu_);
  return stopping_;
}

absl::StatusOr<bool> JobRunner::RecoverOne(const storage::JobRecord& j) {
  const char* const from = storage::JobStateName(j.state);
  if (j.cancel_requested) {
    // CancelJob answered before the server stopped: the cancel stands.
    RETURN_IF_ERROR(store_->FinishJob(
        j.job_id, storage::JobState::kCancelled,
        absl::CancelledError("cancelled by CancelJob (the server restarted before the job "
                             "stopped)"),
        std::nullopt));
    spdlog::info("job {} {} -> CANCELLED (cancel requested before the restart)", j.job_id, from);
    return false;
  }
  if (j.state == storage::JobState::kQueued) {
    spdlog::info("job {} QUEUED (picked up after a restart)", j.job_id);
    return true;
  }
  if (j.attempt >= config_.max_job_attempts) {
    const absl::Status err = absl::AbortedError(absl::StrFormat(
        "the server stopped while the job was running, %d time(s) (max_job_attempts "
        "%d): submit it again; if it keeps failing, check the server log",
        j.attempt, config_.max_job_attempts));
    RETURN_IF_ERROR(store_->FinishJob(j.job_id, storage::JobState::kFailed, err, std::nullopt));
    spdlog::warn("job {} RUNNING -> FAILED (interrupted {} times)", j.job_id, j.attempt);
    return false;
  }
  RETURN_IF_ERROR(store_->RequeueJob(j.job_id, "re-queued after a server restart"));
  spdlog::info("job {} RUNNING -> QUEUED (interrupted by a restart, attempt {})", j.job_id,
               j.attempt);
  return true;
}

absl::StatusOr<int> JobRunner::Recover() {
  ASSIGN_OR_RETURN(
      const std::vector<storage::JobRecord> jobs,
      store_->ListJobsInState({storage::JobState::kQueued, storage::JobState::kRunning}));
  int requeued = 0;
  for (const storage::JobRecord& j : jobs) {
    ASSIGN_OR_RETURN(const bool queue, RecoverOne(j));
    if (!queue) continue;
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(j.job_id);
    ++requeued;
  }
  return requeued;
}

void JobRunner::Start() {
  for (int i = 0; i < config_.workers; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

void JobRunner::Enqueue(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(job_id);
    work_cv_.notify_one();
  }
  Bump();
}

absl::StatusOr<storage::JobRecord> JobRunner::Cancel(const std::string& job_id) {
  ASSIGN_OR_RETURN(storage::JobRecord job, store_->RequestCancel(job_id));
  if (job.state == storage::JobState::kRunning) {
    std::lock_guard<std::mutex> lock(mu_);
    cancel_.insert(job_id);
  } else if (job.state == storage::JobState::kCancelled) {
    spdlog::info("job {} QUEUED -> CANCELLED", job_id);
  }
  Bump();
  return job;
}

void JobRunner::Shutdown(absl::Duration grace) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    stopping_ = true;
    work_cv_.notify_all();
    change_cv_.notify_all();
    const absl::Time deadline = absl::Now() + grace;
    while (running_ > 0 && absl::Now() < deadline) {
      base::WaitUntil(work_cv_, lock, deadline);
    }
    if (running_ > 0) interrupt_ = true;
  }
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

void JobRunner::WorkerLoop() {
  while (true) {
    std::string job_id;
    {
      std::unique_lock<std::mutex> lock(mu_);
      while (queue_.empty() && !stopping_) work_cv_.wait(lock);
      if (stopping_) return;
      job_id = queue_.front();
      queue_.pop_front();
      ++running_;
    }
    try {
      RunJob(job_id);
    } catch (const std::exception& e) {
      // No library should throw; if one does, the job fails instead of the server.
      (void)store_->FinishJob(job_id, storage::JobState::kFailed,
                              absl::InternalError(absl::StrCat("job crashed: ", e.what())),
                              std::nullopt);
      spdlog::error("job {} RUNNING -> FAILED (exception: {})", job_id, Escaped(e.what()));
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      --running_;
      cancel_.erase(job_id);
      work_cv_.notify_all();
    }
    Bump();
  }
}

void JobRunner::RunJob(const std::string& job_id) {
  absl::StatusOr<storage::JobRecord> job = store_->StartJob(job_id);
  if (!job.ok()) {
    // Cancelled (or deleted) while queued: nothing to do.
    spdlog::debug("job {} not started: {}", job_id, Escaped(job.status().ToString()));
    return;
  }
  const absl::Time started = absl::Now();
  spdlog::info("job {} QUEUED -> RUNNING (session {}, attempt {})", job_id, job->session_id,
               job->attempt);
  Bump();

  auto fail = [&](storage::JobState state, const absl::Status& error) {
    absl::StatusOr<storage::JobRecord> f = store_->FinishJob(job_id, state, error, std::nullopt);
    if (!f.ok()) {
      spdlog::error("job {}: cannot record its end: {}", job_id, Escaped(f.status().ToString()));
      return;
    }
    spdlog::info("job {} RUNNING -> {} ({}: {}) after {:.2f} s", job_id,
                 storage::JobStateName(state), absl::StatusCodeToString(error.code()),
                 Escaped(error.message()), absl::ToDoubleSeconds(absl::Now() - started));
  };

  calib::v1::SubmitCalibrationRequest request;
  if (!request.ParseFromString(job->request_data)) {
    fail(storage::JobState::kFailed, absl::DataLossError("stored job request is corrupt"));
    return;
  }
  absl::StatusOr<calibration::CalibrationOptions> options = OptionsFromProto(request);
  if (!options.ok()) {
    fail(storage::JobState::kFailed, options.status());
    return;
  }
  absl::StatusOr<storage::SessionRecord> session = store_->GetSession(job->session_id);
  if (!session.ok()) {
    fail(storage::JobState::kFailed, session.status());
    return;
  }
  absl::StatusOr<RegisteredModel> model = robots_->Get(session->robot_model);
  if (!model.ok()) {
    fail(storage::JobState::kFailed, model.status());
    return;
  }
  (void)store_->UpdateJobProgress(job_id, 0, options->max_iterations, 0, "loading captures");
  absl::StatusOr<std::vector<storage::CaptureRecord>> captures =
      store_->ListAcceptedCaptures(job->session_id);
  if (!captures.ok()) {
    fail(storage::JobState::kFailed, captures.status());
    return;
  }
  std::vector<calibration::Observation> observations;
  observations.reserve(captures->size());
  for (const storage::CaptureRecord& c : *captures) {
    calibration::Observation o;
    o.pose_id = c.pose_id;
    o.joints_deg = c.joints_deg;
    o.apex_mm = Eigen::Vector3d(c.apex_mm[0], c.apex_mm[1], c.apex_mm[2]);
    observations.push_back(std::move(o));
  }

  const double limit_s =
      request.deadline_seconds() > 0 ? request.deadline_seconds() : config_.job_timeout_seconds;
  const absl::Time deadline = started + absl::Seconds(limit_s);
  StopReason stop = StopReason::kNone;
  auto should_stop = [&]() {
    std::lock_guard<std::mutex> lock(mu_);
    if (cancel_.count(job_id) > 0) {
      stop = StopReason::kCancel;
    } else if (interrupt_) {
      stop = StopReason::kShutdown;
    } else if (absl::Now() > deadline) {
      stop = StopReason::kDeadline;
    }
    return stop != StopReason::kNone;
  };
  const int max_iterations = options->max_iterations;
  calibration::IterationRecord main_fit;  // the main fit's last iteration
  // Every iteration of every phase checks the stop conditions; the progress (iteration,
  // RMS) is the main fit's, the stage names the k-fold fold being fitted.
  auto progress = [&](const calibration::IterationRecord& it) {
    if (it.fold == 0) {
      main_fit = it;
      (void)store_->UpdateJobProgress(job_id, it.iteration, max_iterations, it.rms_mm,
                                      "identifying");
      Bump();
      if (hooks_.on_progress) hooks_.on_progress(job_id, it.iteration);
    } else if (it.iteration == 0) {
      (void)store_->UpdateJobProgress(
          job_id, main_fit.iteration, max_iterations, main_fit.rms_mm,
          absl::StrFormat("cross-validating: fold %d of %d", it.fold, options->k_folds));
      Bump();
      if (hooks_.on_fold) hooks_.on_fold(job_id, it.fold);
    }
    return !should_stop();
  };
  absl::StatusOr<calibration::CalibrationResult> result;
  if (should_stop()) {
    result = absl::CancelledError("stopped before the solver started");
  } else {
    (void)store_->UpdateJobProgress(job_id, 0, max_iterations, 0, "identifying");
    Bump();
    result = calibration::Calibrate(model->model, observations, *options, progress);
  }

  if (!result.ok()) {
    if (absl::IsCancelled(result.status()) || stop != StopReason::kNone) {
      switch (stop) {
        case StopReason::kShutdown:
          if (absl::Status s = store_->RequeueJob(job_id, "interrupted by a server shutdown");
              s.ok()) {
            spdlog::info(
                "job {} RUNNING -> QUEUED (server shutting down; runs again after "
                "the next start)",
                job_id);
          } else {
            spdlog::error("job {}: cannot re-queue: {}", job_id, Escaped(s.ToString()));
          }
          return;
        case StopReason::kDeadline:
          fail(storage::JobState::kFailed,
               absl::DeadlineExceededError(absl::StrFormat(
                   "the job ran longer than its deadline of %g s and was stopped: raise "
                   "deadline_seconds, reduce max_iterations or use fewer poses",
                   limit_s)));
          return;
        case StopReason::kCancel:
        case StopReason::kNone:
          fail(storage::JobState::kCancelled, absl::CancelledError("cancelled by CancelJob"));
          return;
      }
    }
    fail(storage::JobState::kFailed, result.status());
    return;
  }

  calib::v1::CalibrationResult proto;
  ResultToProto(*result, &proto);
  storage::ResultRecord rec;
  rec.job_id = job_id;
  if (!proto.SerializeToString(&rec.result_data)) {
    fail(storage::JobState::kFailed, absl::InternalError("cannot serialize the result"));
    return;
  }
  absl::StatusOr<storage::JobRecord> done =
      store_->FinishJob(job_id, storage::JobState::kSucceeded, absl::OkStatus(), rec);
  if (!done.ok()) {
    spdlog::error("job {}: cannot store its result: {}", job_id, Escaped(done.status().ToString()));
    fail(storage::JobState::kFailed, done.status());
    return;
  }
  spdlog::info(
      "job {} RUNNING -> SUCCEEDED after {:.2f} s ({} iterations, train rms {:.4f} -> {:.4f} "
      "mm, test rms {:.4f} -> {:.4f} mm)",
      job_id, absl::ToDoubleSeconds(absl::Now() - started), result->iterations,
      result->stats.train_before.rms_mm, result->stats.train_after.rms_mm,
      result->stats.test_before.rms_mm, result->stats.test_after.rms_mm);
}

}  // namespace calib::server
