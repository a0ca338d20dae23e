#include "statistics.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>

#include "fit.h"

namespace calib::calibration::internal {

// With M = J^T J = D Ms D (D: column norms) and Ms = L L^T:
//   (J^T J)^-1 J^T G = D^-1 L^-T L^-1 D^-1 J^T G,   trace(H G G^T) = |L^-1 D^-1 J^T G|^2.
// With Bs = Ms^-1 D^-1 J^T G the covariance is D^-1 Bs Bs^T D^-1 sigma^2, so the
// correlation is Bs Bs^T normalised by its diagonal (neither D nor sigma enters).
ParameterCovariance SandwichCovariance(const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                                       const Eigen::MatrixXd& jt_g, double g_squared_norm,
                                       double* sigma) {
  const Eigen::Index p = j.cols();
  const Eigen::MatrixXd jtj = j.transpose() * j;
  const Eigen::VectorXd d = jtj.diagonal().cwiseMax(1e-300).cwiseSqrt();
  const Eigen::MatrixXd ms = d.cwiseInverse().asDiagonal() * jtj * d.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd jg = d.cwiseInverse().asDiagonal() * jt_g;
  Eigen::MatrixXd bs;  // Ms^-1 D^-1 J^T G
  double trace_h = 0;  // trace(H G G^T)
  Eigen::LLT<Eigen::MatrixXd> llt(ms);
  if (llt.info() == Eigen::Success) {
    const Eigen::MatrixXd x = llt.matrixL().solve(jg);
    bs = llt.matrixU().solve(x);
    trace_h = x.squaredNorm();
  } else {  // numerically singular: least-squares fallback
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(ms);
    bs = cod.solve(jg);
    trace_h = (jg.transpose() * bs).trace();
  }
  const double trace = g_squared_norm - trace_h;
  const double sigma2 = trace > 0 ? r.squaredNorm() / trace : 0.0;
  *sigma = std::sqrt(sigma2);
  ParameterCovariance out;
  out.std_errors.resize(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    out.std_errors[i] = std::sqrt(bs.row(i).squaredNorm() * sigma2) / d[i];
  }
  const Eigen::MatrixXd bbt = bs * bs.transpose();
  const Eigen::VectorXd norm = bbt.diagonal().cwiseSqrt();
  out.correlation = Eigen::MatrixXd::Zero(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    for (Eigen::Index k = 0; k < p; ++k) {
      if (norm[i] > 0 && norm[k] > 0) out.correlation(i, k) = bbt(i, k) / (norm[i] * norm[k]);
    }
    if (norm[i] > 0) out.correlation(i, i) = 1.0;
  }
  return out;
}

ParameterCovariance Covariance(const Problem& problem, const State& state,
                               const std::vector<int>& free, double* sigma_mm) {
  Eigen::VectorXd r;
  Eigen::MatrixXd jfull;
  Evaluate(problem, state, &r, &jfull);
  const Eigen::MatrixXd j = Columns(jfull, free);
  return SandwichCovariance(j, r, TransposeTimesMeasurementJacobian(problem, j),
                            MeasurementJacobianSquaredNorm(problem), sigma_mm);
}

void SummariseFolds(KFoldStats* kf) {
  const double k = static_cast<double>(kf->folds.size());
  kf->mean_test_rms_before_mm = 0;
  kf->mean_test_rms_after_mm = 0;
  for (const FoldResult& f : kf->folds) {
    kf->mean_test_rms_before_mm += f.test_before.rms_mm / k;
    kf->mean_test_rms_after_mm += f.test_after.rms_mm / k;
  }
  double var = 0;
  for (const FoldResult& f : kf->folds) {
    var += (f.test_after.rms_mm - kf->mean_test_rms_after_mm) *
           (f.test_after.rms_mm - kf->mean_test_rms_after_mm);
  }
  kf->std_test_rms_after_mm = kf->folds.size() > 1 ? std::sqrt(var / (k - 1)) : 0.0;
}

}  // namespace calib::calibration::internal
