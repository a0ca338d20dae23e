// The calibration job runner: a fixed pool of worker threads taking QUEUED jobs from the
// store, running calib::calibration::Calibrate with progress written back to the store,
// and honouring cancellation, per-job deadlines and server shutdown in every phase of the
// job (the main fit and each k-fold fold: the checks run at every solver iteration).
//
// Restart semantics (Recover(), called once before Start()):
//   - QUEUED jobs are queued again, oldest first;
//   - RUNNING jobs were interrupted (crash, kill -9): re-queued when they have been started
//     fewer than max_job_attempts times, otherwise FAILED with ABORTED. No job stays
//     RUNNING across a restart;
//   - a QUEUED or RUNNING job whose cancel was requested (CancelJob answered, then the
//     server died before the job stopped) ends CANCELLED: it is not run again.
// Shutdown(grace): no new job starts; running jobs get `grace` to finish, then they are
// interrupted and put back to QUEUED (they run again after the next start).
#ifndef CALIB_SERVER_JOB_RUNNER_H_
#define CALIB_SERVER_JOB_RUNNER_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "calib/storage/store.h"
#include "server/config.h"
#include "server/robot_registry.h"

namespace calib::server {

// Test hooks (empty in production).
struct RunnerHooks {
  // Called on the worker thread at every solver iteration of the main fit, before the stop
  // checks.
  std::function<void(const std::string& job_id, int iteration)> on_progress;
  // Called on the worker thread when k-fold fold `fold` (1..k_folds) starts its fit, before
  // the stop checks (which run at every iteration of every fold too).
  std::function<void(const std::string& job_id, int fold)> on_fold;
};

class JobRunner {
 public:
  JobRunner(storage::Store* store, const RobotRegistry* robots, const ServerConfig& config,
            RunnerHooks hooks = {});
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  // Restart recovery (see above). Returns the number of jobs queued again. Errors: the
  // store's (the recovery stops at the first job it cannot record).
  absl::StatusOr<int> Recover();
  void Start();
  // Queues a job already stored as QUEUED.
  void Enqueue(const std::string& job_id);
  // CancelJob: a queued job ends CANCELLED at once, a running one at its next iteration.
  absl::StatusOr<storage::JobRecord> Cancel(const std::string& job_id);

  // A counter bumped on every job change (progress, transition). WaitForChange blocks
  // until it differs from `seen` or `timeout` passes, and returns the current value.
  uint64_t version();
  uint64_t WaitForChange(uint64_t seen, absl::Duration timeout);

  // Stops the workers (see above). Idempotent.
  void Shutdown(absl::Duration grace);
  bool shutting_down();

 private:
  enum class StopReason { kNone, kCancel, kDeadline, kShutdown };
  // Recovery of one QUEUED/RUNNING job: true when it is to be queued again.
  absl::StatusOr<bool> RecoverOne(const storage::JobRecord& job);
  void WorkerLoop();
  void RunJob(const std::string& job_id);
  void Bump();

  storage::Store* store_;
  const RobotRegistry* robots_;
  ServerConfig config_;
  RunnerHooks hooks_;

  // std, not absl, synchronisation: TSan sees it (calib/base/sync.h says why).
  std::mutex mu_;
  std::condition_variable work_cv_;
  std::condition_variable change_cv_;
  std::deque<std::string> queue_ ABSL_GUARDED_BY(mu_);
  std::set<std::string> cancel_ ABSL_GUARDED_BY(mu_);
  int running_ ABSL_GUARDED_BY(mu_) = 0;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  bool interrupt_ ABSL_GUARDED_BY(mu_) = false;
  uint64_t version_ ABSL_GUARDED_BY(mu_) = 0;
  std::vector<std::thread> threads_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_JOB_RUNNER_H_
