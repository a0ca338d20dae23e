// The primitives of a synthetic scene placed in the scanner frame, and whether one hides
// a surface point from the scanner at the origin. Internal to calib::sim.
#ifndef CALIB_SIM_SRC_OCCLUSION_H_
#define CALIB_SIM_SRC_OCCLUSION_H_

#include <Eigen/Core>
#include <vector>

#include "calib/feature/jig.h"
#include "calib/sim/scanner.h"

namespace calib::sim::internal {

// One jig placed in the scanner frame (millimetres), with what occlusion tests need.
struct PlacedJig {
  Eigen::Vector3d apex;
  Eigen::Matrix3d rotation;
  Eigen::Matrix3d rotation_t;                            // rotation^T: scanner -> jig frame
  Eigen::Vector3d origin_jig = Eigen::Vector3d::Zero();  // the scanner origin, jig frame
  double leg = 0.0;
  // Flange disc (when enabled): centre, unit normal towards the apex side, an orthonormal
  // basis of its plane, radius.
  bool has_flange = false;
  Eigen::Vector3d flange_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d flange_normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d flange_u = Eigen::Vector3d::Zero();
  Eigen::Vector3d flange_v = Eigen::Vector3d::Zero();
  double flange_radius = 0.0;
  // Bounding sphere of the tetrahedron, for a quick reject.
  Eigen::Vector3d sphere_centre = Eigen::Vector3d::Zero();
  double sphere_radius2 = 0.0;
};

// The jig of leg `leg_mm` at `pose`, with its flange disc when options.flange_plate: a
// disc of flange_radius_mm on the jig axis, flange_offset_mm beyond the base plane.
PlacedJig PlaceJig(const feature::JigPose& pose, double leg_mm, const ScanOptions& options);

// The background wall z = z, |x|, |y| <= half (millimetres).
struct Wall {
  bool enabled = false;
  double z = 0.0;
  double half = 0.0;
};

// What a surface point belongs to, so that it is not tested against itself.
struct Owner {
  int jig = -1;  // -1: the wall
  bool is_flange = false;
};

// Is the surface point p (scanner frame) hidden from the scanner by any other primitive,
// i.e. does the segment origin -> p meet one before 1 - 1e-9 of its length? A face point
// is never hidden by its own tetrahedron (a front-facing face of a convex solid is where
// the viewing ray enters it), nor a flange point by its own disc, nor the wall by itself.
bool Occluded(const std::vector<PlacedJig>& jigs, const Wall& wall, const Owner& owner,
              const Eigen::Vector3d& p);

}  // namespace calib::sim::internal

#endif  // CALIB_SIM_SRC_OCCLUSION_H_
