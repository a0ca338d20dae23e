// Several markers per pose (CalibrationOptions::marker_offsets_mm, Observation::marker):
// the residuals' Jacobian against central differences, recovery of the simulated truth
// (arm and the markers' offsets, which no fit has seen) from noise-free poses with both the
// distance and the position model, splits that keep a pose's markers together, and the
// input errors.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/calibration/identifiability.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/robot_model.h"
#include "fixture.h"
#include "jacobian_check.h"
#include "problem.h"

namespace calib::calibration {
namespace {

using testing::PaperCell;

// Markers 1 and 2 on the flange (nominal) and where they really are (the truth: ~0.3-0.8 mm
// off, as a bracket machined to a drawing would be).
const std::vector<std::array<double, 3>> kNominalMarkers = {{60, 0, 40}, {-30, 50, 70}};
const std::vector<Eigen::Vector3d> kTrueMarkers = {{60.4, -0.3, 40.5}, {-30.2, 50.6, 69.5}};

// The true position (scanner frame) of marker m at a pose: 0 the jig's apex, m >= 1 on the
// flange at kTrueMarkers[m - 1], from the simulator's true arm and true joints.
Eigen::Vector3d TrueMarker(const sim::VirtualCell& cell, const sim::CellPose& p, int m) {
  const Eigen::Isometry3d tool = *kinematics::ToolPose(cell.true_model, p.true_joints_deg);
  if (m == 0) return p.true_apex_mm;
  const Eigen::Vector3d flange = tool.translation() - tool.linear() * cell.true_model.tool_mm;
  return cell.scanner_from_base * (flange + tool.linear() * kTrueMarkers[m - 1]);
}

// Every pose of `cell` seen as markers 0, 1 and 2 (noise-free), pose by pose.
std::vector<Observation> MarkerObservations(const sim::VirtualCell& cell, int markers = 3) {
  std::vector<Observation> obs;
  for (const sim::CellPose& p : cell.poses) {
    for (int m = 0; m < markers; ++m) {
      Observation o;
      o.pose_id = p.pose_id;
      o.joints_deg = p.joints_deg;
      o.marker = m;
      o.apex_mm = TrueMarker(cell, p, m);
      obs.push_back(o);
    }
  }
  return obs;
}

CalibrationOptions MarkerOptions(MeasurementModel model = MeasurementModel::kDistance) {
  CalibrationOptions o;
  o.model = model;
  o.marker_offsets_mm = kNominalMarkers;
  o.split.test_fraction = 0.25;
  return o;
}

// The model's marker positions (base frame) at the given observations.
Eigen::Matrix3Xd ModelPoints(const CalibrationResult& r, const std::vector<Observation>& obs) {
  std::vector<Eigen::Vector3d> offsets;
  for (int m = 1; m <= 2; ++m) {
    Eigen::Vector3d t;
    for (int a = 0; a < 3; ++a) {
      const std::string name = "marker" + std::to_string(m) + "_" + "xyz"[a];
      const ParameterReport* p = r.Find(name);
      EXPECT_NE(p, nullptr) << name;
      t[a] = p ? p->value : 0;
    }
    offsets.push_back(t);
  }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(obs.size()));
  for (size_t i = 0; i < obs.size(); ++i) {
    out.col(static_cast<Eigen::Index>(i)) =
        internal::MarkerPosition(r.calibrated_model, offsets, obs[i]);
  }
  return out;
}

// Largest distance between the model's points and the measured ones after the best rigid
// fit (distances leave the base frame free).
double RigidFitError(const Eigen::Matrix3Xd& model, const std::vector<Observation>& obs) {
  Eigen::Matrix3Xd measured(3, model.cols());
  for (Eigen::Index i = 0; i < model.cols(); ++i) {
    measured.col(i) = obs[static_cast<size_t>(i)].apex_mm;
  }
  const Eigen::Matrix4d t = Eigen::umeyama(model, measured, false);
  const Eigen::Matrix3Xd moved =
      (t.topLeftCorner<3, 3>() * model).colwise() + Eigen::Vector3d(t.topRightCorner<3, 1>());
  return (moved - measured).colwise().norm().maxCoeff();
}

TEST(Markers, JacobianMatchesCentralDifferences) {
  const sim::VirtualCell cell = PaperCell(5, 0.0, 10);
  const std::vector<Observation> obs = MarkerObservations(cell);
  std::vector<int> all(obs.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  for (MeasurementModel model : {MeasurementModel::kDistance, MeasurementModel::kPosition}) {
    const internal::Problem problem =
        internal::MakeProblem(obs, all, PairMode::kAllPairs, model, 1.0, 2);
    internal::State state = internal::InitialState(cell.nominal, MarkerOptions(model));
    if (model == MeasurementModel::kPosition) internal::InitialTransform(problem, &state);
    state.marker_offsets[0] += Eigen::Vector3d(0.7, -1.1, 0.4);  // off nominal in every block
    state.translation += Eigen::Vector3d(3, -2, 5);
    Eigen::VectorXd r;
    Eigen::MatrixXd j;
    internal::Evaluate(problem, state, &r, &j);
    const int n = state.robot.num_joints();
    ASSERT_EQ(problem.num_model_columns(n), kinematics::NumParameters(n) + 6);
    testing::ExpectJacobianMatchesCentralDifferences(problem, state, j, ModelName(model));
    // A marker's residuals do not depend on the tool point, whose columns are marker 0's.
    const int tool_x = kinematics::NumParameters(n) - 3;
    for (Eigen::Index row = 0; row < j.rows(); ++row) {
      if (model != MeasurementModel::kPosition) break;
      const Observation& o = obs[static_cast<size_t>(row / 3)];
      if (o.marker != 0) {
        EXPECT_EQ(j.block(row, tool_x, 1, 3).norm(), 0.0) << row;
      }
    }
  }
}

// Noise-free markers on the paper cell (true arm = Table 3, true marker offsets off their
// nominal): both models reproduce every held-out marker position (after the best rigid
// fit for distances), the identified marker offsets are the truth where the data fix them,
// and the offsets' differences (what distances between a pose's markers measure) are exact.
TEST(Markers, DistanceAndPositionModelsRecoverTheArmAndTheMarkers) {
  const sim::VirtualCell cell = PaperCell(3, 0.0);
  const std::vector<Observation> obs = MarkerObservations(cell);
  for (MeasurementModel model : {MeasurementModel::kDistance, MeasurementModel::kPosition}) {
    SCOPED_TRACE(ModelName(model));
    const absl::StatusOr<CalibrationResult> r = Calibrate(cell.nominal, obs, MarkerOptions(model));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->converged) << r->termination_reason;
    EXPECT_EQ(r->diagnostics.num_poses, 64);
    EXPECT_EQ(r->diagnostics.num_train_poses + r->diagnostics.num_test_poses, 64);
    EXPECT_LT(r->stats.test_after.rms_mm, 1e-6);
    EXPECT_GT(r->stats.test_before.rms_mm, 0.1);
    std::vector<Observation> test;
    const std::set<std::int32_t> test_ids(r->diagnostics.test_pose_ids.begin(),
                                          r->diagnostics.test_pose_ids.end());
    for (const Observation& o : obs) {
      if (test_ids.count(o.pose_id)) test.push_back(o);
    }
    ASSERT_EQ(test.size(), 3 * test_ids.size());
    if (model == MeasurementModel::kDistance) {
      EXPECT_LT(RigidFitError(ModelPoints(*r, test), test), 1e-5);
    } else {
      const Eigen::Isometry3d t = *r->diagnostics.scanner_from_base;
      const Eigen::Matrix3Xd p = ModelPoints(*r, test);
      for (size_t i = 0; i < test.size(); ++i) {
        EXPECT_LT(
            (t * Eigen::Vector3d(p.col(static_cast<Eigen::Index>(i))) - test[i].apex_mm).norm(),
            1e-5)
            << test[i].pose_id << "/" << test[i].marker;
      }
    }
    // The offsets as far as the data fix them: the last frame's orientation trades off
    // against a common turn of every offset (theta6 and alpha6 against their x, y, z) and
    // its position along the flange axis against a common shift (d6 against their z), so
    // what the data fix is the shape of the markers and the tool point: their distances.
    const Eigen::Vector3d tool = r->calibrated_model.tool_mm, true_tool = cell.true_model.tool_mm;
    Eigen::Vector3d fitted[2];
    for (int m = 0; m < 2; ++m) {
      for (int a = 0; a < 3; ++a) {
        const ParameterReport* p = r->Find("marker" + std::to_string(m + 1) + "_" + "xyz"[a]);
        ASSERT_NE(p, nullptr);
        EXPECT_EQ(p->unit, "mm");
        EXPECT_EQ(p->nominal, kNominalMarkers[static_cast<size_t>(m)][static_cast<size_t>(a)]);
        fitted[m][a] = p->value;
      }
      EXPECT_NEAR((fitted[m] - tool).norm(),
                  (kTrueMarkers[static_cast<size_t>(m)] - true_tool).norm(), 1e-6);
    }
    EXPECT_NEAR((fitted[1] - fitted[0]).norm(), (kTrueMarkers[1] - kTrueMarkers[0]).norm(), 1e-6);
    // Most of each offset is identified (one x/y column and one z column at most go to
    // theta6 and d6).
    int identified = 0;
    for (const ParameterReport& p : r->parameters) {
      if (p.name.rfind("marker", 0) == 0 && p.identified) ++identified;
    }
    EXPECT_GE(identified, 4);
  }
}

// A pose's markers are never split between training and test, also in k-fold.
TEST(Markers, SplitsKeepAPosesMarkersTogether) {
  const sim::VirtualCell cell = PaperCell(7, 0.0, 24);
  std::vector<Observation> obs = MarkerObservations(cell, 2);
  obs.pop_back();  // the last pose has its tool point only
  CalibrationOptions o = MarkerOptions();
  o.marker_offsets_mm.resize(1);
  o.k_folds = 4;
  const absl::StatusOr<CalibrationResult> r = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const auto& d = r->diagnostics;
  EXPECT_EQ(d.num_poses, 24);
  EXPECT_EQ(d.num_test_poses, 6);  // round(0.25 * 23)
  std::set<std::int32_t> seen(d.train_pose_ids.begin(), d.train_pose_ids.end());
  EXPECT_EQ(seen.size(), d.train_pose_ids.size()) << "a pose listed twice";
  for (std::int32_t id : d.test_pose_ids) EXPECT_TRUE(seen.insert(id).second) << id;
  EXPECT_EQ(seen.size(), 24u);
  ASSERT_TRUE(r->kfold.has_value());
  std::set<std::int32_t> tested;
  for (const FoldResult& f : r->kfold->folds) {
    for (std::int32_t id : f.test_pose_ids) EXPECT_TRUE(tested.insert(id).second) << id;
    // Each fold's held-out distances: one per test observation (two per pose but the last).
    EXPECT_GE(f.test_after.count, static_cast<int>(f.test_pose_ids.size()));
    EXPECT_LT(f.test_after.rms_mm, 1e-5);
  }
  EXPECT_EQ(tested.size(), 23u);  // every pose but the reference
}

// Markers are parameters like the model's: pinned ones stay nominal, and the analysis
// reports them.
TEST(Markers, PinnedMarkerStaysNominalAndTheAnalysisNamesThem) {
  const sim::VirtualCell cell = PaperCell(3, 0.0, 40);
  const std::vector<Observation> obs = MarkerObservations(cell);
  CalibrationOptions o = MarkerOptions();
  o.pinned_parameters = {"marker2_x"};
  const absl::StatusOr<CalibrationResult> r = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const ParameterReport* p = r->Find("marker2_x");
  ASSERT_NE(p, nullptr);
  EXPECT_TRUE(p->pinned);
  EXPECT_FALSE(p->identified);
  EXPECT_EQ(p->value, kNominalMarkers[1][0]);
  const absl::StatusOr<IdentifiabilityReport> ident = AnalyzeIdentifiability(cell.nominal, obs, o);
  ASSERT_TRUE(ident.ok()) << ident.status();
  const int np = kinematics::NumParameters(cell.nominal);
  ASSERT_EQ(ident->parameters.size(), static_cast<size_t>(np + 6));
  EXPECT_EQ(ident->parameters[static_cast<size_t>(np)].name, "marker1_x");
  EXPECT_TRUE(ident->parameters[static_cast<size_t>(np)].identifiable);
  EXPECT_EQ(ident->parameters[static_cast<size_t>(np + 3)].reason, "pinned by user");
}

TEST(Markers, InputErrorsSayWhatIsWrong) {
  const sim::VirtualCell cell = PaperCell(3, 0.0, 12);
  const std::vector<Observation> good = MarkerObservations(cell);
  auto message = [&](const std::vector<Observation>& obs, const CalibrationOptions& o) {
    const absl::StatusOr<CalibrationResult> r = Calibrate(cell.nominal, obs, o);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    return std::string(r.status().message());
  };
  CalibrationOptions none = MarkerOptions();
  none.marker_offsets_mm.clear();
  EXPECT_NE(message(good, none).find("no marker offsets were given"), std::string::npos);
  std::vector<Observation> bad = good;
  bad[4].marker = 3;
  EXPECT_NE(message(bad, MarkerOptions()).find("marker 3 is not in [0, 2]"), std::string::npos);
  bad = good;
  bad[4].marker = bad[3].marker;
  EXPECT_NE(message(bad, MarkerOptions()).find("duplicate pose_id"), std::string::npos);
  bad = good;
  bad[4].joints_deg[2] += 1;
  EXPECT_NE(message(bad, MarkerOptions()).find("have different joints"), std::string::npos);
  CalibrationOptions o = MarkerOptions();
  o.method = Method::kPaper;
  EXPECT_NE(message(good, o).find("needs method lm"), std::string::npos);
  o = MarkerOptions();
  o.model = MeasurementModel::kPose;
  EXPECT_NE(message(good, o).find("not the pose model"), std::string::npos);
  o = MarkerOptions();
  o.marker_offsets_mm[1] = {60.5, 0, 40};
  EXPECT_NE(message(good, o).find("markers 1 and 2 have offsets less than 1 mm apart"),
            std::string::npos);
  o = MarkerOptions();
  o.marker_offsets_mm[0] = {cell.nominal.tool_mm.x(), cell.nominal.tool_mm.y(),
                            cell.nominal.tool_mm.z() + 0.5};
  EXPECT_NE(message(good, o).find("less than 1 mm from the model's tool point"), std::string::npos);
  o = MarkerOptions();
  o.marker_offsets_mm[0][1] = std::nan("");
  EXPECT_NE(message(good, o).find("marker_offsets_mm[0] (marker 1) must be finite"),
            std::string::npos);
  o = MarkerOptions();
  o.pinned_parameters = {"marker3_x"};
  EXPECT_NE(message(good, o).find("marker1_x ... marker2_z"), std::string::npos);
}

}  // namespace
}  // namespace calib::calibration
