#include "server/job_runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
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
#include "calib/v1/capture.pb.h"
#include "calib/v1/job.pb.h"
#include "server/convert.h"

namespace calib::server {
namespace {

// A message (a job's error, an exception) as one log line: control characters escaped,
// cut at 512 bytes. It may quote what a client sent (a parameter name, a display name).
std::string Escaped(absl::string_view message) { return base::QuoteForMessage(message, 512); }

// kLeased: the shortest time between two progress writes of one job at the same stage.
constexpr absl::Duration kLeasedProgressPeriod = absl::Milliseconds(200);

// The jig orientation of a capture from a scan (its stored feature result's axes), none
// for a measured apex or a feature result without axes (the pose model then refuses the
// job, naming the pose).
std::optional<Eigen::Matrix3d> JigOrientation(const storage::CaptureRecord& c) {
  if (c.feature_data.empty()) return std::nullopt;
  calib::v1::FeatureResult f;
  if (!f.ParseFromString(c.feature_data) || !f.has_axis_x() || !f.has_axis_y() || !f.has_axis_z()) {
    return std::nullopt;
  }
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(f.axis_x().x(), f.axis_x().y(), f.axis_x().z());
  r.col(1) = Eigen::Vector3d(f.axis_y().x(), f.axis_y().y(), f.axis_y().z());
  r.col(2) = Eigen::Vector3d(f.axis_z().x(), f.axis_z().y(), f.axis_z().z());
  return r;
}

}  // namespace

JobRunner::JobRunner(storage::Store* store, const RobotRegistry* robots, const ServerConfig& config,
                     RunnerHooks hooks, JobSharing sharing)
    : store_(store),
      robots_(robots),
      config_(config),
      hooks_(std::move(hooks)),
      sharing_(sharing),
      replica_id_(sharing == JobSharing::kLeased ? MakeReplicaId() : std::string()) {
  if (!leased()) return;
  JobLeaseKeeper::Events events;
  events.on_cancel_requested = [this](const std::string& job_id) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (running_ids_.count(job_id) == 0 || !cancel_.insert(job_id).second) return;
    }
    spdlog::info("job {}: cancel requested (seen in the store)", job_id);
    if (hooks_.on_cancel_seen) hooks_.on_cancel_seen(job_id);
  };
  events.on_lost = [this](const std::string& job_id, const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (running_ids_.count(job_id) == 0) return;
      lost_.insert(job_id);
    }
    spdlog::warn("job {}: lease lost ({}); stopping it without storing anything", job_id,
                 Escaped(why));
    if (hooks_.on_lease_lost) hooks_.on_lease_lost(job_id);
  };
  events.renewal_fault = hooks_.lease_renewal_fault;
  lease_keeper_ = std::make_unique<JobLeaseKeeper>(
      store_, replica_id_, absl::Seconds(config_.job_lease_seconds), std::move(events));
}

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
  // Replicas recover each other's jobs by claiming them when their lease expires.
  if (leased()) return 0;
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
  if (leased()) {
    spdlog::info(
        "job runner: replica {} (jobs shared with the calibd replicas on this database; lease "
        "{:g} s, renewed every {:.2f} s)",
        replica_id_, config_.job_lease_seconds, absl::ToDoubleSeconds(lease_keeper_->period()));
    lease_keeper_->Start();
  }
  for (int i = 0; i < config_.workers; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

void JobRunner::Enqueue(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (leased()) {
      ++wakeups_;  // the job is in the store: a worker claims it (or another replica does)
    } else {
      queue_.push_back(job_id);
    }
    work_cv_.notify_one();
  }
  Bump();
}

absl::StatusOr<storage::JobRecord> JobRunner::Cancel(const std::string& job_id) {
  ASSIGN_OR_RETURN(storage::JobRecord job, store_->RequestCancel(job_id));
  if (job.state == storage::JobState::kRunning) {
    // Running here: stops at its next iteration. On another replica (kLeased): that one
    // reads the stored request at its next lease renewal.
    bool local = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      local = running_ids_.count(job_id) > 0 && cancel_.insert(job_id).second;
    }
    if (local && hooks_.on_cancel_seen) hooks_.on_cancel_seen(job_id);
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
  if (lease_keeper_ != nullptr) lease_keeper_->Stop();
}

void JobRunner::WorkerLoop() {
  if (leased()) {
    while (ClaimAndRun()) {
    }
    return;
  }
  while (true) {
    std::string job_id;
    {
      std::unique_lock<std::mutex> lock(mu_);
      while (queue_.empty() && !stopping_) work_cv_.wait(lock);
      if (stopping_) return;
      job_id = queue_.front();
      queue_.pop_front();
      ++running_;
      running_ids_.insert(job_id);
    }
    absl::StatusOr<storage::JobRecord> job = store_->StartJob(job_id);
    if (job.ok()) {
      RunJob(*job);
    } else {
      // Cancelled (or deleted) while queued: nothing to do.
      spdlog::debug("job {} not started: {}", job_id, Escaped(job.status().ToString()));
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      --running_;
      running_ids_.erase(job_id);
      cancel_.erase(job_id);
      work_cv_.notify_all();
    }
    Bump();
  }
}

bool JobRunner::ClaimAndRun() {
  const absl::Duration poll =
      std::min(absl::Seconds(config_.job_lease_seconds) / 3, absl::Seconds(1));
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return false;
    if (wakeups_ > 0) --wakeups_;
  }
  const int64_t lease_ms = static_cast<int64_t>(config_.job_lease_seconds * 1000);
  absl::StatusOr<std::optional<storage::JobRecord>> claimed =
      store_->ClaimJob(replica_id_, lease_ms);
  if (!claimed.ok()) {
    spdlog::warn("job runner: cannot claim jobs: {} (retrying in {:.1f} s)",
                 Escaped(claimed.status().ToString()), absl::ToDoubleSeconds(poll));
  }
  if (!claimed.ok() || !claimed->has_value()) {
    std::unique_lock<std::mutex> lock(mu_);
    const absl::Time until = absl::Now() + poll;
    while (!stopping_ && wakeups_ == 0 && !base::WaitUntil(work_cv_, lock, until)) {
    }
    return !stopping_;
  }
  const storage::JobRecord job = **std::move(claimed);
  lease_keeper_->Hold(job.job_id);
  bool stop_now;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_now = stopping_;
    ++running_;
    running_ids_.insert(job.job_id);
  }
  const char* const from = job.attempt > 1 ? "taken over" : "claimed";
  if (stop_now) {
    // Shutting down since the claim: give it back at once.
    (void)PutBack(job.job_id, "released: the replica that claimed it is shutting down");
  } else if (job.cancel_requested) {
    // Its cancel was stored while the replica that ran it was dying.
    (void)Finish(job.job_id, storage::JobState::kCancelled,
                 absl::CancelledError("cancelled by CancelJob (the replica running the job "
                                      "stopped before the job did)"),
                 std::nullopt);
    spdlog::info("job {} {} -> CANCELLED (cancel requested before its replica stopped)", job.job_id,
                 from);
  } else if (job.attempt > config_.max_job_attempts) {
    const absl::Status err = absl::AbortedError(absl::StrFormat(
        "the replica running the job stopped under it %d time(s) (max_job_attempts %d): "
        "submit it again; if it keeps failing, check the server logs",
        job.attempt - 1, config_.max_job_attempts));
    (void)Finish(job.job_id, storage::JobState::kFailed, err, std::nullopt);
    spdlog::warn("job {} {} -> FAILED (interrupted {} times)", job.job_id, from, job.attempt - 1);
  } else {
    if (job.attempt > 1) {
      spdlog::info("job {} taken over by replica {} (attempt {}: its previous run stopped)",
                   job.job_id, replica_id_, job.attempt);
    }
    RunJob(job);
  }
  lease_keeper_->Drop(job.job_id);
  {
    std::lock_guard<std::mutex> lock(mu_);
    --running_;
    running_ids_.erase(job.job_id);
    cancel_.erase(job.job_id);
    lost_.erase(job.job_id);
    work_cv_.notify_all();
  }
  Bump();
  return true;
}

absl::StatusOr<storage::JobRecord> JobRunner::Finish(
    const std::string& job_id, storage::JobState state, const absl::Status& error,
    const std::optional<storage::ResultRecord>& result) {
  if (leased()) return store_->FinishClaimedJob(job_id, replica_id_, state, error, result);
  return store_->FinishJob(job_id, state, error, result);
}

absl::Status JobRunner::PutBack(const std::string& job_id, const std::string& stage) {
  if (leased()) return store_->ReleaseJob(job_id, replica_id_, stage);
  return store_->RequeueJob(job_id, stage);
}

void JobRunner::RunJob(const storage::JobRecord& started) {
  const std::string& job_id = started.job_id;
  try {
    RunJobOrThrow(started);
  } catch (const std::exception& e) {
    // No library should throw; if one does, the job fails instead of the server.
    (void)Finish(job_id, storage::JobState::kFailed,
                 absl::InternalError(absl::StrCat("job crashed: ", e.what())), std::nullopt);
    spdlog::error("job {} RUNNING -> FAILED (exception: {})", job_id, Escaped(e.what()));
  }
}

void JobRunner::RunJobOrThrow(const storage::JobRecord& record) {
  const std::string& job_id = record.job_id;
  const storage::JobRecord* const job = &record;
  const absl::Time started = absl::Now();
  spdlog::info("job {} QUEUED -> RUNNING (session {}, attempt {}{}{})", job_id, job->session_id,
               job->attempt, leased() ? ", replica " : "", replica_id_);
  Bump();

  auto fail = [&](storage::JobState state, const absl::Status& error) {
    absl::StatusOr<storage::JobRecord> f = Finish(job_id, state, error, std::nullopt);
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
  // kExclusive: every progress change is written (WatchJob reads the store). kLeased: at
  // most every kLeasedProgressPeriod per job (the first and stage changes at once), so
  // replicas polling the store see it without a write per solver iteration.
  absl::Time last_write = absl::InfinitePast();
  std::string last_stage;
  auto write_progress = [&](int iteration, int max_iter, double rms_mm, const std::string& stage) {
    const absl::Time now = absl::Now();
    if (leased() && stage == last_stage && now - last_write < kLeasedProgressPeriod) return;
    last_write = now;
    last_stage = stage;
    (void)store_->UpdateJobProgress(job_id, iteration, max_iter, rms_mm, stage);
  };
  write_progress(0, options->max_iterations, 0, "loading captures");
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
    o.orientation = JigOrientation(c);
    observations.push_back(std::move(o));
    // A measured capture's other markers: one observation each, at the same joints.
    for (const storage::MarkerPointRecord& m : c.markers) {
      calibration::Observation mo;
      mo.pose_id = c.pose_id;
      mo.joints_deg = c.joints_deg;
      mo.marker = m.marker;
      mo.apex_mm = Eigen::Vector3d(m.position_mm[0], m.position_mm[1], m.position_mm[2]);
      observations.push_back(std::move(mo));
    }
  }

  const double limit_s =
      request.deadline_seconds() > 0 ? request.deadline_seconds() : config_.job_timeout_seconds;
  const absl::Time deadline = started + absl::Seconds(limit_s);
  StopReason stop = StopReason::kNone;
  auto should_stop = [&]() {
    std::lock_guard<std::mutex> lock(mu_);
    if (lost_.count(job_id) > 0) {
      stop = StopReason::kLost;
    } else if (cancel_.count(job_id) > 0) {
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
      write_progress(it.iteration, max_iterations, it.rms_mm, "identifying");
      Bump();
      if (hooks_.on_progress) hooks_.on_progress(job_id, it.iteration);
    } else if (it.iteration == 0) {
      write_progress(main_fit.iteration, max_iterations, main_fit.rms_mm,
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
    write_progress(0, max_iterations, 0, "identifying");
    Bump();
    result = calibration::Calibrate(model->model, observations, *options, progress);
  }

  if (!result.ok()) {
    if (absl::IsCancelled(result.status()) || stop != StopReason::kNone) {
      switch (stop) {
        case StopReason::kLost:
          // Another replica holds it now (or may): its end is that replica's to store.
          spdlog::warn("job {}: stopped after {:.2f} s, nothing stored (its lease was lost)",
                       job_id, absl::ToDoubleSeconds(absl::Now() - started));
          return;
        case StopReason::kShutdown:
          if (absl::Status s = PutBack(job_id, "interrupted by a server shutdown"); s.ok()) {
            spdlog::info("job {} RUNNING -> QUEUED (server shutting down; {})", job_id,
                         leased() ? "released: another replica claims it now"
                                  : "runs again after the next start");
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
      Finish(job_id, storage::JobState::kSucceeded, absl::OkStatus(), rec);
  if (!done.ok() && leased() && absl::IsFailedPrecondition(done.status())) {
    spdlog::warn("job {}: result not stored, the job is not this replica's any more: {}", job_id,
                 Escaped(done.status().ToString()));
    return;
  }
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
