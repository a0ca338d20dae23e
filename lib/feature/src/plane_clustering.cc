#include "plane_clustering.h"

#include <cmath>
#include <utility>

#include "calib/base/units.h"

namespace calib::feature::internal {

using Eigen::Vector3d;

PlaneClusterer::PlaneClusterer(const ApexOptions& options)
    : cos_p_(std::cos(options.parallel_deg * kDegToRad)),
      sin_band_(std::sin(options.in_plane_band_deg * kDegToRad)),
      max_height_(options.max_height_mm) {}

void PlaneClusterer::Add(const PlaneSample& smp, std::uint32_t index) {
  bool passed_12 = false;
  for (PlaneGroup& g : groups_) {
    // 1. parallel.
    if (std::abs(smp.normal.dot(g.normal)) < cos_p_) continue;
    // 2. in the plane: v = (c_s - c_g)/|c_s - c_g| at 90 +- band from both normals.
    const Vector3d d = smp.centroid - g.centroid;
    const double dist = d.norm();
    if (dist > 1e-9) {
      const Vector3d v = d / dist;
      if (std::abs(v.dot(smp.normal)) > sin_band_ || std::abs(v.dot(g.normal)) > sin_band_) {
        continue;
      }
    }
    passed_12 = true;
    // 3. height (Eq. 1).
    if (std::abs(g.normal.dot(d)) > max_height_) continue;
    // Join: running means.
    g.centroid_sum += smp.centroid;
    g.normal_sum += smp.normal.dot(g.normal) >= 0.0 ? smp.normal : Vector3d(-smp.normal);
    ++g.support;
    g.centroid = g.centroid_sum / g.support;
    g.normal = g.normal_sum.normalized();
    g.members.push_back(index);
    return;
  }
  if (passed_12) return;  // failed only the height test: dropped
  PlaneGroup g;
  g.centroid_sum = g.centroid = smp.centroid;
  g.normal_sum = g.normal = smp.normal;
  g.support = 1;
  g.members.push_back(index);
  groups_.push_back(std::move(g));
}

}  // namespace calib::feature::internal
