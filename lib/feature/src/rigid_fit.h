// The rigid-jig least-squares fit of kRefined, on per-face moments.
//
// The jig's pose in a local frame is an apex a and a rotation R (columns: the jig axes);
// face j is the plane through a with normal n_j = R e_j. A point y of face j has the
// residual n_j . (y - a). Summed over the face's points, the squared residuals are
// v_j^T M_j v_j with v_j = [n_j; -n_j . a] and M_j = sum [y;1][y;1]^T (FaceMoments), so
// after one pass over the points every fit and residual costs O(1).
#ifndef CALIB_FEATURE_SRC_RIGID_FIT_H_
#define CALIB_FEATURE_SRC_RIGID_FIT_H_

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>

namespace calib::feature::internal {

// Sum over a face's points of [y;1][y;1]^T, y in the local frame (mm).
struct FaceMoments {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  // The number of points (m(3, 3)).
  std::size_t count() const { return static_cast<std::size_t>(std::llround(m(3, 3))); }
};

// Minimises sum_j v_j^T M_j v_j over (a, R) by Gauss-Newton (an SO(3) increment per step,
// at most 20 steps), starting at (*a, *r); *r stays a proper rotation. Stops early on
// a non-finite step (keeping the last finite pose) or when the step is below 1e-10 mm and
// 1e-12 rad.
void RigidFit(const std::array<FaceMoments, 3>& faces, Eigen::Vector3d* a, Eigen::Matrix3d* r);

// RMS residual (mm) of face j's points to the rigid jig's face j at pose (a, r); 0 for a
// face without points.
double RigidRms(const FaceMoments& fm, const Eigen::Vector3d& a, const Eigen::Matrix3d& r, int j);

// The independent least-squares (PCA) plane of a face's moments (at least 3 points): unit
// normal with the sign of `outward`, and centroid (local frame).
void FreePlane(const FaceMoments& fm, const Eigen::Vector3d& outward, Eigen::Vector3d* normal,
               Eigen::Vector3d* centroid);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_RIGID_FIT_H_
