// The solver's pieces against closed forms: the identifiability threshold, LM's predicted
// reduction and damping, the sandwich standard errors and correlation, the number of
// independent measurements (rigidity ranks).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/kinematics/robot_model.h"
#include "fit.h"
#include "fixture.h"
#include "problem.h"
#include "select.h"
#include "statistics.h"

namespace calib::calibration {
namespace {

Eigen::MatrixXd Random(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = g(rng);
  }
  return m;
}

// A one-link model has 8 parameters (a1, alpha1, d1, theta1, beta1, tool_x/y/z). Columns
// are orthonormal except a1 = cos(t) e1 + sin(t) e0, nearly alpha1 = e1 (then scaled by
// arbitrary factors, which the analysis must not see): once alpha1 is chosen the part of
// a1's unit column it cannot explain has norm exactly |sin t|.
IdentifiabilityReport AnalyseOneLink(double sin_t, double threshold) {
  const int n = 1;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(10, kinematics::NumParameters(n));
  for (int c = 1; c < 8; ++c) j(c, c) = 1.0;
  j(0, 0) = sin_t;
  j(1, 0) = std::sqrt(1 - sin_t * sin_t);
  const double scale[8] = {1e-3, 250, 2, 1, 1e4, 0.5, 3, 7};
  for (int c = 0; c < 8; ++c) j.col(c) *= scale[c];
  const std::vector<bool> none(8, false);
  IdentifiabilityReport report;
  internal::SelectColumns(j, n, kinematics::NumParameters(n), none, none, threshold, "distances",
                          &report);
  return report;
}

// The documented default threshold (options.h) is 1e-4: a column whose unexplained part is
// 2 % above it is identified, 2 % below it is fixed as dependent.
TEST(IdentifiabilityThreshold, DecidesAtTheDocumentedValue) {
  const double threshold = CalibrationOptions{}.identifiability_threshold;
  const IdentifiabilityReport above = AnalyseOneLink(1.02e-4, threshold);
  EXPECT_EQ(above.rank, 8);
  EXPECT_TRUE(above.parameters[0].identifiable);
  EXPECT_NEAR(above.parameters[0].relative_diagonal, 1.02e-4, 1e-10);

  const IdentifiabilityReport below = AnalyseOneLink(0.98e-4, threshold);
  EXPECT_EQ(below.rank, 7);
  EXPECT_FALSE(below.parameters[0].identifiable);
  EXPECT_NEAR(below.parameters[0].relative_diagonal, 0.98e-4, 1e-10);
  EXPECT_NE(below.parameters[0].reason.find("dependent on alpha1"), std::string::npos)
      << below.parameters[0].reason;
  for (int c = 1; c < 8; ++c) EXPECT_TRUE(below.parameters[static_cast<size_t>(c)].identifiable);
}

// For linear residuals r(x + s) = r + J s the Gauss-Newton model is exact, so the predicted
// reduction equals the actual one.
TEST(LevenbergMarquardt, PredictedReductionIsExactForALinearProblem) {
  const Eigen::MatrixXd j = Random(12, 4, 1);
  const Eigen::VectorXd r = Random(12, 1, 2);
  const Eigen::MatrixXd a = j.transpose() * j;
  const Eigen::VectorXd g = j.transpose() * r;
  for (std::uint64_t seed = 3; seed < 8; ++seed) {
    const Eigen::VectorXd step = 0.3 * Random(4, 1, seed);
    const double actual = 0.5 * r.squaredNorm() - 0.5 * (r + j * step).squaredNorm();
    EXPECT_NEAR(internal::PredictedReduction(g, a, step), actual, 1e-12 * r.squaredNorm());
  }
  // The damped Gauss-Newton step always predicts a decrease.
  Eigen::MatrixXd damped = a;
  damped.diagonal() *= 1.5;
  const Eigen::VectorXd step = damped.ldlt().solve(-g);
  EXPECT_GT(internal::PredictedReduction(g, a, step), 0);
}

TEST(LevenbergMarquardt, NielsenDampingUpdate) {
  EXPECT_DOUBLE_EQ(internal::DampingAfterAcceptedStep(3.0, 1.0), 1.0);     // max(1/3, 0)
  EXPECT_DOUBLE_EQ(internal::DampingAfterAcceptedStep(3.0, 0.5), 3.0);     // 1 - 0
  EXPECT_DOUBLE_EQ(internal::DampingAfterAcceptedStep(8.0, 0.25), 9.0);    // 1 + 1/8
  EXPECT_DOUBLE_EQ(internal::DampingAfterAcceptedStep(1.0, 0.75), 0.875);  // 1 - 1/8
}

// A well-posed noise-free problem (the paper cell, all pairs): LM converges in a few
// iterations, every accepted step lowers the RMS, and the damping falls on accepted steps.
TEST(LevenbergMarquardt, ConvergesQuicklyWithFallingDamping) {
  const sim::VirtualCell cell = testing::PaperCell(13, 0.0, 40);
  auto r = Calibrate(cell.nominal, testing::ToObservations(cell));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged) << r->termination_reason;
  EXPECT_LE(r->iterations, 8);
  ASSERT_GE(r->history.size(), 3u);
  double lambda = 1e-4;  // the initial damping
  for (size_t i = 1; i < r->history.size(); ++i) {
    const IterationRecord& h = r->history[i];
    if (!h.accepted) {
      EXPECT_GT(h.lambda, lambda) << "iteration " << h.iteration;
    } else {
      EXPECT_LT(h.rms_mm, r->history[i - 1].rms_mm) << "iteration " << h.iteration;
      EXPECT_LT(h.lambda, lambda) << "iteration " << h.iteration;
    }
    lambda = h.lambda;
  }
  EXPECT_LT(r->history.back().rms_mm, 1e-6);
}

// Closed form with G = I (independent measurements per residual): the covariance is
// sigma^2 (J^T J)^-1 with sigma^2 = r^T r / (m - p), whatever the column scales.
TEST(StandardErrors, TextbookLeastSquaresWhenMeasurementsAreTheResiduals) {
  const int m = 20, p = 4;
  Eigen::MatrixXd j = Random(m, p, 11);
  j.col(0) *= 1e-3;
  j.col(2) *= 1e3;
  const Eigen::VectorXd r = Random(m, 1, 12);
  double sigma = 0;
  const Eigen::VectorXd se =
      internal::SandwichCovariance(j, r, j.transpose(), static_cast<double>(m), &sigma).std_errors;
  const double sigma2 = r.squaredNorm() / (m - p);
  EXPECT_NEAR(sigma, std::sqrt(sigma2), 1e-12);
  const Eigen::MatrixXd cov = (j.transpose() * j).fullPivLu().inverse() * sigma2;
  ASSERT_EQ(se.size(), p);
  for (int i = 0; i < p; ++i) EXPECT_NEAR(se[i] / std::sqrt(cov(i, i)), 1.0, 1e-9) << i;
}

// The general sandwich with correlated residuals (residuals = G times measurement noise),
// computed with explicit matrices.
TEST(StandardErrors, SandwichWithCorrelatedResiduals) {
  const int m = 15, p = 3, q = 24;
  const Eigen::MatrixXd j = Random(m, p, 21) * Eigen::Vector3d(1, 50, 0.02).asDiagonal();
  const Eigen::MatrixXd g = Random(m, q, 22);
  const Eigen::VectorXd r = Random(m, 1, 23);
  double sigma = 0;
  const internal::ParameterCovariance c =
      internal::SandwichCovariance(j, r, j.transpose() * g, g.squaredNorm(), &sigma);
  const Eigen::VectorXd& se = c.std_errors;
  const Eigen::MatrixXd inv = (j.transpose() * j).fullPivLu().inverse();
  const Eigen::MatrixXd h = j * inv * j.transpose();
  const Eigen::MatrixXd ggt = g * g.transpose();
  const double sigma2 = r.squaredNorm() / ((Eigen::MatrixXd::Identity(m, m) - h) * ggt).trace();
  EXPECT_NEAR(sigma, std::sqrt(sigma2), 1e-12 * std::sqrt(sigma2));
  const Eigen::MatrixXd cov = inv * j.transpose() * ggt * j * inv * sigma2;
  for (int i = 0; i < p; ++i) EXPECT_NEAR(se[i] / std::sqrt(cov(i, i)), 1.0, 1e-9) << i;
  ASSERT_EQ(c.correlation.rows(), p);
  ASSERT_EQ(c.correlation.cols(), p);
  for (int i = 0; i < p; ++i) {
    for (int k = 0; k < p; ++k) {
      EXPECT_NEAR(c.correlation(i, k), cov(i, k) / std::sqrt(cov(i, i) * cov(k, k)), 1e-9)
          << i << "," << k;
    }
  }
}

// Two parameters, G = I: with J^T J = [a b; b c] the covariance is proportional to
// [c -b; -b a] / (ac - b^2), so rho = -b / sqrt(ac), whatever the column scales.
TEST(Correlation, TwoParameterClosedForm) {
  const int m = 30;
  Eigen::MatrixXd j = Random(m, 2, 31);
  j.col(1) = 0.9 * j.col(0) + 0.3 * j.col(1);  // strongly (positively) aligned columns
  j.col(0) *= 1e-2;
  j.col(1) *= 40;
  const Eigen::VectorXd r = Random(m, 1, 32);
  double sigma = 0;
  const internal::ParameterCovariance c =
      internal::SandwichCovariance(j, r, j.transpose(), static_cast<double>(m), &sigma);
  const double a = j.col(0).squaredNorm(), b = j.col(0).dot(j.col(1)), cc = j.col(1).squaredNorm();
  const double rho = -b / std::sqrt(a * cc);
  EXPECT_LT(rho, -0.8);  // the case is the one the heat map flags
  EXPECT_NEAR(c.correlation(0, 1), rho, 1e-12);
  EXPECT_NEAR(c.correlation(1, 0), rho, 1e-12);
  EXPECT_DOUBLE_EQ(c.correlation(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(c.correlation(1, 1), 1.0);
}

// Monte Carlo of the distance model: over noise draws the sample correlation of every
// pair of identified parameters matches the mean reported correlation (Fisher z test,
// 4 sigma for each of the ~170 pairs), and the result names the identified parameters.
TEST(Correlation, DistanceModelMatchesMonteCarloCorrelation) {
  const sim::VirtualCell clean = testing::PaperCell(21, 0.0);
  CalibrationOptions o = testing::PaperSplit();
  const int draws = 60;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0, 0.03);
  std::vector<Eigen::VectorXd> values;
  Eigen::MatrixXd reported;
  std::vector<std::string> names;
  for (int d = 0; d < draws; ++d) {
    auto obs = testing::ToObservations(clean);
    for (auto& ob : obs) ob.apex_mm += Eigen::Vector3d(g(rng), g(rng), g(rng));
    auto r = Calibrate(clean.nominal, obs, o);
    ASSERT_TRUE(r.ok()) << r.status();
    const ParameterCorrelation& pc = r->parameter_correlation;
    if (d == 0) {
      for (const ParameterReport& p : r->parameters) {
        if (p.identified) names.push_back(p.name);
      }
      ASSERT_EQ(pc.names, names);
      reported = Eigen::MatrixXd::Zero(pc.rho.rows(), pc.rho.cols());
    }
    ASSERT_EQ(pc.names, names) << "draw " << d;
    reported += pc.rho / draws;
    Eigen::VectorXd v(static_cast<Eigen::Index>(names.size()));
    for (size_t i = 0; i < names.size(); ++i)
      v[static_cast<Eigen::Index>(i)] = r->Find(names[i])->value;
    values.push_back(v);
  }
  const Eigen::Index p = static_cast<Eigen::Index>(names.size());
  ASSERT_EQ(p, 19);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(p);
  for (const auto& v : values) mean += v / draws;
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(p, p);
  for (const auto& v : values) s += (v - mean) * (v - mean).transpose();
  int strong = 0;
  for (Eigen::Index i = 0; i < p; ++i) {
    for (Eigen::Index k = i + 1; k < p; ++k) {
      const double sample = s(i, k) / std::sqrt(s(i, i) * s(k, k));
      const double z = (std::atanh(sample) - std::atanh(reported(i, k))) * std::sqrt(draws - 3.0);
      EXPECT_LT(std::abs(z), 4.0) << names[static_cast<size_t>(i)] << "/"
                                  << names[static_cast<size_t>(k)] << ": sample " << sample
                                  << ", reported " << reported(i, k);
      if (std::abs(reported(i, k)) > 0.8) ++strong;
    }
  }
  // The RB5-850 distance problem has strongly correlated pairs: the test sees some.
  EXPECT_GT(strong, 0);
}

// Monte Carlo of the position model (a different code path from the distance model's
// Monte Carlo in calibrate_test.cc): the spread of each identified parameter over noise
// draws matches its reported standard error (mm and degrees).
TEST(StandardErrors, PositionModelMatchesMonteCarloSpread) {
  const sim::VirtualCell clean = testing::PaperCell(31, 0.0, 40);
  CalibrationOptions o;
  o.model = MeasurementModel::kPosition;
  o.split.test_fraction = 0;
  const std::vector<double> ratios = testing::SpreadOverStdError(clean, o, 0.05, 25, 17);
  int checked = 0;
  for (size_t i = 0; i < ratios.size(); ++i) {
    if (std::isnan(ratios[i])) continue;
    EXPECT_GT(ratios[i], 0.55) << kinematics::ParameterName(static_cast<int>(i), 6);
    EXPECT_LT(ratios[i], 1.6) << kinematics::ParameterName(static_cast<int>(i), 6);
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

}  // namespace
}  // namespace calib::calibration

namespace calib::calibration {
namespace {

// K points: random (general position), or on the plane z = 0, or on the x axis.
enum class Layout { kGeneral, kCoplanar, kCollinear };
std::vector<Observation> Points(int k, Layout layout, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-300, 300);
  std::vector<Observation> obs(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) {
    Observation& o = obs[static_cast<size_t>(i)];
    o.pose_id = i;
    o.apex_mm = {u(rng), layout == Layout::kCollinear ? 0.0 : u(rng),
                 layout == Layout::kGeneral ? u(rng) : 0.0};
  }
  return obs;
}

int Independent(const std::vector<Observation>& obs, PairMode pairs, MeasurementModel model,
                int cap = 1000) {
  std::vector<int> poses(obs.size());
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = static_cast<int>(i);
  return internal::IndependentMeasurements(internal::MakeProblem(obs, poses, pairs, model), cap);
}

// The rank of the distances between all pairs of K points (the rigidity matrix of the
// complete graph): 3K - 6 in general position, 2K - 3 in a plane, K - 1 on a line, however
// many of the K (K - 1) / 2 pairs there are; a star from the reference: its K - 1 rows.
TEST(IndependentMeasurements, DistancesHaveTheRankOfTheirPointSet) {
  for (int k = 4; k <= 12; ++k) {
    SCOPED_TRACE(k);
    const auto general = Points(k, Layout::kGeneral, 10 + static_cast<std::uint64_t>(k));
    EXPECT_EQ(Independent(general, PairMode::kAllPairs, MeasurementModel::kDistance), 3 * k - 6);
    EXPECT_EQ(Independent(general, PairMode::kReferencePose, MeasurementModel::kDistance), k - 1);
    EXPECT_EQ(Independent(Points(k, Layout::kCoplanar, 30), PairMode::kAllPairs,
                          MeasurementModel::kDistance),
              2 * k - 3);
    EXPECT_EQ(Independent(Points(k, Layout::kCollinear, 40), PairMode::kAllPairs,
                          MeasurementModel::kDistance),
              k - 1);
    // Measured coordinates are all independent.
    EXPECT_EQ(Independent(general, PairMode::kAllPairs, MeasurementModel::kPosition), 3 * k);
  }
}

TEST(IndependentMeasurements, CoincidentPointsAndTheCap) {
  // Two poses at one point: their pair has no direction and no row in G. Four points
  // lose one of their 6 distances (rank 5); eight keep 3 x 8 - 6 = 18 (each of the two
  // is still held by 6 others).
  auto four = Points(4, Layout::kGeneral, 5);
  four[3].apex_mm = four[2].apex_mm;
  EXPECT_EQ(Independent(four, PairMode::kAllPairs, MeasurementModel::kDistance), 5);
  auto eight = Points(8, Layout::kGeneral, 5);
  eight[7].apex_mm = eight[6].apex_mm;
  EXPECT_EQ(Independent(eight, PairMode::kAllPairs, MeasurementModel::kDistance), 18);
  // Above the cap the count need not be exact, only above it.
  const auto many = Points(40, Layout::kGeneral, 6);
  const int capped = Independent(many, PairMode::kAllPairs, MeasurementModel::kDistance, 20);
  EXPECT_GT(capped, 20);
  EXPECT_LE(capped, 3 * 40 - 6);
}

}  // namespace
}  // namespace calib::calibration
