// Small rotation and frame helpers shared by the libraries (apex estimation, calibration,
// the simulator, planning, compensation). Radians inside, as all of calib's math.
#ifndef CALIB_BASE_ROTATION_H_
#define CALIB_BASE_ROTATION_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace calib::base {

// The cross-product matrix of v: Skew(v) * w = v x w.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// The rotation vector (axis * angle, rad; angle in [0, pi]) of the rotation matrix `r`:
// SO(3)'s logarithm, the inverse of AngleAxis(|v|, v / |v|).
Eigen::Vector3d RotationVector(const Eigen::Matrix3d& r);

// The proper rotation nearest to `m` in the Frobenius norm (SVD projection; the smallest
// singular direction is flipped when U V^T is a reflection).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

// The frame at `origin` whose z axis points along `view` (any length > 0) and whose x axis
// is horizontal (perpendicular to the world z axis; for a vertical view, the world x axis
// made perpendicular to it): a camera or scanner frame looking along `view`. The returned
// isometry maps frame coordinates to world coordinates. `view` must be finite and nonzero.
Eigen::Isometry3d LookAlongFrame(const Eigen::Vector3d& origin, const Eigen::Vector3d& view);

}  // namespace calib::base

#endif  // CALIB_BASE_ROTATION_H_
