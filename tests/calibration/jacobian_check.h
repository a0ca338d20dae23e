// Shared by the calibration tests that check a problem's analytic Jacobian (problem.h)
// against central differences of its own residuals.
#ifndef CALIB_TESTS_CALIBRATION_JACOBIAN_CHECK_H_
#define CALIB_TESTS_CALIBRATION_JACOBIAN_CHECK_H_

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "problem.h"

namespace calib::calibration::testing {

// Every column c of `j` (the Jacobian of `problem` at `state`) against the central
// difference (r(state + h e_c) - r(state - h e_c)) / 2h, h = 1e-6 in the column's internal
// unit, to 1e-5 relative; `what` labels the failures.
inline void ExpectJacobianMatchesCentralDifferences(const internal::Problem& problem,
                                                    const internal::State& state,
                                                    const Eigen::MatrixXd& j,
                                                    const std::string& what) {
  const int cols = problem.num_columns(state.robot.num_joints());
  ASSERT_EQ(j.cols(), cols) << what;
  const double h = 1e-6;
  for (int c = 0; c < cols; ++c) {
    internal::State plus = state, minus = state;
    internal::ApplyStep({c}, Eigen::VectorXd::Constant(1, h), &plus);
    internal::ApplyStep({c}, Eigen::VectorXd::Constant(1, -h), &minus);
    Eigen::VectorXd rp, rm;
    internal::Evaluate(problem, plus, &rp, nullptr);
    internal::Evaluate(problem, minus, &rm, nullptr);
    const Eigen::VectorXd fd = (rp - rm) / (2 * h);
    EXPECT_LT((fd - j.col(c)).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + fd.cwiseAbs().maxCoeff()))
        << what << " column " << c;
  }
}

}  // namespace calib::calibration::testing

#endif  // CALIB_TESTS_CALIBRATION_JACOBIAN_CHECK_H_
