// Bad input gives a clear error value, never a crash or a silent result.
#include <gtest/gtest.h>

#include <cmath>

#include "calib/calibration/calibrate.h"
#include "calib/calibration/identifiability.h"
#include "fixture.h"
#include "validate.h"

namespace calib::calibration {
namespace {

using testing::PaperCell;
using testing::ToObservations;

class Errors : public ::testing::Test {
 protected:
  void SetUp() override {
    cell_ = PaperCell(12, 0.02, 30);
    obs_ = ToObservations(cell_);
  }
  absl::Status Run(const std::vector<Observation>& obs, const CalibrationOptions& o = {}) {
    return Calibrate(cell_.nominal, obs, o).status();
  }
  static void ExpectError(const absl::Status& s, absl::StatusCode code, const std::string& text) {
    EXPECT_EQ(s.code(), code) << s;
    EXPECT_NE(s.message().find(text), std::string::npos) << s;
  }
  sim::VirtualCell cell_;
  std::vector<Observation> obs_;
};

TEST_F(Errors, TooFewPoses) {
  std::vector<Observation> three(obs_.begin(), obs_.begin() + 3);
  CalibrationOptions o;
  o.split.test_fraction = 0;
  ExpectError(Run(three, o), absl::StatusCode::kFailedPrecondition, "at least 4");
  std::vector<Observation> eight(obs_.begin(), obs_.begin() + 8);
  o.pairs = PairMode::kReferencePose;
  ExpectError(Run(eight, o), absl::StatusCode::kFailedPrecondition, "too few poses");
  ExpectError(Run({}), absl::StatusCode::kFailedPrecondition, "at least 4");
}

// Between all pairs of 7 points the 21 distances carry only 3 x 7 - 6 = 15 independent
// values, and 7 poses of this cell identify 15 parameters: an exact fit (every standard
// error 0 / 0). 9 points carry 21 for at most 19 parameters: a fit with redundancy.
TEST_F(Errors, AllPairsOfTooFewPointsFitExactly) {
  CalibrationOptions o;
  o.split.test_fraction = 0;
  o.pairs = PairMode::kAllPairs;
  const std::vector<Observation> seven(obs_.begin(), obs_.begin() + 7);
  ExpectError(Run(seven, o), absl::StatusCode::kFailedPrecondition,
              "the 21 distances between the 7 training points carry only 15 independent values");
  ExpectError(Run(seven, o), absl::StatusCode::kFailedPrecondition,
              "no more than the 15 parameters they identify");
  const std::vector<Observation> nine(obs_.begin(), obs_.begin() + 9);
  absl::StatusOr<CalibrationResult> r = Calibrate(cell_.nominal, nine, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->diagnostics.num_identified, 19);  // the full set of this arm (calibration.md)
  EXPECT_GT(r->diagnostics.noise_sigma_mm, 0);
  for (const ParameterReport& p : r->parameters) {
    if (p.identified) {
      EXPECT_GT(p.std_error, 0) << p.name;
    }
  }
}

TEST_F(Errors, NearlyIdenticalPoses) {
  auto obs = obs_;
  obs[7].joints_deg = obs[3].joints_deg;
  obs[7].joints_deg[2] += 0.01;
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "nearly the same");
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "poses 4 and 8");
  CalibrationOptions o;
  o.min_pose_separation_deg = 0;  // check disabled
  EXPECT_TRUE(Run(obs, o).ok());
}

// The separation check refuses joints that all differ by less than min_pose_separation_deg
// and accepts a largest difference equal to it (values exact in binary).
TEST_F(Errors, PoseSeparationDecidesAtItsValue) {
  CalibrationOptions o;
  o.min_pose_separation_deg = 0.5;
  auto obs = obs_;
  obs[7].joints_deg = obs[3].joints_deg;
  obs[3].joints_deg[2] = 40.0;
  obs[7].joints_deg[2] = 40.5;  // the largest difference: exactly 0.5
  EXPECT_TRUE(internal::ValidateInput(cell_.nominal, obs, o).ok());
  obs[7].joints_deg[2] = 40.4375;  // 0.4375 < 0.5
  ExpectError(internal::ValidateInput(cell_.nominal, obs, o), absl::StatusCode::kInvalidArgument,
              "poses 4 and 8 are nearly the same");
}

TEST_F(Errors, JointCountMismatchAndNonFinite) {
  auto obs = obs_;
  obs[4].joints_deg.pop_back();
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "pose 5 has 5 joint values");
  obs = obs_;
  obs[2].joints_deg[1] = std::nan("");
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "q2 is not finite");
  obs = obs_;
  obs[6].apex_mm.y() = std::numeric_limits<double>::infinity();
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "apex_mm is not finite");
}

TEST_F(Errors, IdsLimitsAndNames) {
  auto obs = obs_;
  obs[3].pose_id = obs[1].pose_id;
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "duplicate pose_id 2");
  obs = obs_;
  obs[3].pose_id = -1;
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "pose_id -1 is negative");
  obs = obs_;
  obs[5].joints_deg[0] = 400;
  ExpectError(Run(obs), absl::StatusCode::kInvalidArgument, "outside its limits");
  CalibrationOptions o;
  o.pinned_parameters = {"d9"};
  ExpectError(Run(obs_, o), absl::StatusCode::kInvalidArgument, "unknown parameter 'd9'");
  o = {};
  o.split.test_pose_ids = {999};
  ExpectError(Run(obs_, o), absl::StatusCode::kInvalidArgument, "unknown pose id 999");
  o = {};
  o.split.reference_pose_id = 3;
  o.split.test_pose_ids = {3};
  ExpectError(Run(obs_, o), absl::StatusCode::kInvalidArgument, "reference pose");
  o = {};
  o.k_folds = 100;
  ExpectError(Run(obs_, o), absl::StatusCode::kInvalidArgument, "k_folds");
}

TEST_F(Errors, TooManyResiduals) {
  CalibrationOptions o;
  o.max_residuals = 100;  // 30 poses, all pairs: 435
  ExpectError(Run(obs_, o), absl::StatusCode::kResourceExhausted, "max_residuals");
  ExpectError(AnalyzeIdentifiability(cell_.nominal, obs_, o).status(),
              absl::StatusCode::kResourceExhausted, "max_residuals");
  o.pairs = PairMode::kReferencePose;  // 29 residuals
  EXPECT_TRUE(Run(obs_, o).ok());
  o.max_residuals = 0;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "max_residuals");
}

TEST_F(Errors, SingularProblem) {
  CalibrationOptions o;
  o.pinned_parameters = kinematics::ParameterNames(6);
  ExpectError(Run(obs_, o), absl::StatusCode::kFailedPrecondition, "singular problem");
}

TEST_F(Errors, BadOptionsNameTheField) {
  CalibrationOptions o;
  o.max_iterations = 0;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "max_iterations");
  ExpectError(Run(obs_, o), absl::StatusCode::kInvalidArgument, "max_iterations");
  o = {};
  o.split.test_fraction = 1.0;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "split.test_fraction");
  o = {};
  o.method = Method::kPaper;
  o.model = MeasurementModel::kPosition;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "paper");
  o = {};
  o.loss = Loss::kHuber;
  o.loss_scale_mm = 0;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "loss_scale_mm");
  o = {};
  o.pinned_parameters = {"a2"};
  o.freed_parameters = {"a2"};
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "both pinned and freed");
  o = {};
  o.identifiability_threshold = 0;
  ExpectError(o.Validate(), absl::StatusCode::kInvalidArgument, "identifiability_threshold");
  EXPECT_TRUE(CalibrationOptions{}.Validate().ok());
}

TEST_F(Errors, BadNominalModel) {
  kinematics::RobotModel m = cell_.nominal;
  m.links[1].a_mm = std::nan("");
  ExpectError(Calibrate(m, obs_).status(), absl::StatusCode::kInvalidArgument, "nominal model");
  ExpectError(AnalyzeIdentifiability(m, obs_).status(), absl::StatusCode::kInvalidArgument,
              "nominal model");
}

}  // namespace
}  // namespace calib::calibration
