// Stage 3 of both strategies: plane samples (local plane hypotheses) and their incremental
// clustering into plane groups (the paper's section 2.2).
#ifndef CALIB_FEATURE_SRC_PLANE_CLUSTERING_H_
#define CALIB_FEATURE_SRC_PLANE_CLUSTERING_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "calib/feature/apex.h"

namespace calib::feature::internal {

// One local plane hypothesis, in the centred frame of the subsample (mm).
struct PlaneSample {
  Eigen::Vector3d centroid;
  Eigen::Vector3d normal;               // unit, towards the viewpoint
  std::array<std::uint32_t, 4> points;  // kPaper: the 4 sampled points; kRefined: unused
};

// A cluster of plane samples: running means of their centroids and normals.
struct PlaneGroup {
  Eigen::Vector3d centroid_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
  int support = 0;                                    // number of samples
  std::vector<std::uint32_t> members;                 // sample indices, in order of Add
};

// Incremental plane clustering. Each sample joins the first group that passes the three
// tests of ApexOptions (parallel within parallel_deg; the direction between the
// centroids at 90 +- in_plane_band_deg from both normals; the sample's centroid within
// max_height_mm of the group's plane, Eq. 1); it founds a new group if it passes the first
// two for no group, and is dropped if it fails only the height test.
class PlaneClusterer {
 public:
  explicit PlaneClusterer(const ApexOptions& options);

  // Adds sample `smp`, whose index in the caller's sample list is `index`.
  void Add(const PlaneSample& smp, std::uint32_t index);

  const std::vector<PlaneGroup>& groups() const { return groups_; }

 private:
  double cos_p_;
  double sin_band_;
  double max_height_;
  std::vector<PlaneGroup> groups_;
};

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_PLANE_CLUSTERING_H_
