// SolveToolPoseIk against forward kinematics: the joints it returns must put the tool where
// ToolPose (an independent computation, no Jacobian) says the target joints put it.
#include "calib/kinematics/tool_pose_ik.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "support/random_arm.h"

namespace calib::kinematics {
namespace {

// Draws joints q* (deg / mm), asks for the tool pose FK gives there from a start a few
// degrees (millimetres) away, and checks the pose FK gives at the answer.
void ExpectSolvesNearbyTargets(const RobotModel& model, std::mt19937_64& rng, int trials) {
  std::uniform_real_distribution<double> u(-1, 1);
  const int n = model.num_joints();
  for (int t = 0; t < trials; ++t) {
    std::vector<double> truth(static_cast<size_t>(n)), q(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      truth[static_cast<size_t>(k)] =
          model.links[static_cast<size_t>(k)].prismatic() ? 200 * u(rng) : 150 * u(rng);
      q[static_cast<size_t>(k)] = truth[static_cast<size_t>(k)] + 4 * u(rng);
    }
    const absl::StatusOr<Eigen::Isometry3d> target = ToolPose(model, truth);
    ASSERT_TRUE(target.ok()) << target.status();
    ASSERT_TRUE(SolveToolPoseIk(model, *target, &q)) << "trial " << t;
    const absl::StatusOr<Eigen::Isometry3d> reached = ToolPose(model, q);
    ASSERT_TRUE(reached.ok()) << reached.status();
    EXPECT_LT((reached->translation() - target->translation()).norm(), 1e-8) << "trial " << t;
    EXPECT_LT((reached->linear() - target->linear()).norm(), 1e-10) << "trial " << t;
  }
}

TEST(SolveToolPoseIk, ReachesTheRb5PosesFkGives) {
  std::mt19937_64 rng(7);
  ExpectSolvesNearbyTargets(Rb5_850(), rng, 50);
}

TEST(SolveToolPoseIk, ReachesRandomArmsWithPrismaticJoints) {
  std::mt19937_64 rng(11);
  testing::RandomArmOptions options;
  options.prismatic_probability = 0.3;
  for (int arm = 0; arm < 10; ++arm) {
    ExpectSolvesNearbyTargets(testing::RandomArm(rng, 6, options), rng, 5);
  }
}

TEST(SolveToolPoseIk, AnUnreachableTargetIsFalseAfterTheIterationLimit) {
  const RobotModel rb5 = Rb5_850();
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(5000, 0, 0);  // the arm reaches ~1 m
  std::vector<double> q(6, 10.0);
  ToolPoseIkOptions options;
  options.max_iterations = 30;
  EXPECT_FALSE(SolveToolPoseIk(rb5, far, &q, options));
}

TEST(SolveToolPoseIk, TheToleranceDecidesConvergence) {
  const RobotModel rb5 = Rb5_850();
  const std::vector<double> truth = {10, -20, 30, -40, 50, -60};
  const Eigen::Isometry3d target = *ToolPose(rb5, truth);
  std::vector<double> q = {12, -18, 33, -43, 48, -57};
  ToolPoseIkOptions one_step;
  one_step.max_iterations = 1;  // one Newton step from 3 deg away cannot reach 1e-9 mm
  EXPECT_FALSE(SolveToolPoseIk(rb5, target, &q, one_step));
  q = {12, -18, 33, -43, 48, -57};
  ToolPoseIkOptions loose = one_step;
  loose.max_iterations = 2;
  loose.position_tolerance_mm = 1e6;  // anything converges at the first check
  loose.rotation_tolerance_rad = 1e6;
  EXPECT_TRUE(SolveToolPoseIk(rb5, target, &q, loose));
  EXPECT_EQ(q, std::vector<double>({12, -18, 33, -43, 48, -57}));  // no step was needed
}

TEST(SolveToolPoseIk, AJointVectorOfTheWrongSizeIsFalse) {
  std::vector<double> q(5, 0.0);
  EXPECT_FALSE(SolveToolPoseIk(Rb5_850(), Eigen::Isometry3d::Identity(), &q));
  EXPECT_EQ(q.size(), 5u);
}

}  // namespace
}  // namespace calib::kinematics
