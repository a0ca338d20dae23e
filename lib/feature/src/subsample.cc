#include "subsample.h"

#include <algorithm>
#include <cstdint>
#include <limits>

#include "absl/strings/str_cat.h"

namespace calib::feature::internal {

using Eigen::Vector3d;

absl::Status CheckCloudSize(const cloud::PointCloud& cloud, const ApexOptions& options) {
  const std::size_t n = cloud.size();
  if (n < options.min_cloud_points) {
    return absl::InvalidArgumentError(absl::StrCat("the cloud has ", n, " points, at least ",
                                                   options.min_cloud_points,
                                                   " needed (min_cloud_points)"));
  }
  if (n > std::numeric_limits<std::uint32_t>::max() / 2) {
    return absl::InvalidArgumentError(absl::StrCat("the cloud has ", n, " points, too many"));
  }
  return absl::OkStatus();
}

absl::Status NonFiniteError(std::size_t count) {
  return absl::InvalidArgumentError(absl::StrCat(
      "the cloud has ", count, count == 1 ? " point" : " points (at least)",
      " with a non-finite (NaN or Inf) coordinate: drop such points first (the scan readers "
      "of calib::cloud do)"));
}

absl::Status CheckAllFinite(const cloud::PointCloud& cloud) {
  std::size_t bad = 0;
  for (const Eigen::Vector3f& p : cloud.points) bad += p.allFinite() ? 0 : 1;
  if (bad > 0) return NonFiniteError(bad);
  return absl::OkStatus();
}

absl::StatusOr<CentredSubsample> DrawCentredSubsample(const cloud::PointCloud& cloud,
                                                      const ApexOptions& options,
                                                      std::mt19937_64& rng) {
  const std::size_t n = cloud.size();
  const std::size_t n_sub = std::min(n, options.sample_cloud_points);
  CentredSubsample sub;
  sub.whole_cloud = n_sub == n;
  std::vector<Vector3d>& pts = sub.points;
  pts.reserve(n_sub);
  if (sub.whole_cloud) {
    for (const Eigen::Vector3f& p : cloud.points) pts.push_back(p.cast<double>());
  } else {
    for (std::size_t k = 0; k < n_sub; ++k) pts.push_back(cloud.points[rng() % n].cast<double>());
  }
  Vector3d centre = Vector3d::Zero();
  for (const Vector3d& p : pts) {
    if (!p.allFinite()) return NonFiniteError(1);
    centre += p;
  }
  centre /= static_cast<double>(pts.size());
  for (Vector3d& p : pts) p -= centre;
  sub.centre = centre;
  sub.viewpoint = -centre;
  return sub;
}

}  // namespace calib::feature::internal
