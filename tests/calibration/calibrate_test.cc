// Calibration on the simulated paper cell (true arm = paper Table 3, nominal = Table 2).
#include "calib/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "fixture.h"

namespace calib::calibration {
namespace {

using testing::EquivalentTruth;
using testing::PaperCell;
using testing::PaperSplit;
using testing::Subset;
using testing::ToObservations;

struct Variant {
  const char* name;
  Method method;
  PairMode pairs;
};
const Variant kVariants[] = {
    {"paper", Method::kPaper, PairMode::kReferencePose},
    {"lm-reference", Method::kLevenbergMarquardt, PairMode::kReferencePose},
    {"lm-all-pairs", Method::kLevenbergMarquardt, PairMode::kAllPairs}};

// Identified parameters vs the equivalent truth, in units of their standard errors.
double WorstZ(const CalibrationResult& r, std::string* worst_name) {
  const kinematics::RobotModel truth = EquivalentTruth();
  double worst = 0;
  for (size_t i = 0; i < r.parameters.size(); ++i) {
    const ParameterReport& p = r.parameters[i];
    if (!p.identified) continue;
    const double z =
        std::abs(p.value - kinematics::GetParameter(truth, static_cast<int>(i))) / p.std_error;
    if (z > worst) {
      worst = z;
      *worst_name = p.name;
    }
  }
  return worst;
}

TEST(PaperCell, NoiseFreeDataRecoversIdentifiableParametersExactly) {
  const sim::VirtualCell cell = PaperCell(11, 0.0);
  const auto obs = ToObservations(cell);
  const kinematics::RobotModel truth = EquivalentTruth();
  for (const Variant& v : kVariants) {
    CalibrationOptions o = PaperSplit();
    o.method = v.method;
    o.pairs = v.pairs;
    auto r = Calibrate(cell.nominal, obs, o);
    ASSERT_TRUE(r.ok()) << v.name << ": " << r.status();
    EXPECT_TRUE(r->converged) << v.name << ": " << r->termination_reason;
    EXPECT_EQ(r->diagnostics.num_identified, 19) << v.name;
    for (size_t i = 0; i < r->parameters.size(); ++i) {
      const ParameterReport& p = r->parameters[i];
      const double t = kinematics::GetParameter(truth, static_cast<int>(i));
      if (p.identified) {
        EXPECT_NEAR(p.value, t, 1e-6) << v.name << " " << p.name << " [" << p.unit << "]";
      } else {
        EXPECT_EQ(p.value, p.nominal) << v.name << " " << p.name;
        EXPECT_FALSE(p.fixed_reason.empty()) << p.name;
        EXPECT_EQ(p.std_error, 0.0);
      }
    }
    EXPECT_LT(r->stats.train_after.max_abs_mm, 1e-8) << v.name;
    EXPECT_LT(r->stats.test_after.max_abs_mm, 1e-8) << v.name;
    EXPECT_GT(r->stats.test_before.rms_mm, 0.1) << v.name;
  }
}

// The acceptance test, for the default method (LM, all pairs): held-out RMS within
// 1.2x of the RMS the TRUE arm gets on the same noisy data, and every identified parameter
// within 3 standard errors of the truth, over several seeds and noise levels.
TEST(PaperCell, DefaultMethodReachesTheNoiseFloorOnHeldOutPoses) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const double noise = seed % 2 ? 0.02 : 0.03;
    const sim::VirtualCell cell = PaperCell(seed, noise);
    const auto obs = ToObservations(cell);
    auto r = Calibrate(cell.nominal, obs, PaperSplit());
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->converged) << r->termination_reason;
    EXPECT_EQ(r->diagnostics.num_train_poses, 51);
    EXPECT_EQ(r->diagnostics.num_test_poses, 13);
    EXPECT_EQ(r->diagnostics.num_residuals, 51 * 50 / 2);
    auto true_test = EvaluateDistanceErrors(
        cell.true_model,
        Subset(obs, r->diagnostics.reference_pose_id, r->diagnostics.test_pose_ids));
    ASSERT_TRUE(true_test.ok());
    ASSERT_EQ(true_test->count, 13);
    EXPECT_LE(r->stats.test_after.rms_mm, 1.2 * true_test->rms_mm)
        << "seed " << seed << ": calibrated " << r->stats.test_after.rms_mm << " mm, true arm "
        << true_test->rms_mm << " mm";
    EXPECT_LT(r->stats.test_after.rms_mm, 0.15 * r->stats.test_before.rms_mm);
    std::string name;
    const double z = WorstZ(*r, &name);
    EXPECT_LE(z, 3.0) << "seed " << seed << ": " << name << " is " << z << " std errors off";
    // The estimated noise is the simulated per-axis apex noise.
    EXPECT_NEAR(r->diagnostics.noise_sigma_mm, noise, 0.3 * noise) << "seed " << seed;
  }
}

// The paper's variant (reference distances, pseudo-inverse steps) on the same cell: it
// converges in a few iterations, its parameters are consistent with their standard errors,
// and it removes most of the error (its held-out figure is compared with the default in
// docs/calibration.md; it is less stable than all pairs).
TEST(PaperCell, PaperVariantConvergesAndIsConsistent) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const sim::VirtualCell cell = PaperCell(seed, 0.02);
    const auto obs = ToObservations(cell);
    CalibrationOptions o = PaperSplit();
    o.method = Method::kPaper;
    o.pairs = PairMode::kReferencePose;
    o.max_iterations = 30;  // the paper's
    auto r = Calibrate(cell.nominal, obs, o);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->converged) << r->termination_reason;
    EXPECT_LE(r->iterations, 10);
    EXPECT_EQ(r->diagnostics.num_residuals, 50);
    ASSERT_GE(r->history.size(), 2u);
    EXPECT_EQ(r->history.front().iteration, 0);
    EXPECT_LT(r->history.back().rms_mm, 0.1 * r->history.front().rms_mm);
    EXPECT_GT(1.0 - r->stats.train_after.mean_abs_mm / r->stats.train_before.mean_abs_mm, 0.9);
    EXPECT_GT(1.0 - r->stats.test_after.mean_abs_mm / r->stats.test_before.mean_abs_mm, 0.8);
    std::string name;
    EXPECT_LE(WorstZ(*r, &name), 3.0) << "seed " << seed << " " << name;
  }
}

// The sandwich standard errors against a Monte Carlo over the apex noise: same poses, 30
// noise draws; the empirical spread of each identified parameter matches its reported
// standard error.
TEST(PaperCell, StandardErrorsMatchMonteCarloSpread) {
  const sim::VirtualCell clean = PaperCell(21, 0.0);
  const double sigma = 0.03;
  for (PairMode pairs : {PairMode::kAllPairs, PairMode::kReferencePose}) {
    CalibrationOptions o = PaperSplit();
    o.pairs = pairs;
    const std::vector<double> ratios = testing::SpreadOverStdError(clean, o, sigma, 30, 5);
    int checked = 0;
    for (size_t i = 0; i < ratios.size(); ++i) {
      if (std::isnan(ratios[i])) continue;
      // 30 draws: the sample std is within about +-26 % (2 sigma) of the true one.
      EXPECT_GT(ratios[i], 0.6) << PairModeName(pairs) << " parameter " << i;
      EXPECT_LT(ratios[i], 1.5) << PairModeName(pairs) << " parameter " << i;
      ++checked;
    }
    EXPECT_EQ(checked, 19);
  }
}

TEST(PositionModel, RecoversTheScannerTransformAndTheArm) {
  const sim::VirtualCell cell = PaperCell(3, 0.0);
  CalibrationOptions o = PaperSplit();
  o.model = MeasurementModel::kPosition;
  auto r = Calibrate(cell.nominal, ToObservations(cell), o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged) << r->termination_reason;
  ASSERT_TRUE(r->diagnostics.scanner_from_base.has_value());
  // Positions determine more than distances (the base rotation about z0 and d1 are
  // absorbed by the transform); whatever is identified reproduces the true positions.
  const Eigen::Isometry3d& t = *r->diagnostics.scanner_from_base;
  for (const auto& p : cell.poses) {
    const Eigen::Vector3d model = t * *kinematics::ToolPosition(r->calibrated_model, p.joints_deg);
    EXPECT_LT((model - p.true_apex_mm).norm(), 1e-7) << p.pose_id;
  }
  const auto* d1 = r->Find("d1");
  ASSERT_NE(d1, nullptr);
  EXPECT_FALSE(d1->identified);
  EXPECT_NE(d1->fixed_reason.find("scanner_"), std::string::npos) << d1->fixed_reason;
  // The truth's base frame coincides with the nominal one, so the transform is the truth.
  EXPECT_LT((t.matrix() - cell.scanner_from_base.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r->stats.test_after.max_abs_mm, 1e-7);
}

TEST(PositionModel, NoisyDataGeneralises) {
  const sim::VirtualCell cell = PaperCell(4, 0.02);
  const auto obs = ToObservations(cell);
  CalibrationOptions o = PaperSplit();
  o.model = MeasurementModel::kPosition;
  auto r = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(r.ok()) << r.status();
  auto true_test = EvaluateDistanceErrors(
      cell.true_model, Subset(obs, r->diagnostics.reference_pose_id, r->diagnostics.test_pose_ids));
  EXPECT_LE(r->stats.test_after.rms_mm, 1.3 * true_test->rms_mm);
  EXPECT_NEAR(r->diagnostics.noise_sigma_mm, 0.02, 0.006);
}

TEST(RobustLoss, DownWeightsABadScan) {
  const sim::VirtualCell cell = PaperCell(6, 0.02);
  auto obs = ToObservations(cell);
  CalibrationOptions o = PaperSplit();
  o.split.test_pose_ids = {52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64};
  obs[10].apex_mm += Eigen::Vector3d(3.0, -2.0, 2.0);  // a bad scan in the training set
  auto plain = Calibrate(cell.nominal, obs, o);
  o.loss = Loss::kCauchy;
  o.loss_scale_mm = 0.05;
  auto cauchy = Calibrate(cell.nominal, obs, o);
  o.loss = Loss::kHuber;
  auto huber = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(plain.ok() && cauchy.ok() && huber.ok());
  auto true_test = EvaluateDistanceErrors(
      cell.true_model, Subset(obs, cauchy->diagnostics.reference_pose_id, o.split.test_pose_ids));
  EXPECT_GT(plain->stats.test_after.rms_mm, 2.0 * true_test->rms_mm);
  EXPECT_LT(cauchy->stats.test_after.rms_mm, 1.2 * true_test->rms_mm);
  EXPECT_LT(huber->stats.test_after.rms_mm, 0.7 * plain->stats.test_after.rms_mm);
}

TEST(Validation, ExplicitSplitAndKFold) {
  const sim::VirtualCell cell = PaperCell(7, 0.02, 40);
  const auto obs = ToObservations(cell);
  CalibrationOptions o;
  o.split.reference_pose_id = 5;
  o.split.test_pose_ids = {1, 2, 3};
  o.k_folds = 4;
  auto r = Calibrate(cell.nominal, obs, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->diagnostics.reference_pose_id, 5);
  EXPECT_EQ(r->diagnostics.train_pose_ids.front(), 5);
  EXPECT_EQ(r->diagnostics.test_pose_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(r->diagnostics.num_train_poses, 37);
  ASSERT_TRUE(r->kfold.has_value());
  EXPECT_EQ(r->kfold->k, 4);
  ASSERT_EQ(r->kfold->folds.size(), 4u);
  std::set<std::int32_t> seen;
  for (const auto& f : r->kfold->folds) {
    EXPECT_TRUE(f.converged);
    EXPECT_LT(f.test_after.rms_mm, 0.2 * f.test_before.rms_mm);
    for (const auto& id : f.test_pose_ids) EXPECT_TRUE(seen.insert(id).second) << id;
  }
  EXPECT_EQ(seen.size(), 39u);  // every non-reference pose held out exactly once
  EXPECT_FALSE(seen.count(5));
  EXPECT_GT(r->kfold->mean_test_rms_before_mm, 5 * r->kfold->mean_test_rms_after_mm);
}

TEST(Progress, CallbackSeesEveryIterationAndCanCancel) {
  const sim::VirtualCell cell = PaperCell(8, 0.02, 30);
  const auto obs = ToObservations(cell);
  std::vector<IterationRecord> seen;
  auto r = Calibrate(cell.nominal, obs, {}, [&](const IterationRecord& rec) {
    seen.push_back(rec);
    return true;
  });
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(seen.size(), r->history.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].iteration, static_cast<int>(i));
    EXPECT_EQ(seen[i].rms_mm, r->history[i].rms_mm);
  }
  int calls = 0;
  auto c = Calibrate(cell.nominal, obs, {}, [&](const IterationRecord&) { return ++calls < 2; });
  EXPECT_EQ(c.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 2);
}

TEST(Convergence, IterationLimitIsAFlagNotAnError) {
  const sim::VirtualCell cell = PaperCell(9, 0.02, 30);
  CalibrationOptions o;
  o.max_iterations = 1;
  auto r = Calibrate(cell.nominal, ToObservations(cell), o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->converged);
  EXPECT_NE(r->termination_reason.find("max_iterations"), std::string::npos);
}

// The result's one serialised form of a model is the model file (the service sends the
// calibrated model as model-file text): it carries the calibrated values exactly.
TEST(Result, CalibratedModelRoundTripsThroughTheModelFile) {
  const sim::VirtualCell cell = PaperCell(10, 0.02, 30);
  CalibrationOptions o;
  o.k_folds = 3;
  auto r = Calibrate(cell.nominal, ToObservations(cell), o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->parameters.size(), 33u);
  ASSERT_TRUE(r->kfold.has_value());
  EXPECT_EQ(r->kfold->folds.size(), 3u);
  for (const std::string& text : {kinematics::ModelToJson(r->calibrated_model),
                                  kinematics::ModelToYaml(r->calibrated_model)}) {
    absl::StatusOr<kinematics::RobotModel> back =
        text.front() == '{' ? kinematics::ParseModelJson(text) : kinematics::ParseModelYaml(text);
    ASSERT_TRUE(back.ok()) << back.status();
    ASSERT_EQ(back->links.size(), 6u);
    for (size_t i = 0; i < 33; ++i) {
      EXPECT_EQ(kinematics::GetParameter(*back, static_cast<int>(i)), r->parameters[i].value)
          << r->parameters[i].name;
    }
  }
}

}  // namespace
}  // namespace calib::calibration

namespace calib::calibration {
namespace {

// Any serial arm: a UR5e (standard D-H) whose true geometry differs from nominal in every
// parameter, measured at random configurations (noise-free): the calibrated model reproduces
// the true distances at configurations the fit never saw.
TEST(OtherArm, Ur5eFromRandomConfigurations) {
  const kinematics::RobotModel nominal = kinematics::Ur5e();
  kinematics::RobotModel truth = nominal;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& l : truth.links) {
    l.a_mm += 0.5 * u(rng);
    l.d_mm += 0.5 * u(rng);
    l.alpha_deg += 0.1 * u(rng);
    l.theta_offset_deg += 0.1 * u(rng);
    l.beta_deg += 0.05 * u(rng);
  }
  truth.tool_mm = Eigen::Vector3d(10, -5, 120);
  kinematics::RobotModel start = nominal;
  start.tool_mm = truth.tool_mm + Eigen::Vector3d(0.3, -0.2, 0.5);
  // Some arbitrary scanner frame: distances do not depend on it.
  const Eigen::Isometry3d scanner = Eigen::Translation3d(100, -50, 900) *
                                    Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  std::vector<Observation> obs;
  for (int k = 0; k < 60; ++k) {
    Observation o;
    o.pose_id = k;
    for (int j = 0; j < 6; ++j) o.joints_deg.push_back(170 * u(rng));
    o.apex_mm = scanner * *kinematics::ToolPosition(truth, o.joints_deg);
    obs.push_back(o);
  }
  CalibrationOptions opt;
  opt.split.test_fraction = 0.25;
  auto r = Calibrate(start, obs, opt);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged) << r->termination_reason;
  EXPECT_GT(r->diagnostics.num_identified, 15);
  EXPECT_GT(r->stats.test_before.rms_mm, 0.1);
  EXPECT_LT(r->stats.test_after.max_abs_mm, 1e-7);
  // Fresh configurations.
  for (int k = 0; k < 20; ++k) {
    std::vector<double> qa, qb;
    for (int j = 0; j < 6; ++j) {
      qa.push_back(170 * u(rng));
      qb.push_back(170 * u(rng));
    }
    const double t =
        (*kinematics::ToolPosition(truth, qa) - *kinematics::ToolPosition(truth, qb)).norm();
    const double c = (*kinematics::ToolPosition(r->calibrated_model, qa) -
                      *kinematics::ToolPosition(r->calibrated_model, qb))
                         .norm();
    EXPECT_NEAR(c, t, 1e-7);
  }
}

}  // namespace
}  // namespace calib::calibration
