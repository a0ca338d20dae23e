// Stage 1 of both strategies: the cloud checks and the centred hypothesis subsample.
#ifndef CALIB_FEATURE_SRC_SUBSAMPLE_H_
#define CALIB_FEATURE_SRC_SUBSAMPLE_H_

#include <Eigen/Core>
#include <cstddef>
#include <random>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/cloud/point_cloud.h"
#include "calib/feature/apex.h"

namespace calib::feature::internal {

// InvalidArgument when the cloud has fewer than min_cloud_points points, or more than
// 2^31 (point indices are 32-bit).
absl::Status CheckCloudSize(const cloud::PointCloud& cloud, const ApexOptions& options);

// InvalidArgument "the cloud has N point(s) ... with a non-finite (NaN or Inf)
// coordinate" (for `count` >= 1 such points; "at least" when count > 1).
absl::Status NonFiniteError(std::size_t count);

// InvalidArgument (NonFiniteError) when any point of `cloud` has a non-finite coordinate.
absl::Status CheckAllFinite(const cloud::PointCloud& cloud);

// The points the hypotheses are drawn from, in double, centred on their mean.
struct CentredSubsample {
  std::vector<Eigen::Vector3d> points;                  // centred frame, mm
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     // their mean, scanner frame
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();  // the scanner origin, centred frame
  // True when `points` is the whole cloud (it had at most sample_cloud_points points).
  bool whole_cloud = true;
};

// The whole cloud when it has at most sample_cloud_points points, else that many points
// drawn with replacement with `rng` (the first draws of the estimation). InvalidArgument
// (NonFiniteError(1)) when a drawn point is not finite; points not drawn are not checked.
absl::StatusOr<CentredSubsample> DrawCentredSubsample(const cloud::PointCloud& cloud,
                                                      const ApexOptions& options,
                                                      std::mt19937_64& rng);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_SUBSAMPLE_H_
