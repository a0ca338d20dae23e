#include "face_inliers.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calib::feature::internal {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

std::size_t SelectFaceInliers(const std::vector<Eigen::Vector3f>& cloud, std::size_t stride,
                              const FaceRegions& regions, std::array<FaceMoments, 3>* moments) {
  const Eigen::Vector3f& origin = regions.origin;
  const Matrix3d rt = regions.rotation.transpose();
  const Vector3d a = regions.apex_local;
  const std::array<double, 3> band = regions.band_mm;
  const double limit = regions.face_limit_mm;
  const float reach2 = regions.reach_mm * regions.reach_mm;
  const double max_band = std::max({band[0], band[1], band[2]});
  std::size_t non_finite = 0;
  // Accumulate the 10 unique entries per face (upper triangle of [y;1][y;1]^T).
  std::array<std::array<double, 10>, 3> acc{};
  const std::size_t n = cloud.size();
  for (std::size_t i = 0; i < n; i += stride) {
    const Eigen::Vector3f pf = cloud[i] - origin;
    if (!(pf.squaredNorm() <= reach2)) {
      if (!pf.allFinite()) ++non_finite;
      continue;
    }
    const Vector3d y = pf.cast<double>();
    const Vector3d q = rt * (y - a);
    // Most points within reach are on no face (the flange, outliers): one cheap test.
    if (std::min({std::abs(q[0]), std::abs(q[1]), std::abs(q[2])}) >= max_band) continue;
    int best = -1;
    double best_abs = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 3; ++j) {
      const double aq = std::abs(q[j]);
      if (aq >= band[static_cast<std::size_t>(j)] || aq >= best_abs) continue;
      const int k = (j + 1) % 3;
      const int l = (j + 2) % 3;
      const double bj = band[static_cast<std::size_t>(j)];
      if (q[k] < -bj || q[l] < -bj || q[k] + q[l] > limit) continue;
      best = j;
      best_abs = aq;
    }
    if (best < 0) continue;
    std::array<double, 10>& s = acc[static_cast<std::size_t>(best)];
    s[0] += y.x() * y.x();
    s[1] += y.x() * y.y();
    s[2] += y.x() * y.z();
    s[3] += y.x();
    s[4] += y.y() * y.y();
    s[5] += y.y() * y.z();
    s[6] += y.y();
    s[7] += y.z() * y.z();
    s[8] += y.z();
    s[9] += 1.0;
  }
  for (int j = 0; j < 3; ++j) {
    const std::array<double, 10>& s = acc[static_cast<std::size_t>(j)];
    Matrix4d& m = (*moments)[static_cast<std::size_t>(j)].m;
    m << s[0], s[1], s[2], s[3], s[1], s[4], s[5], s[6], s[2], s[5], s[7], s[8], s[3], s[6], s[8],
        s[9];
  }
  return non_finite;
}

}  // namespace calib::feature::internal
