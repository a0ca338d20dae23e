// calib::calibration result: plain structs (the service converts them to
// calib.v1.CalibrationResult, the one serialised schema; the calibrated model is a model file:
// kinematics/model_file.h). Units: mm and degrees everywhere (a parameter's `unit` says which).
#ifndef CALIB_CALIBRATION_RESULT_H_
#define CALIB_CALIBRATION_RESULT_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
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

// The correlation matrix of the identified kinematic parameters, from the same covariance
// as their standard errors: rho_ij = C_ij / sqrt(C_ii C_jj). |rho| near 1 means the data
// tell the two parameters apart poorly (their errors trade off against each other).
struct ParameterCorrelation {
  std::vector<std::string> names;  // the identified parameters, in `parameters` order
  Eigen::MatrixXd rho;             // names.size() square, symmetric, unit diagonal
};

// Distance errors over a set of poses: for each pose k other than the reference,
// e_k = | |P_k - P_ref| - |p_k - p_ref| |, P the measured apexes (scanner frame), p the
// model's tool positions (base frame); the distances need no scanner-to-base transform.
struct ErrorStats {
  double max_abs_mm = 0.0;   // max_k e_k
  double mean_abs_mm = 0.0;  // mean_k e_k
  double rms_mm = 0.0;       // sqrt(mean_k e_k^2)
  int count = 0;             // number of poses k (0: all figures are 0)
};

// Before (the nominal model) / after (the calibrated model), on the training poses and on
// the held-out (test) poses. Both always use the paper's definition, the distance from
// each pose to the reference pose, whatever pair mode was fitted, so that variants compare.
struct ValidationStats {
  ErrorStats train_before, train_after;
  ErrorStats test_before, test_after;  // count 0 without held-out poses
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
  std::int32_t reference_pose_id = 0;
  std::vector<std::int32_t> train_pose_ids;  // reference first
  std::vector<std::int32_t> test_pose_ids;
  // MeasurementModel::kPosition and kPose: the estimated scanner-from-base transform.
  std::optional<Eigen::Isometry3d> scanner_from_base;
  // MeasurementModel::kPose: the estimated jig frame in the flange frame (its mounting
  // rotation; the apex offset is the model's tool point).
  std::optional<Eigen::Matrix3d> flange_to_jig;
};

struct FoldResult {
  std::vector<std::int32_t> test_pose_ids;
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
  ParameterCorrelation parameter_correlation;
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
