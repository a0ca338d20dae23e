// Compensation against the virtual cell's true arm (lib/sim: the paper's Table 3 RB5-850,
// preset rb5-850-table3), on held-out targets, after the best rigid fit of the frame
// (distances leave the base frame free). The fit is computed here (Horn's closed form with
// an SVD, tests/support/rigid_fit.h), independently of the library's Eigen::umeyama.
#include "calib/compensation/compensate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/compensation/euler_angles.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"
#include "support/rigid_fit.h"

namespace calib::compensation {
namespace {

using ErrorFigures = ::calib::testing::RigidFitErrors;
using ::calib::testing::ErrorsAfterRigidFit;

sim::VirtualCell Cell(std::uint64_t seed, int poses) {
  sim::CellOptions o;
  o.seed = seed;
  o.num_poses = poses;
  o.apex_noise_mm = 0.02;
  auto cell = sim::SimulateCell(o);
  EXPECT_TRUE(cell.ok()) << cell.status();
  return *cell;
}

kinematics::RobotModel CalibratedOnTheCell() {
  const sim::VirtualCell cell = Cell(1, 64);
  std::vector<calibration::Observation> obs;
  for (const sim::CellPose& p : cell.poses) {
    calibration::Observation o;
    o.pose_id = p.pose_id;
    o.joints_deg = p.joints_deg;
    o.apex_mm = p.measured_apex_mm;
    obs.push_back(o);
  }
  auto r = calibration::Calibrate(cell.nominal, obs);
  EXPECT_TRUE(r.ok()) << r.status();
  return r->calibrated_model;
}

// Held-out targets: the joints of another cell's poses (another seed), as nominal joint sets.
std::vector<Target> HeldOutJointTargets() {
  std::vector<Target> targets;
  for (const sim::CellPose& p : Cell(2, 30).poses) targets.push_back(Target{p.joints_deg, {}, {}});
  return targets;
}

struct BeforeAfter {
  ErrorFigures nominal_joints;
  ErrorFigures corrected_joints;
};

// True-arm tool points at the nominal and at the corrected joints vs the nominal targets.
BeforeAfter TrueArmErrors(const std::vector<Target>& targets, const CompensationResult& r) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const kinematics::RobotModel truth = kinematics::Rb5_850Table3();
  std::vector<Eigen::Vector3d> goal, at_nominal, at_corrected;
  for (size_t k = 0; k < targets.size(); ++k) {
    goal.push_back(*kinematics::ToolPosition(nominal, r.targets[k].nominal_joints_deg));
    at_nominal.push_back(*kinematics::ToolPosition(truth, r.targets[k].nominal_joints_deg));
    at_corrected.push_back(*kinematics::ToolPosition(truth, r.targets[k].corrected_joints_deg));
  }
  return {ErrorsAfterRigidFit(at_nominal, goal), ErrorsAfterRigidFit(at_corrected, goal)};
}

TEST(Compensate, TrueArmErrorDropsOnHeldOutTargets) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const kinematics::RobotModel calibrated = CalibratedOnTheCell();
  const std::vector<Target> targets = HeldOutJointTargets();
  auto r = Compensate(nominal, calibrated, targets, CompensationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->targets.size(), targets.size());
  for (const TargetResult& t : r->targets) {
    EXPECT_TRUE(t.reachable) << t.reason;
    EXPECT_LT(t.residual_mm, 1e-4);
    EXPECT_LT(t.residual_deg, 1e-4);
  }
  const BeforeAfter e = TrueArmErrors(targets, *r);
  std::printf(
      "true arm, %zu held-out targets: nominal joints mean %.4f max %.4f mm, corrected "
      "mean %.4f max %.4f mm\n",
      targets.size(), e.nominal_joints.mean_mm, e.nominal_joints.max_mm, e.corrected_joints.mean_mm,
      e.corrected_joints.max_mm);
  EXPECT_GT(e.nominal_joints.mean_mm, 0.5);  // the Table 3 arm is off by about a millimetre
  EXPECT_LT(e.corrected_joints.mean_mm, 0.2 * e.nominal_joints.mean_mm);
  EXPECT_LT(e.corrected_joints.max_mm, 0.2 * e.nominal_joints.max_mm);
}

// With the true arm as the "calibrated" model the corrected joints put the true arm exactly
// on the targets (up to the rigid frame), whatever the alignment.
TEST(Compensate, ThePerfectModelCompensatesExactly) {
  const std::vector<Target> targets = HeldOutJointTargets();
  for (FrameAlignment alignment : {FrameAlignment::kRigidFit, FrameAlignment::kNone}) {
    CompensationOptions o;
    o.alignment = alignment;
    auto r = Compensate(kinematics::Rb5_850(), kinematics::Rb5_850Table3(), targets, o);
    ASSERT_TRUE(r.ok()) << r.status();
    for (const TargetResult& t : r->targets) EXPECT_TRUE(t.reachable) << t.reason;
    const BeforeAfter e = TrueArmErrors(targets, *r);
    EXPECT_GT(e.nominal_joints.mean_mm, 0.5);
    EXPECT_LT(e.corrected_joints.max_mm, 1e-5);
  }
}

// The filtered target is the nominal model's pose of the corrected joints, in the documented
// Euler convention.
TEST(Compensate, FilteredTargetIsTheNominalPoseOfTheCorrectedJoints) {
  const std::vector<Target> targets = HeldOutJointTargets();
  auto r = Compensate(kinematics::Rb5_850(), kinematics::Rb5_850Table3(), targets, {});
  ASSERT_TRUE(r.ok()) << r.status();
  for (const TargetResult& t : r->targets) {
    const Eigen::Isometry3d pose =
        *kinematics::ToolPose(kinematics::Rb5_850(), t.corrected_joints_deg);
    EXPECT_LT((pose.translation() - t.filtered_position_mm).norm(), 1e-9);
    EXPECT_TRUE(FromEulerXyzDeg(t.filtered_rotation_deg).isApprox(pose.linear(), 1e-9));
  }
}

// Position targets with a seed: the nominal solution reaches the position, the corrected
// joints put the true arm there, and each seed's elbow branch is kept.
TEST(Compensate, PositionTargetsKeepTheSeedsBranch) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const kinematics::RobotModel truth = kinematics::Rb5_850Table3();
  const std::vector<double> q_up = {10, -20, 70, 100, -80, 15};
  const Eigen::Vector3d x = *kinematics::ToolPosition(nominal, q_up);
  // The other elbow solution of the same point: q3 -> -q3 with q2 moved to keep the wrist
  // centre roughly in place; a rough seed is enough.
  const std::vector<double> seed_up = {13, -24, 66, 104, -84, 12};
  const std::vector<double> seed_down = {10, 50, -70, 170, -80, 15};
  std::vector<Target> targets = {Target{seed_up, x, {}}, Target{seed_down, x, {}}};
  auto r = Compensate(nominal, truth, targets, {});
  ASSERT_TRUE(r.ok()) << r.status();
  for (size_t k = 0; k < 2; ++k) {
    const TargetResult& t = r->targets[k];
    ASSERT_TRUE(t.reachable) << k << ": " << t.reason;
    EXPECT_LT((*kinematics::ToolPosition(nominal, t.nominal_joints_deg) - x).norm(), 1e-4);
    EXPECT_EQ(t.nominal_joints_deg[2] > 0, targets[k].joints_deg[2] > 0) << k;
    EXPECT_EQ(t.corrected_joints_deg[2] > 0, t.nominal_joints_deg[2] > 0) << k;
    EXPECT_EQ(t.residual_deg, 0.0);
  }
  // Two different configurations; the true arm at each corrected set is at the same point
  // of its frame as the nominal promised, up to the (shared) frame fit: compare the frame
  // fit's image.
  EXPECT_GT(std::abs(r->targets[0].corrected_joints_deg[2] - r->targets[1].corrected_joints_deg[2]),
            60.0);
  const Eigen::Isometry3d& f = r->frame.nominal_from_calibrated;
  for (const TargetResult& t : r->targets) {
    EXPECT_LT((f * *kinematics::ToolPosition(truth, t.corrected_joints_deg) - x).norm(), 1e-4);
  }
}

TEST(Compensate, PoseTargetWithOrientation) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const std::vector<double> q = {-15, -5, 85, 90, -95, 30};
  const Eigen::Isometry3d pose = *kinematics::ToolPose(nominal, q);
  Target t{{-12, -8, 88, 86, -92, 27}, pose.translation(), ToEulerXyzDeg(pose.linear())};
  auto r = Compensate(nominal, kinematics::Rb5_850Table3(), std::vector<Target>{t}, {});
  ASSERT_TRUE(r.ok()) << r.status();
  const TargetResult& res = r->targets[0];
  ASSERT_TRUE(res.reachable) << res.reason;
  for (size_t i = 0; i < 6; ++i) EXPECT_NEAR(res.nominal_joints_deg[i], q[i], 1e-4) << i;
  const Eigen::Isometry3d got =
      r->frame.nominal_from_calibrated *
      *kinematics::ToolPose(kinematics::Rb5_850Table3(), res.corrected_joints_deg);
  EXPECT_LT((got.translation() - pose.translation()).norm(), 1e-4);
  EXPECT_TRUE(got.linear().isApprox(pose.linear(), 1e-6));
}

TEST(Compensate, UnreachableTargetsAreFlaggedWithAReason) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  kinematics::RobotModel limited = nominal;
  const std::vector<double> q = {10, -20, 70, 100, -80, 15};
  // Every joint pinned at its nominal value: no correction is possible.
  for (size_t i = 0; i < 6; ++i) {
    limited.links[i].joint_min_deg = q[i] - 1e-3;
    limited.links[i].joint_max_deg = q[i] + 1e-3;
  }
  std::vector<Target> targets = {
      Target{q, Eigen::Vector3d(3000, 0, 0), {}},  // 3 m away: out of reach
      Target{q, {}, {}},                           // corrections blocked by the limits
      Target{{0, 0, 400, 0, 0, 0}, {}, {}},        // nominal joints outside the limits
  };
  // targets[k] alone, compensated with `model` as the nominal model.
  const auto compensate_one = [&](const kinematics::RobotModel& model, size_t k) {
    return Compensate(model, kinematics::Rb5_850Table3(),
                      absl::MakeConstSpan(targets).subspan(k, 1), {});
  };
  auto far = compensate_one(nominal, 0);
  ASSERT_TRUE(far.ok()) << far.status();
  EXPECT_FALSE(far->targets[0].reachable);
  EXPECT_NE(far->targets[0].reason.find("nominal model does not reach"), std::string::npos)
      << far->targets[0].reason;
  // Its filtered target is still the nominal pose of the joints returned.
  EXPECT_LT((*kinematics::ToolPosition(nominal, far->targets[0].corrected_joints_deg) -
             far->targets[0].filtered_position_mm)
                .norm(),
            1e-9);

  auto pinned = compensate_one(limited, 1);
  ASSERT_TRUE(pinned.ok()) << pinned.status();
  const TargetResult& p = pinned->targets[0];
  EXPECT_FALSE(p.reachable);
  EXPECT_NE(p.reason.find("joint limit"), std::string::npos) << p.reason;
  EXPECT_GT(p.residual_mm, 0.01);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_GE(p.corrected_joints_deg[i], limited.links[i].joint_min_deg);
    EXPECT_LE(p.corrected_joints_deg[i], limited.links[i].joint_max_deg);
  }

  kinematics::RobotModel narrow = nominal;
  narrow.links[2].joint_max_deg = 150;
  auto outside = compensate_one(narrow, 2);
  ASSERT_TRUE(outside.ok()) << outside.status();
  EXPECT_FALSE(outside->targets[0].reachable);
  EXPECT_NE(outside->targets[0].reason.find("q3 = 400"), std::string::npos)
      << outside->targets[0].reason;
}

// The orientation residual alone makes a target unreachable: one step of at most 0.001 deg
// from the nominal joints leaves the Table 3 arm about as far from the nominal tool pose
// as it starts (mm, and tenths of a degree); with the position limit opened to 1000 mm
// only the orientation limit (0.001 deg) can refuse it.
TEST(Compensate, TheOrientationResidualAloneMakesATargetUnreachable) {
  CompensationOptions o;
  o.alignment = FrameAlignment::kNone;
  o.max_iterations = 1;
  o.max_step_deg = 1e-3;
  o.residual_limit_mm = 1000;
  const std::vector<double> q = {-15, -5, 85, 90, -95, 30};
  auto r = Compensate(kinematics::Rb5_850(), kinematics::Rb5_850Table3(),
                      std::vector<Target>{Target{q, {}, {}}}, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const TargetResult& res = r->targets[0];
  EXPECT_FALSE(res.reachable);
  EXPECT_NE(res.reason.find("cannot reach"), std::string::npos) << res.reason;
  EXPECT_LE(res.residual_mm, o.residual_limit_mm);
  EXPECT_GT(res.residual_deg, 0.05);
}

TEST(Compensate, AWrongRequestIsAnError) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const std::vector<double> q = {10, -20, 70, 100, -80, 15};
  std::vector<Target> targets = {Target{q, {}, {}}, Target{{1, 2, 3}, {}, {}}};
  auto r = Compensate(nominal, nominal, targets, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("target 2"), std::string::npos) << r.status();

  kinematics::RobotModel five = nominal;
  five.links.pop_back();
  r = Compensate(nominal, five, std::vector<Target>{Target{q, {}, {}}}, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);

  CompensationOptions bad;
  bad.max_iterations = 0;
  r = Compensate(nominal, nominal, std::vector<Target>{Target{q, {}, {}}}, bad);
  EXPECT_NE(r.status().message().find("max_iterations"), std::string::npos) << r.status();

  r = Compensate(nominal, nominal, std::vector<Target>{Target{q, Eigen::Vector3d(NAN, 0, 0), {}}},
                 {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace calib::compensation
