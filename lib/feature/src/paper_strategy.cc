// kPaper: the source paper's algorithm (docs/method.md, section 2), no refit.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "calib/base/rotation.h"
#include "calib/base/status_macros.h"
#include "corner_search.h"
#include "plane_clustering.h"
#include "plane_sampling.h"
#include "strategies.h"
#include "subsample.h"
#include "voxel_grid.h"

namespace calib::feature::internal {

absl::StatusOr<ApexResult> EstimatePaper(const cloud::PointCloud& cloud,
                                         const ApexOptions& options) {
  const ApexOptions& o = options;
  std::mt19937_64 rng(o.seed);
  ASSIGN_OR_RETURN(const CentredSubsample sub, DrawCentredSubsample(cloud, o, rng));
  // The subsample's points are checked; the Eq. 2 estimate never reads the rest.
  if (!sub.whole_cloud) {
    RETURN_IF_ERROR(CheckAllFinite(cloud));
  }
  const VoxelGrid grid(sub.points, o.sample_radius_mm);
  const std::vector<PlaneSample> samples = PaperSamples(sub.points, grid, sub.viewpoint, o, rng);
  PlaneClusterer clusterer(o);
  for (std::uint32_t s = 0; s < samples.size(); ++s) clusterer.Add(samples[s], s);
  const std::vector<PlaneGroup>& groups = clusterer.groups();
  ASSIGN_OR_RETURN(const Corner best, FindJigCorner(groups, samples.size(), sub.centre, o));

  ApexResult result;
  for (int j = 0; j < 3; ++j) {
    const PlaneGroup& g =
        groups[static_cast<std::size_t>(best.groups[static_cast<std::size_t>(j)])];
    FaceFit& f = result.faces[static_cast<std::size_t>(j)];
    f.normal = g.normal;
    f.centroid_mm = g.centroid + sub.centre;
    double ss = 0.0;
    std::size_t cnt = 0;
    for (const std::uint32_t s : g.members) {
      for (const std::uint32_t i : samples[s].points) {
        const double d = g.normal.dot(sub.points[i] - g.centroid);
        ss += d * d;
        ++cnt;
      }
    }
    f.num_points = cnt;
    f.rms_residual_mm = cnt > 0 ? std::sqrt(ss / static_cast<double>(cnt)) : 0.0;
    result.points_used += cnt;
  }
  result.apex_mm = best.apex + sub.centre;
  result.rotation = base::NearestRotation(CornerAxes(best, groups));
  result.refine_iterations = 0;
  return result;
}

}  // namespace calib::feature::internal
