// Small rotation helpers of the apex estimation.
#ifndef CALIB_FEATURE_SRC_ROTATION_H_
#define CALIB_FEATURE_SRC_ROTATION_H_

#include <Eigen/Core>

namespace calib::feature::internal {

// The proper rotation nearest to `m` in the Frobenius norm (SVD projection; the smallest
// singular direction is flipped when U V^T is a reflection).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

// The cross-product matrix of v: Skew(v) * w = v x w.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_ROTATION_H_
