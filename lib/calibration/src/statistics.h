// Private: standard errors and correlation of the identified parameters, and the k-fold
// summary.
#ifndef CALIB_CALIBRATION_SRC_STATISTICS_H_
#define CALIB_CALIBRATION_SRC_STATISTICS_H_

#include <Eigen/Core>
#include <vector>

#include "calib/calibration/result.h"
#include "problem.h"

namespace calib::calibration::internal {

// What the covariance of the estimated columns gives: each column's standard error and
// the correlation matrix rho_ij = C_ij / sqrt(C_ii C_jj) (p x p, unit diagonal; a row and
// column of zeros for a column whose variance is 0).
struct ParameterCovariance {
  Eigen::VectorXd std_errors;
  Eigen::MatrixXd correlation;
};

// The covariance figures (internal units: mm, rad) of the columns `free` at `state`, with
// the sandwich covariance of calibrate.h; *sigma_mm receives the estimated per-axis apex
// noise.
ParameterCovariance Covariance(const Problem& problem, const State& state,
                               const std::vector<int>& free, double* sigma_mm);

// The same from the pieces: the Jacobian J (m x p) of the free columns, the residuals r,
// J^T G (p x q, G = d(residuals)/d(measurements)) and |G|_F^2. The covariance is
//   (J^T J)^-1 J^T G G^T J (J^T J)^-1 sigma^2,   sigma^2 = r^T r / trace((I - H) G G^T),
// H = J (J^T J)^-1 J^T; with G = I it is the textbook (J^T J)^-1 r^T r / (m - p).
ParameterCovariance SandwichCovariance(const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                                       const Eigen::MatrixXd& jt_g, double g_squared_norm,
                                       double* sigma);

// Fills the means and the sample standard deviation of kfold->folds.
void SummariseFolds(KFoldStats* kfold);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_STATISTICS_H_
