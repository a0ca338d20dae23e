// calib::calibration options (docs/calibration.md).
//
// Defaults are the project's recommended method: Levenberg-Marquardt on the distance
// residuals of all pairs of training poses, no robust loss, identifiability decided by a
// column-scaled pivoted QR of the stacked Jacobian at nominal. The paper's method is
// Method::kPaper with PairMode::kReferencePose.
#ifndef CALIB_CALIBRATION_OPTIONS_H_
#define CALIB_CALIBRATION_OPTIONS_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace calib::calibration {

enum class Method {
  // Paper Eqs. 11-16: linearised squared distances to the reference pose, pseudo-inverse
  // steps phi <- phi + A^+ b on the identifiable parameters, over the pairs of `pairs`
  // (the paper: kReferencePose, which calibd's API makes the default with this method).
  kPaper,
  // Damped least squares on the residuals themselves (analytic Jacobian).
  kLevenbergMarquardt,
};

enum class PairMode {
  kReferencePose,  // distances |P_k - P_ref| (the paper: K-1 distances)
  kAllPairs,       // all K(K-1)/2 distances between training poses
};

enum class MeasurementModel {
  // Only distances between apex positions: the scanner-to-base transform never appears.
  kDistance,
  // Apex positions P_k = R p_k(phi) + t: the scanner-from-base transform (R, t: 6
  // parameters) is estimated jointly. Needs a rough initial guess only in that it is
  // first solved in closed form (Kabsch) at nominal.
  kPosition,
  // Full pose: the apex positions as in kPosition and the jig orientations (Observation
  // .orientation, every pose must have one) R_k = R * R_flange(q_k; phi) * R_jig, with the
  // scanner-from-base transform and the jig's mounting rotation on the flange R_jig (3
  // parameters, "jig_rx/ry/rz") estimated jointly. An orientation residual of 1 degree
  // counts as orientation_weight_mm_per_deg mm of position residual. A scan knows the
  // jig's orientation only up to its 3-fold symmetry (a cyclic relabelling of the axes,
  // feature/apex.h): each pose's measurement is taken in the labelling nearest the model's.
  kPose,
};

enum class Loss { kNone, kHuber, kCauchy };

// How poses are split into training and held-out (test) poses. The reference pose (first
// observation, or `reference_pose_id`) is always a training pose. If train_pose_ids or
// test_pose_ids is non-empty the split is explicit (a pose in neither list is unused);
// otherwise round(test_fraction * (K - 1)) non-reference poses, drawn with `seed`, are held
// out. test_fraction = 0 uses every pose for training.
struct SplitOptions {
  double test_fraction = 0.2;
  std::uint64_t seed = 1;
  std::vector<std::int32_t> train_pose_ids;
  std::vector<std::int32_t> test_pose_ids;
  std::optional<std::int32_t> reference_pose_id;  // unset: the first observation
};

struct CalibrationOptions {
  Method method = Method::kLevenbergMarquardt;
  PairMode pairs = PairMode::kAllPairs;
  MeasurementModel model = MeasurementModel::kDistance;

  // Robust loss on each residual (LM only), with its scale in mm (the residual size at
  // which it starts to down-weight).
  Loss loss = Loss::kNone;
  double loss_scale_mm = 0.1;

  // MeasurementModel::kPose: mm of position residual per degree of orientation residual,
  // ideally the apex noise over the orientation noise (sigma_mm / sigma_deg). The default
  // suits a structured-light scan of a 50 mm jig: ~0.02 mm apex noise, ~0.02 deg
  // orientation noise of the three fitted planes. In (0, 1000].
  double orientation_weight_mm_per_deg = 1.0;

  // Stopping. LM stops when the relative decrease of the cost is below function_tolerance,
  // or the step (scaled) is below parameter_tolerance, or the gradient max-norm is below
  // gradient_tolerance; the paper method stops when the step is below
  // parameter_tolerance. Reaching max_iterations gives converged = false (not an error).
  int max_iterations = 50;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  double gradient_tolerance = 1e-14;

  SplitOptions split;
  // k-fold cross-validation of the non-reference poses in addition to the main fit
  // (0 or 1: off; otherwise 2 <= k_folds <= number of non-reference poses).
  int k_folds = 0;

  // Several markers per pose (a laser tracker with several reflectors, motion-capture
  // markers): the nominal offsets, in the flange frame (mm), of markers 1, 2, ...
  // (Observation::marker); marker 0 is the model's tool point (tool_x/y/z). Each extra
  // marker's offset is 3 more parameters, "marker<m>_x|y|z", identified (or fixed) like the
  // model's, reported after them, and pinnable. The distance model then also fits the
  // distances between the markers of one pose, which give the offsets' differences; the
  // position model identifies the measurement frame as before. Not with the paper's
  // method or the pose model. Offsets must differ from each other and from the tool point
  // by at least 1 mm (a distance's derivative is undefined where two points meet).
  std::vector<std::array<double, 3>> marker_offsets_mm;
  static constexpr size_t kMaxExtraMarkers = 16;

  // Explicit control. pinned: kept at nominal whatever the analysis says. freed: estimated
  // even if the analysis would fix it (at the user's risk; the std error shows it).
  // Names as in robot_model.h ("d1", "theta6", "tool_x"). A name in both lists is an error.
  std::vector<std::string> pinned_parameters;
  std::vector<std::string> freed_parameters;

  // A parameter is identifiable when its column-scaled pivoted-QR diagonal |R_kk| / |R_11|
  // is at least this.
  double identifiability_threshold = 1e-4;

  // Validation of the input: two poses whose joints all differ by less than this are "the
  // same pose" (error). 0 disables the check.
  double min_pose_separation_deg = 0.05;
  // Poses outside the model's joint limits are an error when true.
  bool check_joint_limits = true;

  // Memory guard: more training residuals than this (all pairs of K poses give
  // K(K-1)/2; 50000 is about 316 poses, ~16 MB per Jacobian copy) is ResourceExhausted:
  // use PairMode::kReferencePose or fewer poses, or raise the limit.
  int max_residuals = 50000;

  // InvalidArgument naming the field ("max_iterations must be in [1, 10000], got 0").
  absl::Status Validate() const;
};

const char* MethodName(Method method);          // "paper", "lm"
const char* PairModeName(PairMode pairs);       // "reference", "all-pairs"
const char* ModelName(MeasurementModel model);  // "distance", "position", "pose"
const char* LossName(Loss loss);                // "none", "huber", "cauchy"

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_OPTIONS_H_
