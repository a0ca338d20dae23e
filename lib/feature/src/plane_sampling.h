// Stage 2 of both strategies: drawing plane hypotheses (plane samples) from the centred
// subsample.
#ifndef CALIB_FEATURE_SRC_PLANE_SAMPLING_H_
#define CALIB_FEATURE_SRC_PLANE_SAMPLING_H_

#include <Eigen/Core>
#include <random>
#include <vector>

#include "calib/feature/apex.h"
#include "plane_clustering.h"
#include "voxel_grid.h"

namespace calib::feature::internal {

// kPaper: up to options.num_samples 4-point local sample sets (a random seed point and 3
// distinct random neighbours within sample_radius_mm) that pass the paper's three
// filters: spread (each point spread_min_mm..spread_max_mm from the set's centroid),
// normal agreement (the 4 per-point PCA normals, radius normal_radius_mm, pairwise within
// normal_agreement_deg) and coplanarity (the 4 triangles' normals within
// triangle_agreement_deg of the mean point normal). A sample's normal is the mean of its
// triangle normals, oriented towards `viewpoint`. `grid` indexes `pts`.
std::vector<PlaneSample> PaperSamples(const std::vector<Eigen::Vector3d>& pts,
                                      const VoxelGrid& grid, const Eigen::Vector3d& viewpoint,
                                      const ApexOptions& options, std::mt19937_64& rng);

// kRefined: planar patches (a random seed point and at most 64 of its neighbours within
// sample_radius_mm, PCA fitted, trimmed at 3 x 1.4826 x MAD of the residuals and refitted,
// kept when sqrt(lambda_min / lambda_mid) <= patch_max_flatness), added to `clusterer` as
// they are drawn. Seeds on a group that already has 4 x min_group_support samples are
// skipped without being counted (at most options.num_patches are counted); drawing stops
// after 1000 such seeds in a row, or after 20 x num_patches draws.
std::vector<PlaneSample> PatchSamples(const std::vector<Eigen::Vector3d>& pts,
                                      const VoxelGrid& grid, const Eigen::Vector3d& viewpoint,
                                      const ApexOptions& options, std::mt19937_64& rng,
                                      PlaneClusterer* clusterer);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_PLANE_SAMPLING_H_
