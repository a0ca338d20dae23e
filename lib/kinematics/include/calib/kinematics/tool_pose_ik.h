// Inverse kinematics of the tool pose by damped Newton steps: the joint values that put the
// tool point at a position with the flange at an orientation. The simulator uses it to
// drive the virtual arm to the poses it draws and the planner to turn a candidate jig pose
// into joints. It knows no joint limits and keeps no branch: the solution is the one the
// steps reach from the start values. Compensation, which must stay inside the limits and
// on the nominal solution's branch, has its own solver (calib/compensation/
// inverse_kinematics.h).
#ifndef CALIB_KINEMATICS_TOOL_POSE_IK_H_
#define CALIB_KINEMATICS_TOOL_POSE_IK_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "calib/kinematics/robot_model.h"

namespace calib::kinematics {

struct ToolPoseIkOptions {
  // Newton steps at the most.
  int max_iterations = 200;
  // Converged when the tool point is within position_tolerance_mm of the target and the
  // flange rotation within rotation_tolerance_rad (rotation-vector norm) of it.
  double position_tolerance_mm = 1e-9;
  double rotation_tolerance_rad = 1e-12;
};

// Moves `joints` (deg for revolute joints, mm for prismatic ones, one per joint of `model`;
// the start values on entry) until the tool point of `model` is at target.translation()
// and its flange rotation is target.linear() (both in the base frame). Each step solves
// the position rows in metres against the rotation rows in radians, damped by 1e-6, and
// is cut to 0.3 rad (300 mm) in its largest joint. True when it converged within
// max_iterations; false otherwise (the joints then hold the last iterate) or when the
// model's Jacobian cannot be formed.
bool SolveToolPoseIk(const RobotModel& model, const Eigen::Isometry3d& target,
                     std::vector<double>* joints, const ToolPoseIkOptions& options = {});

}  // namespace calib::kinematics

#endif  // CALIB_KINEMATICS_TOOL_POSE_IK_H_
