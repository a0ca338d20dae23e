// kRefined: re-selection of each face's inlier points from the full cloud.
#ifndef CALIB_FEATURE_SRC_FACE_INLIERS_H_
#define CALIB_FEATURE_SRC_FACE_INLIERS_H_

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

#include "rigid_fit.h"

namespace calib::feature::internal {

// Where the faces are: the jig's current pose in a local frame, and each face's band.
struct FaceRegions {
  // The local frame's origin in the scanner frame: a float point near the apex, so that
  // `cloud point - origin` is exact or nearly.
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  // Only points within this distance (mm) of `origin` are looked at further.
  float reach_mm = 0.0f;
  // The jig's pose in the local frame: apex (mm) and rotation (columns: jig axes).
  Eigen::Vector3d apex_local = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  // Half-width (mm) of the band around face j.
  std::array<double, 3> band_mm = {0.0, 0.0, 0.0};
  // The face's triangle, grown: q_k + q_l <= this (leg + edge margin, mm).
  double face_limit_mm = 0.0;
};

// One pass over every `stride`-th point of `cloud` (read in place, no allocation): a point
// q (jig coordinates) is an inlier of face j when |q_j| < band_j, the two other
// coordinates are >= -band_j and their sum is at most face_limit_mm; the nearest such face
// wins. Sets (*moments)[j] to the moments of face j's inliers, in the local frame.
// Returns the number of non-finite points seen (any makes the pass meaningless).
std::size_t SelectFaceInliers(const std::vector<Eigen::Vector3f>& cloud, std::size_t stride,
                              const FaceRegions& regions, std::array<FaceMoments, 3>* moments);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_FACE_INLIERS_H_
