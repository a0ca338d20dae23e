// calib::calibration result: plain structs, easy to serialise (see result_json.h).
// Units: mm and degrees everywhere (a parameter's `unit` says which).
#ifndef CALIB_CALIBRATION_RESULT_H_
#define CALIB_CALIBRATION_RESULT_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "calib/calibration/options.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration {

// One model parameter.
struct ParameterReport {
  std::string name;  // "a2", "beta2", "tool_z"
  std::string unit;  // "mm" or "deg"
  double nominal = 0.0;
  double value = 0.0;      // identified value (== nominal when fixed)
  double delta = 0.0;      // value - nominal
  double std_error = 0.0;  // 1-sigma, from the covariance; 0 when fixed
  bool identified = false;
  bool pinned = false;       // fixed by the user (pinned_parameters)
  bool freed = false;        // forced free by the user (freed_parameters)
  std::string fixed_reason;  // why it is fixed; empty when identified
};

// Absolute distance errors | |P_k - P_ref| - |p_k - p_ref| | over a set of poses.
struct ErrorStats {
  double max_abs_mm = 0.0;
  double mean_abs_mm = 0.0;
  double rms_mm = 0.0;
  int count = 0;
};

// Before (nominal) / after (calibrated) on training and held-out poses. Both are always the
// paper's definition, distances from each pose to the reference pose, whatever pair mode
// was fitted, so that variants compare.
struct ValidationStats {
  ErrorStats train_before;
  ErrorStats train_after;
  ErrorStats test_before;
  ErrorStats test_after;
};

// One solver iteration (also what the progress callback receives). Iteration 0 is the
// nominal model.
struct IterationRecord {
  // 0: the main fit; f in [1, k_folds]: the fit of k-fold fold f (progress callback only;
  // the history holds the main fit).
  int fold = 0;
  int iteration = 0;
  double rms_mm = 0.0;       // RMS of the fitted residuals (training) [mm]
  double test_rms_mm = 0.0;  // RMS of the held-out reference distances [mm] (0: no test)
  double step_norm = 0.0;    // norm of the accepted step, lengths in mm, angles in deg
  double lambda = 0.0;       // LM damping (0 for the paper method)
  bool accepted = true;      // LM: false when the step was rejected (lambda raised)
};

struct Diagnostics {
  int num_poses = 0;
  int num_train_poses = 0;
  int num_test_poses = 0;
  int num_residuals = 0;             // training residuals fitted
  int num_parameters = 0;            // model parameters (5n + 3)
  int num_identified = 0;            // estimated kinematic parameters
  int rank = 0;                      // numerical rank of the scaled Jacobian at nominal
  double condition_number = 0.0;     // of the column-scaled Jacobian of the identified set
  double observability_index = 0.0;  // (prod sigma_i)^(1/p) / sqrt(m), scaled columns
  double noise_sigma_mm = 0.0;       // estimated per-axis apex noise (from the residuals)
  std::string reference_pose_id;
  std::vector<std::string> train_pose_ids;
  std::vector<std::string> test_pose_ids;
  // MeasurementModel::kPosition: the estimated scanner-from-base transform.
  std::optional<Eigen::Isometry3d> scanner_from_base;
};

struct FoldResult {
  std::vector<std::string> test_pose_ids;
  ErrorStats test_before;
  ErrorStats test_after;
  bool converged = false;
};

struct KFoldStats {
  int k = 0;
  std::vector<FoldResult> folds;
  double mean_test_rms_before_mm = 0.0;
  double mean_test_rms_after_mm = 0.0;
  double std_test_rms_after_mm = 0.0;
};

struct CalibrationResult {
  std::string robot_name;
  Method method = Method::kLevenbergMarquardt;
  PairMode pairs = PairMode::kAllPairs;
  MeasurementModel model = MeasurementModel::kDistance;

  kinematics::RobotModel nominal_model;
  kinematics::RobotModel calibrated_model;
  std::vector<ParameterReport> parameters;  // index order of robot_model.h
  ValidationStats stats;
  std::vector<IterationRecord> history;
  Diagnostics diagnostics;

  bool converged = false;
  std::string termination_reason;  // "relative cost decrease 3e-13 < function_tolerance"
  int iterations = 0;

  std::optional<KFoldStats> kfold;

  // Convenience lookup by name (nullptr if unknown).
  const ParameterReport* Find(const std::string& name) const;
};

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_RESULT_H_
