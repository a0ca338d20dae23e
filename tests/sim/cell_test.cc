#include "calib/sim/cell.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"

namespace calib::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Cell, DefaultsArePaperCellAndDeterministic) {
  CellOptions o;
  o.seed = 3;
  auto a = SimulateCell(o);
  auto b = SimulateCell(o);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->nominal.name, "rb5-850");
  EXPECT_EQ(a->true_model.name, "rb5-850-table3");
  ASSERT_EQ(a->poses.size(), 64u);
  for (size_t i = 0; i < a->poses.size(); ++i) {
    EXPECT_EQ(a->poses[i].joints_deg, b->poses[i].joints_deg);
    EXPECT_EQ(a->poses[i].measured_apex_mm, b->poses[i].measured_apex_mm);
  }
  EXPECT_EQ(a->poses[0].pose_id, 1);
  EXPECT_EQ(a->poses[63].pose_id, 64);
  o.seed = 4;
  auto c = SimulateCell(o);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->poses[0].joints_deg, c->poses[0].joints_deg);
}

TEST(Cell, ScannerIsPlacedAtTheWorkingDistanceFromTheHomeApex) {
  auto cell = SimulateCell({});
  ASSERT_TRUE(cell.ok());
  const std::vector<double> home = {0, 0, 80, 105, -90, 0};
  const Eigen::Isometry3d tool = *kinematics::ToolPose(cell->nominal, home);
  const Eigen::Vector3d apex_s = cell->scanner_from_base * tool.translation();
  EXPECT_NEAR(apex_s.x(), 0, 1e-9);
  EXPECT_NEAR(apex_s.y(), 0, 1e-9);
  EXPECT_NEAR(apex_s.z(), 700, 1e-9);
  // The jig's symmetry axis (apex -> base) points away from the scanner, along +z.
  const Eigen::Vector3d axis = cell->scanner_from_base.linear() * tool.linear() *
                               cell->flange_to_jig * Eigen::Vector3d::Ones().normalized();
  EXPECT_NEAR(axis.z(), 1.0, 1e-12);
  // The default flange->jig rotation maps the symmetry axis to the flange +z.
  EXPECT_LT((DefaultFlangeToJig() * Eigen::Vector3d::Ones().normalized() - Eigen::Vector3d::UnitZ())
                .norm(),
            1e-12);
}

TEST(Cell, GroundTruthIsConsistentAndPosesAreValid) {
  CellOptions o;
  o.seed = 5;
  o.apex_noise_mm = 0.03;
  o.joint_noise_deg = 0.01;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok()) << cell.status();
  double s2 = 0, j2 = 0;
  int n = 0, nj = 0;
  for (const CellPose& p : cell->poses) {
    // Independent recomputation of the truth from the true joints.
    const Eigen::Isometry3d tool = *kinematics::ToolPose(cell->true_model, p.true_joints_deg);
    const Eigen::Vector3d apex_s = cell->scanner_from_base * tool.translation();
    EXPECT_LT((apex_s - p.true_apex_mm).norm(), 1e-9);
    EXPECT_LT((p.true_jig_pose.apex_mm - p.true_apex_mm).norm(), 1e-12);
    const Eigen::Matrix3d r =
        cell->scanner_from_base.linear() * tool.linear() * cell->flange_to_jig;
    EXPECT_LT((r - p.true_jig_pose.rotation).norm(), 1e-9);
    // In the field, all three faces towards the scanner.
    EXPECT_LE(std::abs(p.true_apex_mm.x()), 225.0);
    EXPECT_LE(std::abs(p.true_apex_mm.y()), 225.0);
    EXPECT_NEAR(p.true_apex_mm.z(), 700.0, 150.0);
    const Eigen::Vector3d to_scanner = -p.true_apex_mm.normalized();
    for (int f = 0; f < 3; ++f) {
      EXPECT_GE(p.true_jig_pose.FaceNormal(f).dot(to_scanner), std::cos(80 * kDeg));
    }
    // Symmetry axis within the tilt of the viewing ray (plus the true arm's small error).
    const Eigen::Vector3d axis = p.true_jig_pose.rotation * Eigen::Vector3d::Ones().normalized();
    EXPECT_GE(axis.dot(-to_scanner), std::cos(21 * kDeg));
    EXPECT_TRUE(kinematics::CheckJointLimits(cell->nominal, p.true_joints_deg).ok());
    s2 += (p.measured_apex_mm - p.true_apex_mm).squaredNorm();
    n += 3;
    for (size_t k = 0; k < 6; ++k) {
      j2 += std::pow(p.joints_deg[k] - p.true_joints_deg[k], 2);
      ++nj;
    }
  }
  // Noise levels (192 and 384 samples: within 20 %).
  EXPECT_NEAR(std::sqrt(s2 / n), 0.03, 0.006);
  EXPECT_NEAR(std::sqrt(j2 / nj), 0.01, 0.002);
}

TEST(Cell, PosesAreVaried) {
  auto cell = SimulateCell({});
  ASSERT_TRUE(cell.ok());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& p : cell->poses) {
    lo = lo.cwiseMin(p.true_apex_mm);
    hi = hi.cwiseMax(p.true_apex_mm);
  }
  EXPECT_GT(hi.x() - lo.x(), 250);
  EXPECT_GT(hi.y() - lo.y(), 250);
  EXPECT_GT(hi.z() - lo.z(), 120);
}

TEST(Cell, RendersScansOfTheJigAtItsTruePose) {
  CellOptions o;
  o.num_poses = 3;
  o.render_scans = true;
  o.scan.target_points = 3000;
  o.scan.noise_sigma_mm = 0.02;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok()) << cell.status();
  for (const auto& p : cell->poses) {
    ASSERT_TRUE(p.scan.has_value());
    const auto& scan = *p.scan;
    ASSERT_EQ(scan.labels.size(), scan.cloud.size());
    int per_face[3] = {0, 0, 0};
    for (size_t i = 0; i < scan.labels.size(); ++i) {
      const int f = scan.labels[i];
      if (f < 0 || f > 2) continue;
      ++per_face[f];
      // On face f: the point's jig coordinate f is ~0.
      const Eigen::Vector3d pj = p.true_jig_pose.rotation.transpose() *
                                 (scan.cloud.points[i].cast<double>() - p.true_apex_mm);
      EXPECT_LT(std::abs(pj[f]), 0.2) << p.pose_id;
    }
    for (int f = 0; f < 3; ++f) EXPECT_GT(per_face[f], 300) << p.pose_id << " face " << f;
  }
}

TEST(Cell, RepeatedPosesFollowTheUnchangedPoses) {
  CellOptions o;
  o.num_poses = 10;
  o.seed = 5;
  auto plain = SimulateCell(o);
  o.repeat_poses = 3;
  o.repeats = 4;
  auto rep = SimulateCell(o);
  ASSERT_TRUE(plain.ok() && rep.ok()) << rep.status();
  ASSERT_EQ(rep->poses.size(), 10u + 3u * 3u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(rep->poses[i].pose_id, plain->poses[i].pose_id);
    EXPECT_EQ(rep->poses[i].joints_deg, plain->poses[i].joints_deg);
    EXPECT_EQ(rep->poses[i].measured_apex_mm, plain->poses[i].measured_apex_mm);
  }
  // Pose by pose, then repeat by repeat: ids 11..13 repeat pose 1, 14..16 pose 2, ...
  for (size_t k = 0; k < 9; ++k) {
    const CellPose& r = rep->poses[10 + k];
    const CellPose& orig = rep->poses[k / 3];
    EXPECT_EQ(r.pose_id, static_cast<std::int32_t>(11 + k));
    EXPECT_EQ(r.joints_deg, orig.joints_deg);
    EXPECT_EQ(r.true_joints_deg, orig.true_joints_deg);
    EXPECT_EQ(r.true_apex_mm, orig.true_apex_mm);
    const double moved = (r.measured_apex_mm - orig.measured_apex_mm).norm();
    EXPECT_GT(moved, 1e-4) << r.pose_id;  // new noise (sigma 0.02 mm per axis)
    EXPECT_LT((r.measured_apex_mm - r.true_apex_mm).norm(), 0.02 * 6) << r.pose_id;
  }
  o.repeat_poses = 11;
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
  o.repeat_poses = 1;
  o.repeats = 0;
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
}

// Markers are points of the rigid flange: at a marker placed at the true tool point the
// apex is measured; every marker keeps its distance to the apex and to the others at every
// pose (|t_a - t_b|, whatever the pose); their noise has its own stream, so the rest of the
// cell is the same with and without them.
TEST(Cell, MarkersAreRigidOnTheFlangeAndLeaveTheCellUnchanged) {
  CellOptions o;
  o.num_poses = 12;
  o.apex_noise_mm = 0.0;
  CellOptions plain = o;
  o.marker_offsets_mm = {BracketMarkerTrueMm(1), BracketMarkerTrueMm(2),
                         kinematics::Rb5_850Table3().tool_mm};
  auto cell = SimulateCell(o);
  auto without = SimulateCell(plain);
  ASSERT_TRUE(cell.ok() && without.ok());
  const Eigen::Vector3d tool = cell->true_model.tool_mm;
  ASSERT_EQ(cell->poses.size(), without->poses.size());
  for (size_t k = 0; k < cell->poses.size(); ++k) {
    const CellPose& p = cell->poses[k];
    ASSERT_EQ(p.true_markers_mm.size(), 3u);
    EXPECT_EQ(p.measured_markers_mm, p.true_markers_mm);  // no noise
    EXPECT_LT((p.true_markers_mm[2] - p.true_apex_mm).norm(), 1e-9);
    for (int m = 0; m < 2; ++m) {
      EXPECT_NEAR((p.true_markers_mm[static_cast<size_t>(m)] - p.true_apex_mm).norm(),
                  (BracketMarkerTrueMm(m + 1) - tool).norm(), 1e-9);
    }
    EXPECT_NEAR((p.true_markers_mm[1] - p.true_markers_mm[0]).norm(),
                (BracketMarkerTrueMm(2) - BracketMarkerTrueMm(1)).norm(), 1e-9);
    EXPECT_EQ(p.joints_deg, without->poses[k].joints_deg);
    EXPECT_EQ(p.measured_apex_mm, without->poses[k].measured_apex_mm);
    EXPECT_TRUE(without->poses[k].true_markers_mm.empty());
  }
  // With noise: the apexes are the markerless cell's, the markers' noise is apex_noise_mm.
  o.apex_noise_mm = plain.apex_noise_mm = 0.05;
  o.num_poses = plain.num_poses = 60;
  cell = SimulateCell(o);
  without = SimulateCell(plain);
  ASSERT_TRUE(cell.ok() && without.ok());
  double sum_sq = 0;
  int n = 0;
  for (size_t k = 0; k < cell->poses.size(); ++k) {
    const CellPose& p = cell->poses[k];
    EXPECT_EQ(p.measured_apex_mm, without->poses[k].measured_apex_mm);
    for (size_t m = 0; m < 3; ++m) {
      sum_sq += (p.measured_markers_mm[m] - p.true_markers_mm[m]).squaredNorm();
      n += 3;
    }
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.05, 0.008);
  // The bracket: nominal and true offsets 0.3-0.8 mm apart per axis.
  for (int m = 1; m <= 4; ++m) {
    const Eigen::Vector3d d = BracketMarkerTrueMm(m) - BracketMarkerNominalMm(m);
    EXPECT_GE(d.cwiseAbs().maxCoeff(), 0.3);
    EXPECT_LE(d.cwiseAbs().maxCoeff(), 0.8);
  }
  o.marker_offsets_mm.assign(17, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Cell, ErrorsAreValues) {
  CellOptions o;
  o.num_poses = 0;
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.apex_noise_mm = -1;
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.true_model = kinematics::Rb5_850();
  o.true_model.links.pop_back();
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.flange_to_jig = Eigen::Matrix3d::Identity() * 2;
  EXPECT_EQ(SimulateCell(o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  // A scanner whose field (700 mm in front of it) is 4.3 m below the robot base.
  o.scanner_from_base = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 5000));
  o.num_poses = 4;  // 800 hopeless tries
  auto far = SimulateCell(o);
  EXPECT_EQ(far.status().code(), absl::StatusCode::kFailedPrecondition) << far.status();
  EXPECT_NE(far.status().message().find("valid poses"), std::string::npos);
}

}  // namespace
}  // namespace calib::sim
