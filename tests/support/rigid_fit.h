// The least-squares rigid fit of one point set onto another, computed by the tests
// themselves (Kabsch / Horn's closed form with an SVD), independently of the library's
// Eigen::umeyama, and the distances left after it. Header-only (Eigen).
#ifndef CALIB_TESTS_SUPPORT_RIGID_FIT_H_
#define CALIB_TESTS_SUPPORT_RIGID_FIT_H_

#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <cstddef>
#include <vector>

namespace calib::testing {

// The rotation and translation (R, t) minimising sum_k |R a_k + t - b_k|^2 (a proper
// rotation: no reflection). a and b have the same size, at least 3 points.
struct RigidFit {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
};
inline RigidFit FitRigid(const std::vector<Eigen::Vector3d>& a,
                         const std::vector<Eigen::Vector3d>& b) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < a.size(); ++k) {
    ca += a[k];
    cb += b[k];
  }
  ca /= static_cast<double>(a.size());
  cb /= static_cast<double>(b.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < a.size(); ++k) h += (a[k] - ca) * (b[k] - cb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  return {r, cb - r * ca};
}

// Mean and max of |R a_k + t - b_k| after FitRigid(a, b).
struct RigidFitErrors {
  double mean_mm = 0.0;
  double max_mm = 0.0;
};
inline RigidFitErrors ErrorsAfterRigidFit(const std::vector<Eigen::Vector3d>& a,
                                          const std::vector<Eigen::Vector3d>& b) {
  const RigidFit fit = FitRigid(a, b);
  RigidFitErrors e;
  for (size_t k = 0; k < a.size(); ++k) {
    const double d = (fit.rotation * a[k] + fit.translation - b[k]).norm();
    e.mean_mm += d / static_cast<double>(a.size());
    e.max_mm = std::max(e.max_mm, d);
  }
  return e;
}

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_RIGID_FIT_H_
