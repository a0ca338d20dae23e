// Private: input checks shared by Calibrate, AnalyzeIdentifiability and
// EvaluateDistanceErrors (the errors are listed in calibrate.h).
#ifndef CALIB_CALIBRATION_SRC_VALIDATE_H_
#define CALIB_CALIBRATION_SRC_VALIDATE_H_

#include <vector>

#include "absl/status/status.h"
#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration::internal {

// Options, model, and every observation (pose id >= 0 and distinct, joint count, finite
// values, joint limits when options.check_joint_limits, min_pose_separation_deg).
absl::Status ValidateInput(const kinematics::RobotModel& nominal,
                           const std::vector<Observation>& observations,
                           const CalibrationOptions& options);

// pinned / freed names -> flags over the model columns. InvalidArgument for unknown names.
absl::Status ParseParameterLists(const CalibrationOptions& options, int num_links,
                                 std::vector<bool>* pinned, std::vector<bool>* freed);

// ResourceExhausted when `num_poses` poses give more residuals than options.max_residuals
// (3 per pose for the position model, else one per pair of options.pairs).
absl::Status CheckResidualLimit(long long num_poses, const CalibrationOptions& options);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_VALIDATE_H_
