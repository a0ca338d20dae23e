// Per-pose distance errors of a result, recomputed from the captures and the result's
// nominal and calibrated model texts (calib.v1.CalibrationResult has only the summary
// statistics).
#ifndef CALIB_REPORT_SRC_POSE_ERRORS_H_
#define CALIB_REPORT_SRC_POSE_ERRORS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/job.pb.h"

namespace calib::report::internal {

// One non-reference pose of the result's split.
struct PoseError {
  int pose_id = 0;
  bool test = false;  // held out (else training)
  // Signed distance errors to the reference pose, |P_k - P_ref| - |p_k - p_ref| [mm]:
  // P measured apexes (capture.apex_mm), p the model's tool points at the joint angles.
  double before_mm = 0.0;  // nominal model
  double after_mm = 0.0;   // calibrated model
  std::vector<double> joints_deg;
};

struct PoseErrors {
  int reference_pose_id = 0;
  std::vector<PoseError> poses;  // training poses, then held-out, each in split order
  // Differences from the result found on the way (a pose of the split without a capture,
  // recomputed statistics that do not match the result's): shown on the page.
  std::vector<std::string> warnings;
};

// FailedPrecondition when the reference pose has no capture; InvalidArgument when a model
// text does not parse or a capture's joint count differs from the model's.
absl::StatusOr<PoseErrors> ComputePoseErrors(
    const calib::v1::CalibrationResult& result,
    const std::vector<const calib::v1::Capture*>& captures);

}  // namespace calib::report::internal

#endif  // CALIB_REPORT_SRC_POSE_ERRORS_H_
