// calib::calibration verification: a (calibrated) model against a fresh set of
// measurements, ISO 9283-style (docs/verification.md).
//
// Verify(model, observations, options):
//   1. groups the observations into commanded poses: two observations are the same
//      commanded pose when every joint differs by at most options.same_pose_tolerance_deg
//      (each observation joins the first group whose first member it matches);
//   2. distance errors over every pair of observations of different groups:
//      e_ij = | |p(q_i) - p(q_j)| - |x_i - x_j| |, p = the model's tool point, x = the
//      measured apex (no scanner-to-robot transform needed, as in the calibration);
//   3. the rigid best fit T (Eigen::umeyama, no scale) of the model's tool points p(q_i)
//      onto the measured apexes x_i over all observations (the scanner-to-base transform
//      is not known, so it is estimated from the same data), and the position errors
//      |x_i - T p(q_i)|;
//   4. per group with at least 2 measurements (ISO 9283, 7.2.1 / 7.2.2 for one pose):
//      barycentre x_bar = mean_j x_j, l_j = |x_j - x_bar|, l_bar = mean_j l_j,
//      S_l = sqrt(sum_j (l_j - l_bar)^2 / (n - 1)), RP = l_bar + 3 S_l, and
//      AP = |x_bar - T p(q)| (the commanded position: the model's, after the fit);
//   5. each threshold of options that is > 0 checked (value <= threshold passes).
//
// Errors (InvalidArgument unless noted): bad options (the message names the field); a
// model that does not validate; an observation with another joint count than the model, a
// NaN/Inf joint or apex, a negative or duplicate pose id; fewer than 3 distinct commanded
// poses, or tool points all on one line (the rigid fit is not unique); FailedPrecondition
// when an RP or AP threshold is asked for and no pose is repeated; ResourceExhausted for
// more than kMaxVerifyObservations observations.
#ifndef CALIB_CALIBRATION_VERIFY_H_
#define CALIB_CALIBRATION_VERIFY_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/calibration/calibrate.h"
#include "calib/calibration/result.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration {

// Fewest distinct commanded poses Verify accepts (the rigid fit needs 3 points).
inline constexpr int kMinVerifyPoses = 3;
// Most observations Verify accepts (ResourceExhausted above): the distance errors visit
// every pair, 5e7 pairs for 10000 observations (about a second).
inline constexpr int kMaxVerifyObservations = 10000;

struct VerifyOptions {
  // Thresholds [mm]; 0 = not checked. A value equal to its threshold passes.
  double max_distance_error_rms_mm = 0.0;
  double max_distance_error_mm = 0.0;  // the largest distance error
  double max_rp_mm = 0.0;              // the largest RP over the repeated poses
  double max_ap_mm = 0.0;              // the largest AP over the repeated poses
  // Two observations whose joints all differ by at most this are one commanded pose.
  double same_pose_tolerance_deg = 1e-3;

  // InvalidArgument naming the field: thresholds must be finite and >= 0, the tolerance
  // finite and in [0, 1] deg.
  absl::Status Validate() const;
};

// One commanded pose measured at least twice.
struct RepeatedPose {
  std::vector<std::int32_t> pose_ids;  // the observations, in input order
  std::vector<double> joints_deg;      // the commanded joints (the first observation's)
  Eigen::Vector3d barycentre_mm = Eigen::Vector3d::Zero();  // mean of the measured apexes
  Eigen::Vector3d commanded_mm = Eigen::Vector3d::Zero();   // T p(q), scanner frame
  double mean_distance_mm = 0.0;                            // l_bar
  double std_distance_mm = 0.0;                             // S_l (n - 1)
  double rp_mm = 0.0;                                       // l_bar + 3 S_l
  double ap_mm = 0.0;                                       // |barycentre - commanded|
};

// One threshold check.
struct ThresholdCheck {
  std::string name;  // "distance_error_rms_mm", "distance_error_max_mm", "rp_mm", "ap_mm"
  double threshold_mm = 0.0;
  double value_mm = 0.0;
  bool passed = false;
};

struct VerificationReport {
  int observation_count = 0;
  int pose_count = 0;          // distinct commanded poses (groups)
  ErrorStats distance_errors;  // over pairs of observations of different groups
  ErrorStats position_errors;  // |x_i - T p(q_i)| over all observations
  Eigen::Isometry3d scanner_from_base = Eigen::Isometry3d::Identity();  // the fit T
  std::vector<RepeatedPose> repeated_poses;  // groups with >= 2 observations, in order
  double max_rp_mm = 0.0;                    // 0 without repeated poses
  double max_ap_mm = 0.0;
  std::vector<ThresholdCheck> checks;  // only the thresholds that were set, in the order above
  bool passed = true;                  // every check passed (true without checks)
};

absl::StatusOr<VerificationReport> Verify(const kinematics::RobotModel& model,
                                          const std::vector<Observation>& observations,
                                          const VerifyOptions& options = {});

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_VERIFY_H_
