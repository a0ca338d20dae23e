#include "calib/planning/feasibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"
#include "candidates.h"
#include "virtual_cell.h"

namespace calib::planning {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

const double kFaceAngle = std::acos(1.0 / std::sqrt(3.0)) * 180.0 / std::numbers::pi;

TEST(ScannerFrameTest, AxesAndVolume) {
  ScannerGeometry s;
  s.position_mm = Vector3d(1000, 0, 500);
  s.look_at_mm = Vector3d(0, 0, 500);  // looking along -x of the base
  auto t = ScannerFromBase(s);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_TRUE((*t * s.position_mm).isZero(1e-9));
  EXPECT_NEAR((t->linear() * Vector3d(-1, 0, 0) - Vector3d::UnitZ()).norm(), 0, 1e-12);
  // x horizontal: perpendicular to the base z.
  EXPECT_NEAR((t->linear().transpose() * Vector3d::UnitX()).z(), 0, 1e-12);
  // The pyramid: at 700 mm the half field is 225 x 175; at 799 mm 256.8 x 199.75.
  EXPECT_TRUE(InMeasurementVolume(s, Vector3d(224, 174, 700)));
  EXPECT_FALSE(InMeasurementVolume(s, Vector3d(226, 0, 700)));
  EXPECT_FALSE(InMeasurementVolume(s, Vector3d(0, 176, 700)));
  EXPECT_TRUE(InMeasurementVolume(s, Vector3d(256, 199, 799)));
  EXPECT_FALSE(InMeasurementVolume(s, Vector3d(258, 0, 799)));
  EXPECT_FALSE(InMeasurementVolume(s, Vector3d(0, 0, 801)));
  EXPECT_FALSE(InMeasurementVolume(s, Vector3d(0, 0, 599)));
  // A vertical optical axis still gives a frame.
  s.look_at_mm = Vector3d(1000, 0, 0);
  EXPECT_TRUE(ScannerFromBase(s).ok());
  s.look_at_mm = s.position_mm;
  EXPECT_FALSE(ScannerFromBase(s).ok());
}

TEST(IncidenceTest, FacingAndAwayFromTheScanner) {
  const Vector3d scanner(0, 0, 0);
  const Vector3d apex(0, 0, 700);
  // Symmetry axis (1,1,1)/sqrt(3) along the viewing ray +z: every face at 54.74 deg.
  const Matrix3d facing =
      Eigen::Quaterniond::FromTwoVectors(Vector3d::Ones().normalized(), Vector3d::UnitZ())
          .toRotationMatrix();
  for (double a : FaceIncidencesDeg(facing, apex, scanner)) EXPECT_NEAR(a, kFaceAngle, 1e-9);
  // Turned round: every face at 180 - 54.74.
  const Matrix3d away =
      Eigen::Quaterniond::FromTwoVectors(Vector3d::Ones().normalized(), -Vector3d::UnitZ())
          .toRotationMatrix();
  for (double a : FaceIncidencesDeg(away, apex, scanner)) EXPECT_NEAR(a, 180 - kFaceAngle, 1e-9);
  // Identity: faces x = 0 and y = 0 (normals -x, -y) are seen edge-on, face z = 0
  // (normal -z, towards the scanner) head-on.
  const auto id = FaceIncidencesDeg(Matrix3d::Identity(), apex, scanner);
  EXPECT_NEAR(id[0], 90, 1e-9);
  EXPECT_NEAR(id[1], 90, 1e-9);
  EXPECT_NEAR(id[2], 0, 1e-9);
}

TEST(SegmentDistanceTest, ClosedForms) {
  // Skew perpendicular lines 5 apart.
  EXPECT_NEAR(SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 5}, {0, 1, 5}), 5, 1e-12);
  // Parallel, overlapping: 3 apart.
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {10, 0, 0}, {2, 3, 0}, {20, 3, 0}), 3, 1e-12);
  // Collinear, disjoint: gap 2.
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {5, 0, 0}), 2, 1e-12);
  // End point to segment interior.
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {10, 0, 0}, {5, 4, 0}, {5, 9, 0}), 4, 1e-12);
  // Degenerate: two points; a point and a segment.
  EXPECT_NEAR(SegmentDistance({1, 2, 3}, {1, 2, 3}, {4, 6, 3}, {4, 6, 3}), 5, 1e-12);
  EXPECT_NEAR(SegmentDistance({0, 7, 0}, {0, 7, 0}, {-5, 0, 0}, {5, 0, 0}), 7, 1e-12);
  // Crossing segments: 0.
  EXPECT_NEAR(SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}), 0, 1e-12);
}

TEST(SelfCollisionTest, FoldedChain) {
  // An open chain: segments 0 and 2 are 300 apart.
  EXPECT_EQ(SelfCollision({{0, 0, 0}, {0, 0, 300}, {300, 0, 300}, {300, 0, 0}}, 40).first, -1);
  // Folded back: segment 2 ends on segment 0.
  EXPECT_EQ(SelfCollision({{0, 0, 0}, {0, 0, 300}, {100, 0, 300}, {0, 0, 150}}, 40),
            std::make_pair(0, 2));
  // The same fold with a connecting link shorter than the capsules' diameter: neighbours.
  EXPECT_EQ(SelfCollision({{0, 0, 0}, {0, 0, 300}, {50, 0, 300}, {0, 0, 150}}, 40).first, -1);
}

TEST(SelfCollisionTest, Rb5FoldedElbow) {
  const kinematics::RobotModel rb5 = kinematics::Rb5_850();
  auto points_of = [&](const std::vector<double>& q) {
    std::vector<Vector3d> pts;
    const absl::StatusOr<std::vector<Eigen::Isometry3d>> frames = kinematics::LinkFrames(rb5, q);
    if (!frames.ok()) return pts;
    for (const Eigen::Isometry3d& f : *frames) pts.push_back(f.translation());
    pts.push_back(*kinematics::ToolPosition(rb5, q));
    return pts;
  };
  EXPECT_EQ(SelfCollision(points_of({0, 0, 80, 105, -90, 0}), 40).first, -1);  // the home pose
  // The forearm folded onto the upper arm (elbow at 170 deg).
  EXPECT_GE(SelfCollision(points_of({0, 0, 170, 0, 90, 0}), 40).first, 0);
}

// A pose of the virtual cell that passes every check, and what breaks it.
class CheckFeasibilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    options_ = testing::VirtualCellPlanOptions();
    // The home pose looks straight at the scanner (the cell is built that way).
    joints_ = {0, 0, 80, 105, -90, 0};
  }
  PlanOptions options_;
  std::vector<double> joints_;
  kinematics::RobotModel model_ = kinematics::Rb5_850();
  Matrix3d flange_to_jig_ = sim::DefaultFlangeToJig();
};

TEST_F(CheckFeasibilityTest, HomePoseIsFeasible) {
  auto f = CheckFeasibility(model_, options_, flange_to_jig_, joints_);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_TRUE(f->feasible) << f->reason;
  for (double a : f->incidence_deg) EXPECT_NEAR(a, kFaceAngle, 1e-6);
}

TEST_F(CheckFeasibilityTest, JigFacingAwayFailsTheIncidenceTest) {
  // The jig mounted the other way round: its apex points into the flange.
  const Matrix3d flipped =
      Eigen::AngleAxisd(std::numbers::pi, Vector3d::UnitX()).toRotationMatrix() * flange_to_jig_;
  auto f = CheckFeasibility(model_, options_, flipped, joints_);
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->feasible);
  EXPECT_EQ(f->failed, Infeasibility::kIncidence) << f->reason;
  // Tilting within the margin (60 - 54.74 deg) keeps it; beyond fails.
  const Matrix3d tilt_ok =
      Eigen::AngleAxisd(3 * std::numbers::pi / 180, Vector3d::UnitX()).toRotationMatrix() *
      flange_to_jig_;
  EXPECT_TRUE(CheckFeasibility(model_, options_, tilt_ok, joints_)->feasible);
  const Matrix3d tilt_bad =
      Eigen::AngleAxisd(15 * std::numbers::pi / 180, Vector3d::UnitX()).toRotationMatrix() *
      flange_to_jig_;
  EXPECT_EQ(CheckFeasibility(model_, options_, tilt_bad, joints_)->failed,
            Infeasibility::kIncidence);
}

// The gate decides at max_incidence_deg itself: a pose whose most oblique face is seen at
// w passes with max_incidence_deg = w + 0.01 and fails with w - 0.01.
TEST_F(CheckFeasibilityTest, IncidenceGateDecidesAtItsValue) {
  const Matrix3d tilted =
      Eigen::AngleAxisd(8 * std::numbers::pi / 180, Vector3d::UnitX()).toRotationMatrix() *
      flange_to_jig_;
  options_.max_incidence_deg = 89;
  auto open = CheckFeasibility(model_, options_, tilted, joints_);
  ASSERT_TRUE(open.ok()) << open.status();
  ASSERT_TRUE(open->feasible) << open->reason;
  const double worst = *std::max_element(open->incidence_deg.begin(), open->incidence_deg.end());
  ASSERT_GT(worst, 55.5);  // the tilt made one face more oblique than the untilted 54.74
  options_.max_incidence_deg = worst + 0.01;
  EXPECT_TRUE(CheckFeasibility(model_, options_, tilted, joints_)->feasible);
  options_.max_incidence_deg = worst - 0.01;
  auto closed = CheckFeasibility(model_, options_, tilted, joints_);
  ASSERT_TRUE(closed.ok());
  EXPECT_EQ(closed->failed, Infeasibility::kIncidence) << closed->reason;
}

TEST_F(CheckFeasibilityTest, ScannerTooFarFailsTheVolumeTest) {
  const Vector3d axis = (options_.scanner.look_at_mm - options_.scanner.position_mm).normalized();
  options_.scanner.position_mm -= 150 * axis;  // the apex now at 850 mm, beyond 700 + 100
  options_.scanner.look_at_mm -= 150 * axis;
  auto f = CheckFeasibility(model_, options_, flange_to_jig_, joints_);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->failed, Infeasibility::kOutsideVolume);
}

TEST_F(CheckFeasibilityTest, JointLimits) {
  model_.links[3].joint_max_deg = 100;  // q4 = 105 is outside
  auto f = CheckFeasibility(model_, options_, flange_to_jig_, joints_);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->failed, Infeasibility::kJointLimits);
  EXPECT_FALSE(CheckFeasibility(model_, options_, flange_to_jig_, {0, 0, 0}).ok());
}

TEST(IkTest, SolvesAReachablePoseAndWraps) {
  const kinematics::RobotModel rb5 = kinematics::Rb5_850();
  const std::vector<double> truth = {10, -20, 70, 100, -80, 30};
  const Eigen::Isometry3d target = *kinematics::ToolPose(rb5, truth);
  std::vector<double> q = {0, 0, 80, 105, -90, 0};
  ASSERT_TRUE(internal::SolveCandidateIk(rb5, target, &q));
  const Eigen::Isometry3d got = *kinematics::ToolPose(rb5, q);
  EXPECT_LT((got.translation() - target.translation()).norm(), 1e-4);
  EXPECT_LT((got.linear() - target.linear()).norm(), 1e-6);
  std::vector<double> w = {370, -190, 10, 0, 0, 0};
  internal::WrapJoints(rb5, &w);
  EXPECT_NEAR(w[0], 10, 1e-12);
  EXPECT_NEAR(w[1], 170, 1e-12);
}

}  // namespace
}  // namespace calib::planning
