// calib::kinematics identification Jacobians: derivatives of the tool point (and of the
// tool frame's orientation) with respect to the 5n + 3 model parameters (robot_model.h),
// in closed form (method.md 3.3, Eq. 8). With o, x, y, z the origins and axes of the
// intermediate frames of link i and p the tool point (all in the base frame):
//
//     theta_i: z_{i-1} x (p - o_{i-1})      d_i: z_{i-1}
//     a_i:     x'_i (x after Rot_z)         alpha_i: x'_i x (p - o_i)
//     beta_i:  y_i x (p - o_i)              tool_x/y/z: the flange's x / y / z axis
//
// Units: position rows are mm per mm for lengths and mm per RADIAN for angles (alpha,
// theta, beta). The orientation rows of the pose Jacobian are the small rotation (a
// rotation vector, radians, base frame) per unit parameter: the axis for an angle, zero
// for a length. A change dphi moves the tool point by J dphi to first order.
//
// The columns of JointParameterIndex (theta_i of a revolute joint, d_i of a prismatic one)
// are also the joint Jacobian (d/dq_i == d/dtheta_i, resp. d/dd_i). The frames include the
// model's base transform (robot_model.h).
#ifndef CALIB_KINEMATICS_JACOBIAN_H_
#define CALIB_KINEMATICS_JACOBIAN_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "calib/kinematics/robot_model.h"

namespace calib::kinematics {

using PositionJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using PoseJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// 3 x (5n+3). InvalidArgument on a joint count mismatch or non-finite joints.
absl::StatusOr<PositionJacobian> ToolPositionJacobian(const RobotModel& model,
                                                      absl::Span<const double> joints_deg);
// 6 x (5n+3): rows 0-2 position, rows 3-5 orientation (rotation vector).
absl::StatusOr<PoseJacobian> ToolPoseJacobian(const RobotModel& model,
                                              absl::Span<const double> joints_deg);

// Unchecked hot-loop variant: writes the tool point to `position_mm` and the 3 x (5n+3)
// position Jacobian to `jacobian` (resized). `joints_deg` must have num_joints() values.
void ToolPositionAndJacobianUnchecked(const RobotModel& model, const double* joints_deg,
                                      Eigen::Vector3d* position_mm, PositionJacobian* jacobian);
// The same for the pose: the tool pose (the tool point, the flange's orientation) and the
// pose Jacobian.
void ToolPoseAndJacobianUnchecked(const RobotModel& model, const double* joints_deg,
                                  Eigen::Isometry3d* pose, PoseJacobian* jacobian);

}  // namespace calib::kinematics

#endif  // CALIB_KINEMATICS_JACOBIAN_H_
