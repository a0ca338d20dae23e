// Private: residuals and Jacobians of the distance / position problems.
#ifndef CALIB_CALIBRATION_SRC_PROBLEM_H_
#define CALIB_CALIBRATION_SRC_PROBLEM_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"
#include "calib/calibration/result.h"
#include "calib/kinematics/robot_model.h"

namespace calib::calibration::internal {

constexpr int kTransformParams = 6;  // scanner-from-base: rotation (3, rad), translation (3, mm)
extern const char* const kTransformNames[kTransformParams];

struct Problem {
  const std::vector<Observation>* observations = nullptr;
  std::vector<int> poses;  // indices into observations; poses[0] = reference
  PairMode pairs = PairMode::kReferencePose;
  MeasurementModel model = MeasurementModel::kDistance;
  std::vector<std::pair<int, int>> pair_list;  // local indices into `poses` (distance model)

  int num_residuals() const {
    return model == MeasurementModel::kDistance ? static_cast<int>(pair_list.size())
                                                : 3 * static_cast<int>(poses.size());
  }
  // Columns: the 5n+3 model parameters, then (position model) 6 transform parameters.
  int num_columns(int num_links) const {
    return kinematics::NumParameters(num_links) +
           (model == MeasurementModel::kPosition ? kTransformParams : 0);
  }
};

Problem MakeProblem(const std::vector<Observation>& observations, std::vector<int> poses,
                    PairMode pairs, MeasurementModel model);

struct State {
  kinematics::RobotModel robot;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // scanner-from-base
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// Residuals (model - measured) and, if `jacobian` is non-null, their derivatives w.r.t. every
// column (angles per radian; transform columns are a left-multiplied rotation increment).
void Evaluate(const Problem& problem, const State& state, Eigen::VectorXd* residuals,
              Eigen::MatrixXd* jacobian);

// d(residuals)/d(apex measurements) G (num_residuals x 3 * poses.size()), used through its
// structure (two unit vectors per distance row): A^T G for an m x p matrix A, and |G|_F^2.
Eigen::MatrixXd TransposeTimesMeasurementJacobian(const Problem& problem, const Eigen::MatrixXd& a);
double MeasurementJacobianSquaredNorm(const Problem& problem);

// Adds `step` (internal units) on the columns `free` to the state.
void ApplyStep(const std::vector<int>& free, const Eigen::VectorXd& step, State* state);

// Closed-form scanner-from-base at the state's robot (Kabsch on the problem's poses).
void InitialTransform(const Problem& problem, State* state);

// Reference-distance errors of `robot` over poses[1..] w.r.t. poses[0].
ErrorStats DistanceStats(const kinematics::RobotModel& robot,
                         const std::vector<Observation>& observations, int reference,
                         const std::vector<int>& poses);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_PROBLEM_H_
