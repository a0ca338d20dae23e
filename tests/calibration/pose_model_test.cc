// The full-pose model (MeasurementModel::kPose): the residuals' Jacobian against central
// differences of the residuals themselves, recovery of the simulated truth (arm, scanner
// transform, jig mounting) from noise-free poses, what orientations identify beyond
// distances and positions, and the input errors.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "calib/base/units.h"
#include "calib/calibration/calibrate.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/robot_model.h"
#include "fixture.h"
#include "jacobian_check.h"
#include "problem.h"

namespace calib::calibration {
namespace {

using testing::PaperCell;
using testing::PaperSplit;
using testing::ToObservations;

// The k in {0, 1, 2} with a == b * cycle^k (the jig's axes relabelled k times), -1 if none.
int Relabelling(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double tolerance) {
  Eigen::Matrix3d cycle;
  cycle << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  Eigen::Matrix3d m = b;
  for (int k = 0; k < 3; ++k, m = m * cycle) {
    if ((a - m).norm() < tolerance) return k;
  }
  return -1;
}

int IdentifiedCount(const CalibrationResult& r) {
  int n = 0;
  for (const ParameterReport& p : r.parameters) n += p.identified ? 1 : 0;
  return n;
}

TEST(PoseModel, JacobianMatchesCentralDifferences) {
  const sim::VirtualCell cell = PaperCell(5, 0.02, 12);
  std::vector<Observation> obs = ToObservations(cell);
  // Measured orientations a little off the model's, so the residuals (and the log map's
  // Jacobian) are not at zero.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.02);
  for (Observation& o : obs) {
    const Eigen::Vector3d w(g(rng), g(rng), g(rng));
    *o.orientation =
        Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * *o.orientation;
  }
  std::vector<int> poses(obs.size());
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = static_cast<int>(i);
  const internal::Problem problem = internal::MakeProblem(
      obs, poses, PairMode::kAllPairs, MeasurementModel::kPose, /*weight mm/deg=*/2.0);
  internal::State state;
  state.robot = cell.true_model;
  internal::InitialTransform(problem, &state);
  // Away from the initial guess in every block.
  state.rotation = Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 2, 3).normalized()) * state.rotation;
  state.translation += Eigen::Vector3d(3, -2, 5);
  state.jig_rotation =
      state.jig_rotation * Eigen::AngleAxisd(0.2, Eigen::Vector3d(-1, 0, 2).normalized());
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  internal::Evaluate(problem, state, &r, &j);
  ASSERT_EQ(j.rows(), 6 * static_cast<int>(obs.size()));
  testing::ExpectJacobianMatchesCentralDifferences(problem, state, j, "pose model");
}

// Noise-free poses of the paper cell (true arm = Table 3): the pose model reproduces every
// measured position and orientation, finds the simulator's scanner transform and jig
// mounting, and identifies more parameters than the position model (orientations see the
// joint offsets that positions cannot separate from the tool point).
TEST(PoseModel, RecoversTheTruthAndIdentifiesMoreThanPositions) {
  const sim::VirtualCell cell = PaperCell(3, 0.0);
  std::vector<Observation> obs = ToObservations(cell);
  // As the feature step reports them: each pose's axes in one of the three cyclic
  // labellings of the symmetric jig (seeded).
  Eigen::Matrix3d cycle;
  cycle << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  std::mt19937_64 rng(9);
  for (Observation& o : obs) {
    for (int k = static_cast<int>(rng() % 3); k > 0; --k) *o.orientation = *o.orientation * cycle;
  }
  CalibrationOptions o = PaperSplit();
  o.model = MeasurementModel::kPosition;
  auto position = Calibrate(cell.nominal, obs, o);
  o.model = MeasurementModel::kPose;
  auto pose = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(position.ok()) << position.status();
  ASSERT_TRUE(pose.ok()) << pose.status();
  EXPECT_TRUE(pose->converged) << pose->termination_reason;
  ASSERT_TRUE(pose->diagnostics.scanner_from_base && pose->diagnostics.flange_to_jig);
  const Eigen::Isometry3d& t = *pose->diagnostics.scanner_from_base;
  const Eigen::Matrix3d& jig = *pose->diagnostics.flange_to_jig;
  // The jig frame is found up to the symmetry: one labelling, the same for every pose.
  const int k = Relabelling(jig, cell.flange_to_jig, 1e-6);
  EXPECT_GE(k, 0) << "the jig rotation is not the simulator's in any labelling";
  for (const auto& p : cell.poses) {
    const Eigen::Isometry3d tool = *kinematics::ToolPose(pose->calibrated_model, p.joints_deg);
    EXPECT_LT((t * tool.translation() - p.true_apex_mm).norm(), 1e-6) << p.pose_id;
    const Eigen::Matrix3d model = t.linear() * tool.linear() * jig;
    EXPECT_EQ(Relabelling(model, p.true_jig_pose.rotation, 1e-8), k) << p.pose_id;
  }
  EXPECT_LT((t.matrix() - cell.scanner_from_base.matrix()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT(IdentifiedCount(*pose), IdentifiedCount(*position));
  std::string extra;
  for (const ParameterReport& p : pose->parameters) {
    const ParameterReport* q = position->Find(p.name);
    if (p.identified && q != nullptr && !q->identified) extra += p.name + " ";
  }
  std::cout << "identified by the pose model, not by the position model: " << extra << "\n";
  EXPECT_LT(pose->stats.test_after.max_abs_mm, 1e-6);
}

// With noise on the apexes and the orientations, the identified arm generalises to
// held-out poses at least as well as the distance model's.
TEST(PoseModel, NoisyDataGeneralises) {
  const sim::VirtualCell cell = PaperCell(4, 0.02);
  std::vector<Observation> obs = ToObservations(cell);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 0.02 * kDegToRad);
  for (Observation& o : obs) {
    const Eigen::Vector3d w(g(rng), g(rng), g(rng));
    *o.orientation =
        Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * *o.orientation;
  }
  CalibrationOptions o = PaperSplit();
  auto distance = Calibrate(cell.nominal, obs, o);
  o.model = MeasurementModel::kPose;
  auto pose = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(distance.ok() && pose.ok()) << pose.status();
  EXPECT_LE(pose->stats.test_after.rms_mm, 1.1 * distance->stats.test_after.rms_mm);
  EXPECT_NEAR(pose->diagnostics.noise_sigma_mm, 0.02, 0.008);
}

TEST(PoseModel, NeedsAnOrientationForEveryPose) {
  const sim::VirtualCell cell = PaperCell(3, 0.0, 20);
  std::vector<Observation> obs = ToObservations(cell);
  obs[7].orientation.reset();
  CalibrationOptions o;
  o.model = MeasurementModel::kPose;
  auto r = Calibrate(cell.nominal, obs, o);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("pose 8 has no jig orientation"), std::string::npos)
      << r.status();
  obs[7].orientation = Eigen::Matrix3d::Identity() * 2.0;
  r = Calibrate(cell.nominal, obs, o);
  EXPECT_NE(r.status().message().find("not a rotation matrix"), std::string::npos) << r.status();
  o.orientation_weight_mm_per_deg = 0;
  EXPECT_NE(Calibrate(cell.nominal, ToObservations(cell), o)
                .status()
                .message()
                .find("orientation_weight_mm_per_deg"),
            std::string::npos);
  // The distance model ignores orientations altogether.
  CalibrationOptions d;
  obs[7].orientation.reset();
  EXPECT_TRUE(Calibrate(cell.nominal, obs, d).ok());
}

}  // namespace
}  // namespace calib::calibration
