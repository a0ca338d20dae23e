// How calibctl shows calibration jobs and their results: JSON, the job table, the
// before/after and parameter tables, the progress lines and the exit code of a finished
// job. Used by calibrate, jobs, result and demo.
#ifndef CALIB_CLIENT_CALIBCTL_JOB_OUTPUT_H_
#define CALIB_CLIENT_CALIBCTL_JOB_OUTPUT_H_

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "calib/v1/job.pb.h"
#include "nlohmann/json.hpp"

namespace calibctl {

// The result message as JSON (ProtoJson), without the deprecated `result_json` string: the
// message's own fields are the result.
nlohmann::json ResultJson(const calib::v1::CalibrationResult& result);
// The job message as JSON; its result (when set) as ResultJson.
nlohmann::json JobJson(const calib::v1::Job& job);

// The status code of a job's error (job.error().code() uses the google.rpc.Code numbering
// of absl::StatusCode); kUnknown when the job has no error.
absl::StatusCode JobErrorCode(const calib::v1::Job& job);

// The job table on stdout: id, session, state, iteration, rms, attempt, created, error.
void PrintJobs(const std::vector<calib::v1::Job>& jobs);

// The before/after table, the parameter table and the diagnostics line. With `truth_model`
// (a model file, e.g. a simulated cell's truth/true_model.yaml) the parameter table also
// shows the true values and the identified-minus-true error. Returns kExitOk, or
// kExitError (after printing the error) when `truth_model` cannot be loaded.
int PrintResultTables(const calib::v1::CalibrationResult& result, std::ostream& out,
                      const std::string& truth_model = "");

// A progress callback for Client::Wait that prints "job STATE: STAGE, iteration I/MAX,
// rms R mm" on stderr whenever that line changes; empty (no output) when `quiet`.
std::function<bool(const calib::v1::JobProgress&)> ProgressPrinter(bool quiet);

// kExitOk for a SUCCEEDED job; otherwise prints "job ID STATE: error" (with the job's
// error code) on stderr and returns kExitError.
int JobExit(const calib::v1::Job& job);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_JOB_OUTPUT_H_
