#include "calib/calibration/identifiability.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <set>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"
#include "fixture.h"

namespace calib::calibration {
namespace {

using testing::PaperCell;
using testing::ToObservations;

// Distance Jacobian (reference pairs) by central differences of the FK, columns scaled.
Eigen::MatrixXd FdDistanceJacobian(const kinematics::RobotModel& m,
                                   const std::vector<Observation>& obs) {
  const int np = kinematics::NumParameters(m);
  Eigen::MatrixXd j(static_cast<Eigen::Index>(obs.size()) - 1, np);
  for (int c = 0; c < np; ++c) {
    const double h = 1e-5;
    kinematics::RobotModel mp = m, mm = m;
    kinematics::SetParameter(mp, c, kinematics::GetParameter(m, c) + h);
    kinematics::SetParameter(mm, c, kinematics::GetParameter(m, c) - h);
    auto dist = [&](const kinematics::RobotModel& x, size_t k) {
      return (*kinematics::ToolPosition(x, obs[k].joints_deg) -
              *kinematics::ToolPosition(x, obs[0].joints_deg))
          .norm();
    };
    for (size_t k = 1; k < obs.size(); ++k) {
      j(static_cast<Eigen::Index>(k) - 1, c) = (dist(mp, k) - dist(mm, k)) / (2 * h);
    }
  }
  return j;
}

TEST(Identifiability, PaperCellHas19IdentifiableParametersWithReasons) {
  const auto obs = ToObservations(PaperCell(1, 0.02));
  CalibrationOptions o;
  o.pairs = PairMode::kReferencePose;
  auto rep = AnalyzeIdentifiability(kinematics::Rb5_850(), obs, o);
  ASSERT_TRUE(rep.ok()) << rep.status();
  std::set<std::string> ident;
  for (int i : rep->identifiable_indices) ident.insert(kinematics::ParameterName(i, 6));
  const std::set<std::string> expected = {
      "a1", "alpha1", "a2", "alpha2", "theta2", "beta2",  "a3", "alpha3", "theta3", "beta3",
      "a4", "alpha4", "d4", "theta4", "alpha5", "theta5", "a6", "alpha6", "d6"};
  EXPECT_EQ(ident, expected);
  EXPECT_EQ(rep->rank, 19);
  EXPECT_EQ(rep->num_residuals, 63);
  auto reason = [&](const std::string& name) {
    return rep->parameters[static_cast<size_t>(*kinematics::ParameterIndex(name, 6))].reason;
  };
  EXPECT_EQ(reason("d1"), "zero column: no effect on distances");
  EXPECT_EQ(reason("theta1"), "zero column: no effect on distances");
  EXPECT_NE(reason("d2").find("dependent on d4"), std::string::npos) << reason("d2");
  EXPECT_NE(reason("d3").find("dependent on d4"), std::string::npos) << reason("d3");
  EXPECT_NE(reason("tool_z").find("dependent on d6"), std::string::npos) << reason("tool_z");
  EXPECT_NE(reason("beta4").find("theta4"), std::string::npos) << reason("beta4");
  EXPECT_GT(rep->condition_number, 1.0);
  EXPECT_TRUE(std::isfinite(rep->condition_number));
  EXPECT_GT(rep->observability_index, 0.0);

  // Independent check: the numerical rank of the finite-difference Jacobian is 19 and the
  // chosen columns are independent.
  Eigen::MatrixXd j = FdDistanceJacobian(kinematics::Rb5_850(), obs);
  // Columns below the difference noise (~1e-8) are zero columns (d1, theta1, beta1).
  const double max_norm = j.colwise().norm().maxCoeff();
  for (Eigen::Index c = 0; c < j.cols(); ++c) {
    const double n = j.col(c).norm();
    if (n > 1e-6 * max_norm) {
      j.col(c) /= n;
    } else {
      j.col(c).setZero();
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j);
  const auto sv = svd.singularValues();
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv[i] > 1e-6 * sv[0];
  EXPECT_EQ(rank, 19);
  Eigen::MatrixXd sub(j.rows(), 19);
  for (int i = 0; i < 19; ++i)
    sub.col(i) = j.col(rep->identifiable_indices[static_cast<size_t>(i)]);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd_sub(sub);
  const double cond = svd_sub.singularValues()[0] / svd_sub.singularValues()[18];
  EXPECT_NEAR(cond, rep->condition_number, 1e-3 * rep->condition_number);
}

TEST(Identifiability, PinnedAndFreedParameters) {
  const auto obs = ToObservations(PaperCell(2, 0.02));
  CalibrationOptions o;
  o.pinned_parameters = {"beta2", "a1"};
  o.freed_parameters = {"tool_z"};
  auto rep = AnalyzeIdentifiability(kinematics::Rb5_850(), obs, o);
  ASSERT_TRUE(rep.ok());
  auto p = [&](const std::string& name) {
    return rep->parameters[static_cast<size_t>(*kinematics::ParameterIndex(name, 6))];
  };
  EXPECT_FALSE(p("beta2").identifiable);
  EXPECT_EQ(p("beta2").reason, "pinned by user");
  EXPECT_FALSE(p("a1").identifiable);
  EXPECT_TRUE(p("tool_z").identifiable);
  // tool_z now takes the direction of d6, which becomes dependent.
  EXPECT_FALSE(p("d6").identifiable);
  EXPECT_NE(p("d6").reason.find("tool_z"), std::string::npos) << p("d6").reason;
  EXPECT_EQ(rep->rank, 17);
}

TEST(Identifiability, AllPairsAndPositionModel) {
  const auto obs = ToObservations(PaperCell(3, 0.02));
  CalibrationOptions o;  // all pairs
  auto all = AnalyzeIdentifiability(kinematics::Rb5_850(), obs, o);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->rank, 19);
  EXPECT_EQ(all->num_residuals, 64 * 63 / 2);
  o.model = MeasurementModel::kPosition;
  auto pos = AnalyzeIdentifiability(kinematics::Rb5_850(), obs, o);
  ASSERT_TRUE(pos.ok());
  EXPECT_EQ(pos->num_residuals, 3 * 64);
  const auto& d1 = pos->parameters[2];
  EXPECT_EQ(d1.name, "d1");
  EXPECT_FALSE(d1.identifiable);
  EXPECT_NE(d1.reason.find("scanner_tz"), std::string::npos) << d1.reason;
  // Positions with an unknown scanner transform carry the same information on the arm as
  // distances (both are invariant to a rigid motion of the base): again 19.
  EXPECT_EQ(pos->rank, 19);
}

}  // namespace
}  // namespace calib::calibration
