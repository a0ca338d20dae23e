#include "calib/compensation/inverse_kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <vector>

#include "calib/compensation/frame_alignment.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "support/rigid_fit.h"

namespace calib::compensation {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d SomeFrame() {
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  f.translation() = Eigen::Vector3d(12, -7, 30);
  return f;
}

// Central differences of the world tool pose: position per rad, and the rotation vector of
// R(q + h) R(q - h)^T per rad.
TEST(JointJacobian, MatchesFiniteDifferences) {
  const kinematics::RobotModel m = kinematics::Rb5_850Table3();
  const Eigen::Isometry3d frame = SomeFrame();
  const std::vector<double> q = {12, -30, 75, 100, -80, 25};
  auto j = JointJacobian(m, frame, q);
  ASSERT_TRUE(j.ok()) << j.status();
  const double h_deg = 1e-4;
  for (int i = 0; i < 6; ++i) {
    std::vector<double> qp = q, qm = q;
    qp[static_cast<size_t>(i)] += h_deg;
    qm[static_cast<size_t>(i)] -= h_deg;
    const Eigen::Isometry3d tp = frame * *kinematics::ToolPose(m, qp);
    const Eigen::Isometry3d tm = frame * *kinematics::ToolPose(m, qm);
    const Eigen::Vector3d dp = (tp.translation() - tm.translation()) / (2 * h_deg * kDeg);
    const Eigen::AngleAxisd dr(tp.linear() * tm.linear().transpose());
    const Eigen::Vector3d drv = dr.axis() * dr.angle() / (2 * h_deg * kDeg);
    EXPECT_LT((j->col(i).head<3>() - dp).norm(), 1e-5 * (1 + dp.norm())) << "joint " << i;
    EXPECT_LT((j->col(i).tail<3>() - drv).norm(), 1e-6) << "joint " << i;
  }
}

TEST(SolveInverseKinematics, ReachesAPoseOfTheSameModel) {
  const kinematics::RobotModel m = kinematics::Rb5_850Table3();
  const Eigen::Isometry3d frame = SomeFrame();
  const std::vector<double> truth = {5, -10, 80, 95, -85, 10};
  const Eigen::Isometry3d pose = frame * *kinematics::ToolPose(m, truth);
  PoseGoal goal{pose.translation(), pose.linear()};
  const std::vector<double> start = {8, -14, 83, 91, -80, 14};
  auto sol = SolveInverseKinematics(m, frame, goal, start, CompensationOptions{});
  ASSERT_TRUE(sol.ok()) << sol.status();
  EXPECT_TRUE(sol->converged);
  EXPECT_LT(sol->position_error_mm, 1e-6);
  EXPECT_LT(sol->orientation_error_deg, 1e-6);
  // A full pose of a 6-joint arm near the start: the start's solution, the true joints.
  for (size_t i = 0; i < 6; ++i) EXPECT_NEAR(sol->joints_deg[i], truth[i], 1e-5) << i;
  // Independently: the solution's forward kinematics is the goal.
  const Eigen::Isometry3d got = frame * *kinematics::ToolPose(m, sol->joints_deg);
  EXPECT_LT((got.translation() - pose.translation()).norm(), 1e-6);
}

TEST(SolveInverseKinematics, KeepsJointLimits) {
  kinematics::RobotModel m = kinematics::Rb5_850();
  const std::vector<double> truth = {5, -10, 80, 95, -85, 10};
  const Eigen::Isometry3d pose = *kinematics::ToolPose(m, truth);
  // q3 may not go above 78 deg: the pose needs 80.
  m.links[2].joint_max_deg = 78.0;
  const std::vector<double> start = {5, -10, 70, 95, -85, 10};
  auto sol = SolveInverseKinematics(m, Eigen::Isometry3d::Identity(),
                                    PoseGoal{pose.translation(), pose.linear()}, start,
                                    CompensationOptions{});
  ASSERT_TRUE(sol.ok()) << sol.status();
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_GE(sol->joints_deg[i], m.links[i].joint_min_deg);
    EXPECT_LE(sol->joints_deg[i], m.links[i].joint_max_deg);
  }
  EXPECT_GT(sol->position_error_mm + sol->orientation_error_deg, 1e-3);
  ASSERT_EQ(sol->joints_at_limit.size(), 1u);
  EXPECT_EQ(sol->joints_at_limit[0], 2);
}

TEST(SolveInverseKinematics, RejectsAStartOutsideTheLimits) {
  const kinematics::RobotModel m = kinematics::Rb5_850();
  auto sol = SolveInverseKinematics(m, Eigen::Isometry3d::Identity(), PoseGoal{},
                                    std::vector<double>{0, 0, 400, 0, 0, 0}, CompensationOptions{});
  EXPECT_EQ(sol.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(sol.status().message().find("q3"), std::string::npos) << sol.status();
}

// The fit of a model onto itself is the identity; onto the Table 3 arm it is the Kabsch
// solution computed here with an SVD of the cross-covariance (independent of Eigen::umeyama).
TEST(FitCalibratedFrame, MatchesAnIndependentKabsch) {
  const kinematics::RobotModel nom = kinematics::Rb5_850();
  const kinematics::RobotModel cal = kinematics::Rb5_850Table3();
  auto self = FitCalibratedFrame(nom, nom, 50, 3);
  ASSERT_TRUE(self.ok()) << self.status();
  EXPECT_TRUE(self->nominal_from_calibrated.isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  EXPECT_LT(self->rms_mm, 1e-9);

  auto fit = FitCalibratedFrame(nom, cal, 50, 3);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const auto qs = SampleJointSets(nom, 50, 3);
  std::vector<Eigen::Vector3d> a, b;
  for (const auto& q : qs) {
    for (size_t i = 0; i < q.size(); ++i) {
      ASSERT_GE(q[i], -180.0);
      ASSERT_LE(q[i], 180.0);
    }
    a.push_back(*kinematics::ToolPosition(cal, q));
    b.push_back(*kinematics::ToolPosition(nom, q));
  }
  const testing::RigidFit expected = testing::FitRigid(a, b);
  EXPECT_TRUE(fit->nominal_from_calibrated.linear().isApprox(expected.rotation, 1e-9));
  EXPECT_LT((fit->nominal_from_calibrated.translation() - expected.translation).norm(), 1e-7);
  EXPECT_GT(fit->rms_mm, 0.1);  // the two arms do differ in shape
  EXPECT_GE(fit->max_mm, fit->rms_mm);
}

}  // namespace
}  // namespace calib::compensation
