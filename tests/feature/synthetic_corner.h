// Test helper: point clouds of a cube corner built point by point (not by the simulator),
// so that every face's point count, extent, noise and tilt are known by construction.
#ifndef CALIB_TESTS_FEATURE_SYNTHETIC_CORNER_H_
#define CALIB_TESTS_FEATURE_SYNTHETIC_CORNER_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <random>

#include "calib/base/units.h"
#include "calib/cloud/point_cloud.h"
#include "calib/feature/jig.h"

namespace calib::feature::test_util {

// Face j of the corner: the jig-frame plane x_j = 0, with points p = a e_k + b e_l + t e_j
// ((j, k, l) cyclic), a and b uniform in [min_mm, max_mm] with a + b <= max_sum_mm, t
// uniform in [-noise_mm, noise_mm]; then rotated about the apex by `tilt` (jig frame).
struct SyntheticFace {
  int points = 4000;
  double min_mm = 2.0;
  double max_mm = 46.0;
  double max_sum_mm = 48.0;
  double noise_mm = 0.01;
  Eigen::Matrix3d tilt = Eigen::Matrix3d::Identity();
};

// The three faces, mapped to the scanner frame by `pose` (float points).
inline cloud::PointCloud SyntheticCorner(const JigPose& pose,
                                         const std::array<SyntheticFace, 3>& faces,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  cloud::PointCloud cloud;
  for (int j = 0; j < 3; ++j) {
    const SyntheticFace& face = faces[static_cast<std::size_t>(j)];
    std::uniform_real_distribution<double> in_plane(face.min_mm, face.max_mm);
    std::uniform_real_distribution<double> noise(-face.noise_mm, face.noise_mm);
    const Eigen::Vector3d ek = Eigen::Vector3d::Unit((j + 1) % 3);
    const Eigen::Vector3d el = Eigen::Vector3d::Unit((j + 2) % 3);
    for (int made = 0; made < face.points;) {
      const double a = in_plane(rng);
      const double b = in_plane(rng);
      if (a + b > face.max_sum_mm) continue;
      const Eigen::Vector3d p =
          face.tilt * (a * ek + b * el + noise(rng) * Eigen::Vector3d::Unit(j));
      cloud.points.push_back((pose.rotation * p + pose.apex_mm).cast<float>());
      ++made;
    }
  }
  return cloud;
}

// Rotation by `deg` degrees about jig axis `axis` (0, 1, 2).
inline Eigen::Matrix3d AxisRotation(int axis, double deg) {
  return Eigen::AngleAxisd(DegToRad(deg), Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

}  // namespace calib::feature::test_util

#endif  // CALIB_TESTS_FEATURE_SYNTHETIC_CORNER_H_
