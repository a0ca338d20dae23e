// The cube-corner measurement jig.
//
// A cube cut along the diagonal plane through three of its vertices leaves a tetrahedron
// with one trirectangular corner, the apex. The jig frame has its origin at the apex and
// its axes along the three edges that meet there; the solid is
//
//     { x >= 0, y >= 0, z >= 0, x + y + z <= leg_length_mm }
//
// so the three measured faces are the coordinate planes x = 0, y = 0, z = 0 (right
// triangles with legs `leg_length_mm`), with outward normals -e_x, -e_y, -e_z. The base
// (the equilateral cut x + y + z = L) is bolted to the robot flange; the apex points away
// from the flange, towards the scanner.
//
// A jig pose (JigPose) maps jig coordinates to scanner coordinates: p_s = R p_j + apex.
#ifndef CALIB_FEATURE_JIG_H_
#define CALIB_FEATURE_JIG_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"

namespace calib::feature {

struct CubeCornerJig {
  double leg_length_mm = 50.0;  // length of the three edges meeting at the apex

  // InvalidArgument when leg_length_mm is not in (1, 1000).
  absl::Status Validate() const;
};

// Pose of the jig in the scanner frame.
struct JigPose {
  Eigen::Vector3d apex_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // columns: jig axes in scanner

  // Outward normal of face j (0, 1, 2) in the scanner frame: -rotation.col(j).
  Eigen::Vector3d FaceNormal(int j) const { return -rotation.col(j); }
};

}  // namespace calib::feature

#endif  // CALIB_FEATURE_JIG_H_
