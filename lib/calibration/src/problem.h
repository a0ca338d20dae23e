// Private: residuals and Jacobians of the distance / position problems.
#ifndef CALIB_CALIBRATION_SRC_PROBLEM_H_
#define CALIB_CALIBRATION_SRC_PROBLEM_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"
#include "calib/calibration/result.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration::internal {

constexpr int kTransformParams = 6;    // scanner-from-base: rotation (3, rad), translation (3, mm)
constexpr int kJigRotationParams = 3;  // pose model: the jig's rotation on the flange (rad)
// Names of the columns after the model's: the transform's, then (pose model) the jig's.
extern const char* const kTransformNames[kTransformParams + kJigRotationParams];

// Column layout: the 5n+3 model parameters (robot_model.h order), then 3 per extra marker
// (markers 1, 2, ...: their offsets in the flange frame, mm; marker 0 is the model's tool
// point), then (position and pose models) the 6 transform columns, then (pose model) the
// jig's 3. The first two groups are "model columns": subject to identifiability, pinnable,
// reported as parameters.
struct Problem {
  const std::vector<Observation>* observations = nullptr;
  int num_extra_markers = 0;
  std::vector<int> poses;  // indices into observations; poses[0] = reference
  PairMode pairs = PairMode::kReferencePose;
  MeasurementModel model = MeasurementModel::kDistance;
  std::vector<std::pair<int, int>> pair_list;  // local indices into `poses` (distance model)

  // mm of residual per radian of orientation residual (pose model).
  double orientation_weight_mm_per_rad = 1.0;

  // Residuals per pose: 3 (position model), 6 (pose model: position, then orientation).
  int rows_per_pose() const { return model == MeasurementModel::kPose ? 6 : 3; }
  int num_residuals() const {
    return model == MeasurementModel::kDistance ? static_cast<int>(pair_list.size())
                                                : rows_per_pose() * static_cast<int>(poses.size());
  }
  // The model columns: 5n+3 + 3 per extra marker.
  int num_model_columns(int num_links) const {
    return kinematics::NumParameters(num_links) + 3 * num_extra_markers;
  }
  // Columns: the model columns, then (position and pose models) 6 transform parameters,
  // then (pose model) the jig's 3 rotation parameters.
  int num_columns(int num_links) const {
    const int np = num_model_columns(num_links);
    switch (model) {
      case MeasurementModel::kDistance:
        return np;
      case MeasurementModel::kPosition:
        return np + kTransformParams;
      case MeasurementModel::kPose:
        return np + kTransformParams + kJigRotationParams;
    }
    return np;
  }
};

Problem MakeProblem(const std::vector<Observation>& observations, std::vector<int> poses,
                    PairMode pairs, MeasurementModel model,
                    double orientation_weight_mm_per_deg = 1.0, int num_extra_markers = 0);

// Name, unit and kind of model column `c` (< num_model_columns): robot_model.h's for the
// model parameters, "marker<m>_x|y|z" (mm) for marker m's offset.
std::string ModelColumnName(int c, int num_links);
const char* ModelColumnUnit(int c, int num_links);
bool ModelColumnIsAngle(int c, int num_links);
// The index of a model column name for `num_extra_markers` markers beyond the first;
// InvalidArgument listing the names when unknown.
absl::StatusOr<int> ModelColumnIndex(const std::string& name, int num_links, int num_extra_markers);

struct State {
  kinematics::RobotModel robot;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // scanner-from-base
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  // Pose model: the jig's frame in the flange frame (R_jig); orientation = rotation *
  // R_flange(q) * jig_rotation.
  Eigen::Matrix3d jig_rotation = Eigen::Matrix3d::Identity();
  // Markers 1, 2, ...: their offsets in the flange frame (mm); marker 0 is robot.tool_mm.
  std::vector<Eigen::Vector3d> marker_offsets;
};

// The nominal state: `nominal` and the nominal offsets of the extra markers.
State InitialState(const kinematics::RobotModel& nominal, const CalibrationOptions& options);

// The value of model column `c` (interface units: mm, deg).
double ModelColumnValue(const State& state, int c);

// The model's position (base frame) of observation `o`'s marker: the tool point, or marker
// m's offset (m >= 1) on the flange.
Eigen::Vector3d MarkerPosition(const kinematics::RobotModel& robot,
                               const std::vector<Eigen::Vector3d>& marker_offsets,
                               const Observation& o);

// Residuals (model - measured) and, if `jacobian` is non-null, their derivatives w.r.t. every
// column (angles per radian; transform columns are a left-multiplied rotation increment,
// the jig's a right-multiplied one). Pose model orientation residuals: the weight times
// log(R_model R_measured^T), the rotation (in the scanner frame) from the measured
// orientation to the model's.
void Evaluate(const Problem& problem, const State& state, Eigen::VectorXd* residuals,
              Eigen::MatrixXd* jacobian);

// d(residuals)/d(apex measurements) G (num_residuals x 3 * poses.size()), used through its
// structure (two unit vectors per distance row): A^T G for an m x p matrix A, and |G|_F^2.
Eigen::MatrixXd TransposeTimesMeasurementJacobian(const Problem& problem, const Eigen::MatrixXd& a);
double MeasurementJacobianSquaredNorm(const Problem& problem);

// How many independent values the measurements give the fit: the rank of G. The position
// and pose models measure every coordinate (G = -I: num_residuals). The distance model's
// pairs of K points carry at most 3K - 6 however many pairs there are (a point set's shape
// up to a rigid motion; 2K - 3 when the points are coplanar), so its all-pairs residuals
// are far more than its independent values. Exact when the rank is at most `cap`; above
// it, some number > cap (a spanning forest of the pairs, whose rows are independent, bounds
// it from below without building G).
int IndependentMeasurements(const Problem& problem, int cap);

// Adds `step` (internal units) on the columns `free` to the state.
void ApplyStep(const std::vector<int>& free, const Eigen::VectorXd& step, State* state);

// Closed-form scanner-from-base at the state's robot (Kabsch on the problem's poses) and,
// for the pose model, the jig rotation that best maps the model's flange orientations to
// the measured ones (the chordal mean, projected onto a rotation).
void InitialTransform(const Problem& problem, State* state);

// Reference-distance errors of `robot` (with the extra markers' offsets) over `poses`
// (observation indices) w.r.t. observation `reference`.
ErrorStats DistanceStats(const kinematics::RobotModel& robot,
                         const std::vector<Eigen::Vector3d>& marker_offsets,
                         const std::vector<Observation>& observations, int reference,
                         const std::vector<int>& poses);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_PROBLEM_H_
