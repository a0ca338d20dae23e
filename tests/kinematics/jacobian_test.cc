// Analytic identification Jacobians vs central finite differences of the FK.
#include "calib/kinematics/jacobian.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "calib/base/random.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "support/random_arm.h"

namespace calib::kinematics {
namespace {

constexpr double kR2D = 180.0 / 3.14159265358979323846;

// Central difference of the tool pose w.r.t. parameter i (step h in interface units; for
// angles h is in degrees and the derivative is converted to per radian).
Eigen::Matrix<double, 6, 1> FdColumn(const RobotModel& m, const std::vector<double>& q, int i,
                                     double h) {
  RobotModel mp = m, mm = m;
  SetParameter(mp, i, GetParameter(m, i) + h);
  SetParameter(mm, i, GetParameter(m, i) - h);
  const Eigen::Isometry3d tp = *ToolPose(mp, q);
  const Eigen::Isometry3d tm = *ToolPose(mm, q);
  Eigen::Matrix<double, 6, 1> c;
  c.head<3>() = (tp.translation() - tm.translation()) / (2 * h);
  const Eigen::AngleAxisd d(tp.linear() * tm.linear().transpose());
  c.tail<3>() = d.axis() * d.angle() / (2 * h);
  if (ParameterIsAngle(i, m.num_joints())) c *= kR2D;  // per degree -> per radian
  return c;
}

TEST(Jacobian, AnalyticColumnsMatchCentralDifferences) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-180, 180);
  double worst_rel = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = trial < 30 ? 6 : 3 + trial % 5;
    const RobotModel m = trial < 5 ? Rb5_850() : (trial < 10 ? Ur5e() : testing::RandomArm(rng, n));
    std::vector<double> q(static_cast<size_t>(m.num_joints()));
    for (double& v : q) v = u(rng);
    auto jp = ToolPoseJacobian(m, q);
    auto jpos = ToolPositionJacobian(m, q);
    ASSERT_TRUE(jp.ok());
    ASSERT_TRUE(jpos.ok());
    ASSERT_EQ(jp->cols(), NumParameters(m));
    EXPECT_LT((jp->topRows<3>() - *jpos).cwiseAbs().maxCoeff(), 1e-12);
    for (int i = 0; i < NumParameters(m); ++i) {
      const double h = ParameterIsAngle(i, m.num_joints()) ? 1e-4 : 1e-4;
      const Eigen::Matrix<double, 6, 1> fd = FdColumn(m, q, i, h);
      const Eigen::Matrix<double, 6, 1> an = jp->col(i);
      const double scale = std::max(1.0, fd.head<3>().norm());
      const double err_p = (fd.head<3>() - an.head<3>()).norm() / scale;
      const double err_r = (fd.tail<3>() - an.tail<3>()).norm();
      worst_rel = std::max(worst_rel, err_p);
      EXPECT_LT(err_p, 1e-6) << "trial " << trial << " " << ParameterName(i, m.num_joints());
      EXPECT_LT(err_r, 1e-6) << "trial " << trial << " " << ParameterName(i, m.num_joints());
    }
  }
  RecordProperty("worst_relative_position_error", std::to_string(worst_rel));
}

TEST(Jacobian, ThetaColumnsAreTheJointJacobian) {
  const RobotModel m = Rb5_850();
  std::vector<double> q = {10, -20, 30, 40, -50, 60};
  auto j = ToolPositionJacobian(m, q);
  ASSERT_TRUE(j.ok());
  for (int k = 0; k < 6; ++k) {
    std::vector<double> qp = q, qm = q;
    const double h = 1e-4;
    qp[static_cast<size_t>(k)] += h;
    qm[static_cast<size_t>(k)] -= h;
    const Eigen::Vector3d fd = (*ToolPosition(m, qp) - *ToolPosition(m, qm)) / (2 * h) * kR2D;
    EXPECT_LT((fd - j->col(5 * k + 3)).norm(), 1e-5) << "q" << k + 1;
  }
}

TEST(Jacobian, UncheckedMatchesChecked) {
  const RobotModel m = Rb5_850Table3();
  std::vector<double> q = {5, 15, -35, 80, 20, -100};
  Eigen::Vector3d p;
  PositionJacobian j;
  ToolPositionAndJacobianUnchecked(m, q.data(), &p, &j);
  EXPECT_LT((p - *ToolPosition(m, q)).norm(), 1e-12);
  EXPECT_LT((j - *ToolPositionJacobian(m, q)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Jacobian, JointCountMismatchIsAnError) {
  EXPECT_EQ(ToolPositionJacobian(Rb5_850(), std::vector<double>(7, 0.0)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace calib::kinematics
