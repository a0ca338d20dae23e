#include "calib/compensation/inverse_kinematics.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "calib/base/rotation.h"
#include "calib/base/status_macros.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"

namespace calib::compensation {
namespace {

using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// The weighted error e (3 or 6 rows) of the tool at `joints` against the goal.
Eigen::VectorXd GoalError(const kinematics::RobotModel& model, const Eigen::Isometry3d& frame,
                          const PoseGoal& goal, const std::vector<double>& joints, double weight) {
  const Eigen::Isometry3d pose = frame * kinematics::ToolPoseUnchecked(model, joints.data());
  Eigen::VectorXd e(goal.rotation ? 6 : 3);
  e.head<3>() = goal.position_mm - pose.translation();
  if (goal.rotation)
    e.tail<3>() = weight * base::RotationVector(*goal.rotation * pose.linear().transpose());
  return e;
}

void ClipToLimits(const kinematics::RobotModel& model, std::vector<double>& q) {
  for (size_t j = 0; j < q.size(); ++j) {
    q[j] = std::clamp(q[j], model.links[j].joint_min_deg, model.links[j].joint_max_deg);
  }
}

}  // namespace

absl::StatusOr<Matrix6X> JointJacobian(const kinematics::RobotModel& model,
                                       const Eigen::Isometry3d& frame,
                                       absl::Span<const double> joints_deg) {
  ASSIGN_OR_RETURN(const kinematics::PoseJacobian full,
                   kinematics::ToolPoseJacobian(model, joints_deg));
  const int n = model.num_joints();
  Matrix6X j(6, n);
  for (int i = 0; i < n; ++i) {
    // The theta_i column is d/dq_i (jacobian.h); theta is parameter 5i + 3.
    j.col(i).head<3>() = frame.linear() * full.col(5 * i + 3).head<3>();
    j.col(i).tail<3>() = frame.linear() * full.col(5 * i + 3).tail<3>();
  }
  return j;
}

absl::StatusOr<IkSolution> SolveInverseKinematics(const kinematics::RobotModel& model,
                                                  const Eigen::Isometry3d& frame,
                                                  const PoseGoal& goal,
                                                  absl::Span<const double> start_deg,
                                                  const CompensationOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  RETURN_IF_ERROR(kinematics::CheckJointLimits(model, start_deg));
  const int n = model.num_joints();
  const double w = options.orientation_weight_mm_per_rad;
  const int rows = goal.rotation ? 6 : 3;

  IkSolution sol;
  sol.joints_deg.assign(start_deg.begin(), start_deg.end());
  Eigen::VectorXd e = GoalError(model, frame, goal, sol.joints_deg, w);
  double cost = e.squaredNorm();
  double lambda = options.damping;
  const double tol_rad = DegToRad(options.tolerance_deg);

  while (sol.iterations < options.max_iterations) {
    ++sol.iterations;
    ASSIGN_OR_RETURN(Matrix6X j6, JointJacobian(model, frame, sol.joints_deg));
    Eigen::MatrixXd j = j6.topRows(rows);
    if (goal.rotation) j.bottomRows(3) *= w;
    const Eigen::MatrixXd jtj = j.transpose() * j;
    const Eigen::VectorXd jte = j.transpose() * e;
    const double scale = std::max(jtj.diagonal().mean(), 1e-12);

    bool improved = false;
    Eigen::VectorXd step_rad;
    std::vector<double> trial(sol.joints_deg.size());
    Eigen::VectorXd trial_e;
    for (int attempt = 0; attempt < 30; ++attempt) {
      const Eigen::MatrixXd a =
          jtj + (lambda * scale + 1e-12 * scale) * Eigen::MatrixXd::Identity(n, n);
      step_rad = a.ldlt().solve(jte);
      const double largest_deg = RadToDeg(step_rad.cwiseAbs().maxCoeff());
      if (largest_deg > options.max_step_deg) step_rad *= options.max_step_deg / largest_deg;
      for (int i = 0; i < n; ++i) {
        trial[static_cast<size_t>(i)] =
            sol.joints_deg[static_cast<size_t>(i)] + RadToDeg(step_rad(i));
      }
      ClipToLimits(model, trial);
      trial_e = GoalError(model, frame, goal, trial, w);
      if (trial_e.squaredNorm() < cost) {
        improved = true;
        break;
      }
      lambda *= 4.0;
    }
    if (!improved) break;  // no step lowers the error: a (local) minimum or a limit
    // Size of the step actually taken (after clipping).
    double moved_rad = 0.0;
    for (int i = 0; i < n; ++i) {
      moved_rad = std::max(moved_rad, std::abs(DegToRad(trial[static_cast<size_t>(i)] -
                                                        sol.joints_deg[static_cast<size_t>(i)])));
    }
    const double dp = (e.head<3>() - trial_e.head<3>()).norm();
    const double dr = goal.rotation ? (e.tail<3>() - trial_e.tail<3>()).norm() / w : 0.0;
    sol.joints_deg = trial;
    e = trial_e;
    cost = e.squaredNorm();
    lambda = std::max(lambda / 3.0, 1e-12);
    if (dp < options.tolerance_mm && dr < tol_rad && moved_rad < tol_rad) {
      sol.converged = true;
      break;
    }
    if (e.head<3>().norm() < 1e-3 * options.tolerance_mm &&
        (!goal.rotation || e.tail<3>().norm() / w < 1e-3 * tol_rad)) {
      sol.converged = true;
      break;
    }
  }

  sol.position_error_mm = e.head<3>().norm();
  sol.orientation_error_deg = goal.rotation ? RadToDeg(e.tail<3>().norm() / w) : 0.0;
  // At the goal already (no step can lower the error further).
  if (sol.position_error_mm < options.tolerance_mm &&
      sol.orientation_error_deg < options.tolerance_deg) {
    sol.converged = true;
  }
  for (int i = 0; i < n; ++i) {
    const kinematics::Link& l = model.links[static_cast<size_t>(i)];
    const double q = sol.joints_deg[static_cast<size_t>(i)];
    if (q <= l.joint_min_deg || q >= l.joint_max_deg) sol.joints_at_limit.push_back(i);
  }
  return sol;
}

}  // namespace calib::compensation
