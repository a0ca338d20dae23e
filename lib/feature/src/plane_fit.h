// Local plane fits by principal component analysis, shared by the hypothesis stages.
#ifndef CALIB_FEATURE_SRC_PLANE_FIT_H_
#define CALIB_FEATURE_SRC_PLANE_FIT_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace calib::feature::internal {

// The PCA of a point set: its mean, and the eigen-decomposition of its covariance.
struct Pca {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  // Unit eigenvector of the smallest eigenvalue (the plane normal; its sign is arbitrary).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  // Eigenvalues of the covariance (mm^2), ascending, clamped at 0.
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();
};

// PCA of the points pts[i], i in `idx` (not empty).
Pca FitPca(const std::vector<Eigen::Vector3d>& pts, const std::vector<std::uint32_t>& idx);

// Keeps at most `cap` of the indices, evenly spaced (deterministic).
void Thin(std::vector<std::uint32_t>* idx, std::size_t cap);

// `n` or -n, whichever points from `p` towards `viewpoint`.
Eigen::Vector3d TowardsViewpoint(const Eigen::Vector3d& n, const Eigen::Vector3d& p,
                                 const Eigen::Vector3d& viewpoint);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_PLANE_FIT_H_
