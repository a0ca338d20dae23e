#include "calib/kinematics/tool_pose_ik.h"

#include <Eigen/Cholesky>

#include "calib/base/rotation.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"

namespace calib::kinematics {

bool SolveToolPoseIk(const RobotModel& model, const Eigen::Isometry3d& target,
                     std::vector<double>* joints, const ToolPoseIkOptions& options) {
  const int n = model.num_joints();
  if (static_cast<int>(joints->size()) != n) return false;
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::Isometry3d t = ToolPoseUnchecked(model, joints->data());
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.translation() - t.translation();
    e.tail<3>() = base::RotationVector(target.linear() * t.linear().transpose());
    if (e.head<3>().norm() < options.position_tolerance_mm &&
        e.tail<3>().norm() < options.rotation_tolerance_rad) {
      return true;
    }
    absl::StatusOr<PoseJacobian> jp = ToolPoseJacobian(model, *joints);
    if (!jp.ok()) return false;
    Eigen::MatrixXd jq(6, n);
    // Joint columns: per radian (revolute), per metre (prismatic, so a step of 0.3 is 300 mm).
    for (int k = 0; k < n; ++k) {
      jq.col(k) = jp->col(JointParameterIndex(model, k));
      if (model.links[static_cast<size_t>(k)].prismatic()) jq.col(k) *= 1000.0;
    }
    // Position rows in metres, comparable with radians.
    Eigen::Matrix<double, 6, 1> w;
    w << 1e-3, 1e-3, 1e-3, 1, 1, 1;
    const Eigen::MatrixXd a = w.asDiagonal() * jq;
    const Eigen::VectorXd b = w.asDiagonal() * e;
    Eigen::MatrixXd h = a.transpose() * a;
    h.diagonal().array() += 1e-6;
    Eigen::VectorXd dq = h.ldlt().solve(a.transpose() * b);
    const double max_step = 0.3;  // rad (or m) per iteration
    if (dq.cwiseAbs().maxCoeff() > max_step) dq *= max_step / dq.cwiseAbs().maxCoeff();
    for (int k = 0; k < n; ++k) {
      const bool prismatic = model.links[static_cast<size_t>(k)].prismatic();
      (*joints)[static_cast<size_t>(k)] += prismatic ? 1000.0 * dq[k] : RadToDeg(dq[k]);
    }
  }
  return false;
}

}  // namespace calib::kinematics
