// calib::report: the HTML report of one calibration job.
//
// RenderJobReport turns the API's messages (a calib.v1.Job, and optionally its session,
// robot model and captures) into ONE self-contained HTML page: every script and style is
// inlined (the Vega 5 charting library is compiled into this library), so the file opens
// offline and can be mailed or archived as is. The page shows, for a SUCCEEDED job:
//
//   - a summary (robot, session, method, model, identified count, rank, condition,
//     converged) and a verdict against thresholds (ReportOptions, see JudgeResult);
//   - distance errors per pose before and after, training and held-out poses (the
//     paper's Fig. 15) and their histograms (Fig. 16), recomputed from the captures and
//     the nominal / calibrated model texts of the result, and checked against the
//     result's statistics;
//   - the signed held-out/training errors after calibration against each joint angle;
//   - every parameter: nominal, identified, delta, +-2 std error bars, why a fixed one
//     is fixed;
//   - the correlation matrix of the identified parameters as a heat map
//     (result.parameter_correlation; |rho| > correlation_flag_threshold outlined and
//     listed; a result without it says so);
//   - per-capture apex quality (points, fit RMS, orthogonality, the rejected captures
//     with their reasons), the iteration history, k-fold figures, and provenance (calib
//     version, options, dataset fingerprint, timestamps).
//
// For a FAILED or CANCELLED job the page says what happened (state, error code and
// message, timestamps, the request) instead of plots; a QUEUED or RUNNING job gets its
// progress. Every string from the input is escaped (a display name "</script>" is shown,
// not executed). Thread-safe; no I/O.
#ifndef CALIB_REPORT_REPORT_H_
#define CALIB_REPORT_REPORT_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace calib::v1 {
class Capture;
class CalibrationResult;
class Job;
class RobotModel;
class Session;
}  // namespace calib::v1

namespace calib::report {

// How the report judges a result, and what it prints.
struct ReportOptions {
  // The verdict is PASS when the solver converged, there are held-out poses, their RMS
  // distance error after calibration is <= max_test_rms_after_mm and it is at least
  // min_rms_reduction_percent below the nominal model's; FAIL when any of these does not
  // hold; INCONCLUSIVE without held-out poses. The defaults suit a cobot of the RB5-850
  // class (repeatability +-0.03 mm) measured with a structured-light scanner: 0.1 mm is
  // about three times the scanner's apex noise on a distance, and a calibration that
  // removes less than half of the nominal error is not worth deploying.
  double max_test_rms_after_mm = 0.1;       // (0, 1000]
  double min_rms_reduction_percent = 50.0;  // [0, 100)

  // |correlation| above this is flagged in the correlation heat map. (0, 1].
  double correlation_flag_threshold = 0.8;

  // Page title; empty = "Calibration report: <display name or job id>".
  std::string title;

  // The "generated at" time printed in the provenance; unset = absl::Now().
  std::optional<absl::Time> generated_at;

  // InvalidArgument naming the first field out of its range (or not finite).
  absl::Status Validate() const;
};

// What the report is built from. Only `job` is required; the pointers must outlive the
// call. Missing parts are reported as missing on the page, never invented.
struct ReportInput {
  // The job (GetJob or the last WatchJob message: a SUCCEEDED job must carry its result).
  const calib::v1::Job* job = nullptr;
  // Its session (robot name, jig, capture counts).
  const calib::v1::Session* session = nullptr;
  // The robot model the session names (description, joint limits).
  const calib::v1::RobotModel* robot = nullptr;
  // The session's captures, any order (ListCaptures). Needed for the per-pose errors,
  // the residuals against joint angles, the apex-quality table and the fingerprint.
  std::vector<const calib::v1::Capture*> captures;
};

enum class Verdict { kPass, kFail, kInconclusive };

// "PASS", "FAIL", "INCONCLUSIVE".
const char* VerdictName(Verdict verdict);

struct Judgement {
  Verdict verdict = Verdict::kInconclusive;
  // One sentence per rule that decided it, with the numbers ("held-out RMS after 0.029
  // mm <= 0.1 mm"). Never empty.
  std::vector<std::string> reasons;
};

// The verdict of a result under `options` (see ReportOptions). `options` must be valid.
Judgement JudgeResult(const calib::v1::CalibrationResult& result, const ReportOptions& options);

// The report page (UTF-8 HTML). InvalidArgument when the options are invalid, `job` is
// null, a capture pointer is null, or the job is SUCCEEDED but carries no result (e.g. a
// ListJobs entry: fetch it with GetJob).
absl::StatusOr<std::string> RenderJobReport(const ReportInput& input,
                                            const ReportOptions& options = {});

}  // namespace calib::report

#endif  // CALIB_REPORT_REPORT_H_
