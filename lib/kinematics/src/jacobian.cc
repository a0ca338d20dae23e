#include "calib/kinematics/jacobian.h"

#include <vector>

#include "calib/base/status_macros.h"
#include "internal.h"

namespace calib::kinematics {
namespace {

// Fills position (and optionally orientation) Jacobian columns.
template <int kRows>
void Fill(const RobotModel& model, const double* joints_deg, Eigen::Vector3d* p_out,
          Eigen::Matrix<double, kRows, Eigen::Dynamic>* jac,
          Eigen::Matrix3d* flange_rotation = nullptr) {
  const int n = model.num_joints();
  internal::LinkGeometry geo_stack[12];
  std::vector<internal::LinkGeometry> geo_heap;
  internal::LinkGeometry* geo = geo_stack;
  if (n > 12) {
    geo_heap.resize(static_cast<size_t>(n));
    geo = geo_heap.data();
  }
  const Eigen::Isometry3d flange = internal::WalkChain(model, joints_deg, geo);
  const Eigen::Vector3d p = flange.translation() + flange.linear() * model.tool_mm;
  if (p_out != nullptr) *p_out = p;
  if (flange_rotation != nullptr) *flange_rotation = flange.linear();
  jac->setZero(kRows, NumParameters(n));
  for (int i = 0; i < n; ++i) {
    const internal::LinkGeometry& g = geo[i];
    const int c = 5 * i;
    jac->template block<3, 1>(0, c + 0) = g.x_mid;                       // a
    jac->template block<3, 1>(0, c + 1) = g.x_mid.cross(p - g.o);        // alpha
    jac->template block<3, 1>(0, c + 2) = g.z_prev;                      // d
    jac->template block<3, 1>(0, c + 3) = g.z_prev.cross(p - g.o_prev);  // theta
    jac->template block<3, 1>(0, c + 4) = g.y.cross(p - g.o);            // beta
    if constexpr (kRows == 6) {
      jac->template block<3, 1>(3, c + 1) = g.x_mid;
      jac->template block<3, 1>(3, c + 3) = g.z_prev;
      jac->template block<3, 1>(3, c + 4) = g.y;
    }
  }
  jac->template block<3, 3>(0, 5 * n) = flange.linear();
}

// Fill after checking the joints (count, finite values).
template <int kRows>
absl::StatusOr<Eigen::Matrix<double, kRows, Eigen::Dynamic>> Checked(
    const RobotModel& model, absl::Span<const double> joints_deg) {
  RETURN_IF_ERROR(internal::CheckJoints(model, joints_deg));
  Eigen::Matrix<double, kRows, Eigen::Dynamic> j;
  Fill<kRows>(model, joints_deg.data(), nullptr, &j);
  return j;
}

}  // namespace

void ToolPositionAndJacobianUnchecked(const RobotModel& model, const double* joints_deg,
                                      Eigen::Vector3d* position_mm, PositionJacobian* jacobian) {
  Fill<3>(model, joints_deg, position_mm, jacobian);
}

void ToolPoseAndJacobianUnchecked(const RobotModel& model, const double* joints_deg,
                                  Eigen::Isometry3d* pose, PoseJacobian* jacobian) {
  Eigen::Vector3d p;
  Eigen::Matrix3d r;
  Fill<6>(model, joints_deg, &p, jacobian, &r);
  pose->setIdentity();
  pose->linear() = r;
  pose->translation() = p;
}

absl::StatusOr<PositionJacobian> ToolPositionJacobian(const RobotModel& model,
                                                      absl::Span<const double> joints_deg) {
  return Checked<3>(model, joints_deg);
}

absl::StatusOr<PoseJacobian> ToolPoseJacobian(const RobotModel& model,
                                              absl::Span<const double> joints_deg) {
  return Checked<6>(model, joints_deg);
}

}  // namespace calib::kinematics
