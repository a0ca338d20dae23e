// calib::calibration: identify a serial arm's kinematic parameters from joint angles and
// measured apex positions (method.md sections 4 and 4.2, docs/calibration.md).
//
// Calibrate():
//   1. validates the input (see errors below) and splits the poses into training and
//      held-out poses (options.split);
//   2. decides the identifiable parameters on the training poses at nominal
//      (identifiability.h), applying pinned / freed;
//   3. fits them: the paper's pseudo-inverse iteration (Method::kPaper) or
//      Levenberg-Marquardt on the distance (or position) residuals;
//   4. reports the calibrated model, per-parameter values and standard errors, before/after
//      error tables on training and held-out poses, the iteration history, diagnostics and
//      optionally k-fold statistics.
//
// Standard errors: the apex measurements are modelled as independent isotropic noise of
// sigma per axis per pose; distance residuals that share a pose are then correlated (in
// reference mode all share the reference pose), so the covariance is the sandwich
// (J^T J)^-1 J^T G G^T J (J^T J)^-1 sigma^2, G = d(residuals)/d(apex measurements), with
// sigma^2 estimated from the final residuals as r^T r / trace((I - H) G G^T). For the
// position model this reduces to the usual (J^T J)^-1 sigma^2.
//
// Errors (InvalidArgument unless noted), each naming the pose / field:
//   bad options; a joint count differing from the model's; a NaN/Inf joint or apex; a
//   negative or duplicate pose id; a joint outside the limits (check_joint_limits); two poses
//   nearly the same (min_pose_separation_deg); an unknown pose id in the split or an
//   unknown parameter name;
//   FailedPrecondition: too few poses (fewer than 4 training poses, or no more independent
//   training measurements than identified parameters: the residuals, but for distances
//   between all pairs of K points at most 3K - 6, however many pairs; an exact fit leaves
//   nothing to estimate the noise and the standard errors from), or a singular problem (no
//   identifiable parameter);
//   Cancelled: the progress callback returned false.
// Not converging within max_iterations is not an error: the result has converged = false.
#ifndef CALIB_CALIBRATION_CALIBRATE_H_
#define CALIB_CALIBRATION_CALIBRATE_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/calibration/options.h"
#include "calib/calibration/result.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration {

// One robot pose: the controller's joint values and the measured apex (scanner frame).
struct Observation {
  // The API's pose id: >= 0. Distinct, unless several markers were measured at the pose:
  // then one observation per marker, with the same pose id and the same joints.
  std::int32_t pose_id = 0;
  std::vector<double> joints_deg;
  // The measured point (scanner frame): the model's tool point, or `marker`'s.
  Eigen::Vector3d apex_mm = Eigen::Vector3d::Zero();
  // The jig's orientation in the scanner frame (from the feature step), if known. Not used
  // by the distance and position models.
  std::optional<Eigen::Matrix3d> orientation;
  // Which point apex_mm is: 0 the model's tool point (the jig's apex), m >= 1 marker m,
  // whose nominal offset on the flange is CalibrationOptions::marker_offsets_mm[m - 1].
  std::int32_t marker = 0;
};

// Called after every iteration (iteration 0 = nominal) of the main fit (record.fold 0) and
// then of each k-fold fold's fit (record.fold 1..k_folds, iterations counted from 0 in
// each fold), so that a caller can stop any phase. Return false to stop: Calibrate then
// returns Cancelled. May be empty.
using ProgressCallback = std::function<bool(const IterationRecord&)>;

absl::StatusOr<CalibrationResult> Calibrate(const kinematics::RobotModel& nominal,
                                            const std::vector<Observation>& observations,
                                            const CalibrationOptions& options = {},
                                            const ProgressCallback& progress = nullptr);

// Reference-pose distance errors of `model` on `observations` (reference = the pose with id
// `reference_pose_id`, or the first when unset), over the non-reference poses. Used to
// compare any model (e.g. the simulator's true arm) on the same data. Errors as Calibrate's
// input validation.
absl::StatusOr<ErrorStats> EvaluateDistanceErrors(
    const kinematics::RobotModel& model, const std::vector<Observation>& observations,
    std::optional<std::int32_t> reference_pose_id = std::nullopt);

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_CALIBRATE_H_
