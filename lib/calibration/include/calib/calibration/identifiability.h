// calib::calibration identifiability analysis of a pose set.
//
// The stacked Jacobian of the training residuals (distance or position model, the chosen
// pair mode) is formed at the nominal model; its columns are scaled to unit norm (so mm and
// radians compare) and a pivoted QR picks, greedily, the column with the largest part not
// explained by the columns already chosen. A parameter is identifiable when that part,
// |R_kk| relative to |R_11|, is at least `identifiability_threshold`. Every other parameter
// is fixed at nominal with a reason:
//
//   "zero column: no effect on distances"               (or "on positions")
//   "pinned by user"
//   "dependent on d4, d2 (explained to 1.0e-12)"        the identifiable parameters whose
//                                                       combination reproduces its column
//                                                       (largest coefficients first)
//
// For the position model the 6 scanner-from-base parameters are always chosen first, so
// the base-frame parameters they absorb are reported as dependent.
#ifndef CALIB_CALIBRATION_IDENTIFIABILITY_H_
#define CALIB_CALIBRATION_IDENTIFIABILITY_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration {

struct ParameterIdentifiability {
  std::string name;
  bool identifiable = false;
  double relative_diagonal = 0.0;  // |R_kk| / |R_11| in pivot order (0 for zero columns)
  std::string reason;              // empty when identifiable
};

struct IdentifiabilityReport {
  std::vector<ParameterIdentifiability> parameters;  // index order of robot_model.h
  std::vector<int> identifiable_indices;             // in index order
  int rank = 0;
  double condition_number = 0.0;     // of the scaled Jacobian of the identifiable set
  double observability_index = 0.0;  // (prod sigma_i)^(1/p) / sqrt(m)
  int num_residuals = 0;
};

// Analyses the pose set (all `observations`, no split) with options.pairs / options.model /
// threshold / pinned / freed. Errors as Calibrate (input validation).
absl::StatusOr<IdentifiabilityReport> AnalyzeIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Observation>& observations,
    const CalibrationOptions& options = {});

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_IDENTIFIABILITY_H_
