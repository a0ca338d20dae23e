// A stored job as the API's messages: the Job (with its result when it succeeded) and its
// HTML report (calib::report, from the job, its session, robot model and captures).
// gRPC-free (calib_server_core).
#ifndef CALIB_SERVER_STORED_JOB_H_
#define CALIB_SERVER_STORED_JOB_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/storage/store.h"
#include "calib/v1/job.pb.h"
#include "server/robot_registry.h"

namespace calib::server {

// The stored result of a SUCCEEDED job. NotFound without one; DataLoss when it does not
// parse.
absl::StatusOr<calib::v1::CalibrationResult> LoadResult(storage::Store& store,
                                                        const std::string& job_id);

// `job` (its error, if any, is returned) as the API's Job, with its result when it
// succeeded.
absl::Status FillJob(storage::Store& store, const absl::StatusOr<storage::JobRecord>& job,
                     calib::v1::Job* out);

// "text/html; charset=utf-8".
inline constexpr char kReportContentType[] = "text/html; charset=utf-8";

// The report of job `job_id`: InvalidArgument (empty id), NotFound (unknown job),
// FailedPrecondition while it is QUEUED or RUNNING. The session's current captures are
// used (the page warns when they no longer match the result); a session deleted since, or
// a robot model no longer registered, is reported as missing on the page.
absl::StatusOr<calib::v1::JobReport> RenderStoredJobReport(storage::Store& store,
                                                           const RobotRegistry& robots,
                                                           const std::string& job_id);

}  // namespace calib::server

#endif  // CALIB_SERVER_STORED_JOB_H_
