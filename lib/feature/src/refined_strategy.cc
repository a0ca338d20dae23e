// kRefined: plane hypotheses on the subsample, then full-cloud face-inlier re-selection and
// a rigid-jig fit, repeated with a narrowing band.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <random>
#include <vector>

#include "calib/base/rotation.h"
#include "calib/base/status_macros.h"
#include "corner_search.h"
#include "face_inliers.h"
#include "plane_clustering.h"
#include "plane_sampling.h"
#include "rigid_fit.h"
#include "strategies.h"
#include "subsample.h"
#include "voxel_grid.h"

namespace calib::feature::internal {
namespace {

using Eigen::Vector3d;

// The refinement's state across passes.
struct RefineState {
  FaceRegions regions;                 // the current pose (local frame) and bands
  std::array<FaceMoments, 3> moments;  // the last pass's face inliers
  std::size_t non_finite = 0;          // non-finite points seen by the last pass
  double moved_mm = 0.0;               // apex movement of the last complete pass
  bool converged = false;              // the last complete pass moved little, bands stable
};

// One pass on every `stride`-th point: select the inliers, fit the rigid jig, narrow the
// bands to band_sigmas x RMS. False (pose, bands, moved_mm and converged unchanged) when
// the pass saw a non-finite point or a face has fewer than 3 inliers.
bool RefinePass(const cloud::PointCloud& cloud, std::size_t stride, const ApexOptions& o,
                RefineState* st) {
  FaceRegions& regions = st->regions;
  const Vector3d before = regions.apex_local;
  st->non_finite = SelectFaceInliers(cloud.points, stride, regions, &st->moments);
  if (st->non_finite > 0) return false;
  for (const FaceMoments& fm : st->moments) {
    if (fm.count() < 3) return false;
  }
  RigidFit(st->moments, &regions.apex_local, &regions.rotation);
  bool band_narrowed = false;
  for (int j = 0; j < 3; ++j) {
    const auto js = static_cast<std::size_t>(j);
    const double rms = RigidRms(st->moments[js], regions.apex_local, regions.rotation, j);
    double& band = regions.band_mm[js];
    const double new_band = std::clamp(o.band_sigmas * rms, o.min_band_mm, band);
    if (new_band < 0.9 * band) band_narrowed = true;
    band = new_band;
  }
  st->moved_mm = (regions.apex_local - before).norm();
  st->converged = st->moved_mm < o.convergence_mm && !band_narrowed;
  return true;
}

// Runs the passes from the hypothesis in `st`: for clouds above coarse_refine_points, on
// every k-th point until stable; then at full resolution until stable (after a coarse
// stage, one pass, or two if the first moved the apex by 5 % of the band or more). Returns
// the number of full-resolution passes.
int Refine(const cloud::PointCloud& cloud, const ApexOptions& o, RefineState* st) {
  const std::size_t n = cloud.size();
  const std::size_t stride =
      n > o.coarse_refine_points ? n / o.coarse_refine_points : std::size_t{1};
  bool ok = true;
  if (stride > 1) {
    for (int k = 0; k < o.max_refine_iterations && ok; ++k) {
      ok = RefinePass(cloud, stride, o, st);
      if (st->converged) break;
    }
  }
  st->converged = false;
  int passes = 0;
  for (int k = 0; k < o.max_refine_iterations && ok; ++k) {
    ok = RefinePass(cloud, 1, o, st);
    ++passes;
    if (st->converged) break;
    if (stride > 1) {
      const std::array<double, 3>& band = st->regions.band_mm;
      const double min_band = *std::min_element(band.begin(), band.end());
      if (k >= 1 || st->moved_mm < 0.05 * min_band) break;
    }
  }
  return passes;
}

}  // namespace

absl::StatusOr<ApexResult> EstimateRefined(const cloud::PointCloud& cloud,
                                           const ApexOptions& options) {
  const ApexOptions& o = options;
  const double leg = o.jig.leg_length_mm;
  RefineState st;
  {
    // Non-finite points outside the subsample are found by the full-resolution passes.
    std::mt19937_64 rng(o.seed);
    ASSIGN_OR_RETURN(const CentredSubsample sub, DrawCentredSubsample(cloud, o, rng));
    const VoxelGrid grid(sub.points, o.sample_radius_mm);
    PlaneClusterer clusterer(o);
    const std::vector<PlaneSample> samples =
        PatchSamples(sub.points, grid, sub.viewpoint, o, rng, &clusterer);
    ASSIGN_OR_RETURN(const Corner best,
                     FindJigCorner(clusterer.groups(), samples.size(), sub.centre, o));
    // The local frame is at a float origin (so cloud - origin is exact); the hypothesis
    // apex is at the rest in it.
    const Vector3d origin = best.apex + sub.centre;
    st.regions.origin = origin.cast<float>();
    st.regions.apex_local = origin - st.regions.origin.cast<double>();
    st.regions.rotation = base::NearestRotation(CornerAxes(best, clusterer.groups()));
  }
  st.regions.band_mm = {o.initial_band_mm, o.initial_band_mm, o.initial_band_mm};
  st.regions.reach_mm = static_cast<float>(leg + o.edge_margin_mm + 2.0 * o.initial_band_mm);
  st.regions.face_limit_mm = leg + o.edge_margin_mm;

  const int passes = Refine(cloud, o, &st);
  if (st.non_finite > 0) return NonFiniteError(st.non_finite);

  ApexResult result;
  const Vector3d origin = st.regions.origin.cast<double>();
  result.refine_iterations = passes;
  result.apex_mm = origin + st.regions.apex_local;
  result.rotation = st.regions.rotation;
  for (int j = 0; j < 3; ++j) {
    const FaceMoments& fm = st.moments[static_cast<std::size_t>(j)];
    FaceFit& f = result.faces[static_cast<std::size_t>(j)];
    f.num_points = fm.count();
    result.points_used += f.num_points;
    if (f.num_points >= 3) {
      Vector3d centroid;
      FreePlane(fm, -st.regions.rotation.col(j), &f.normal, &centroid);
      f.centroid_mm = centroid + origin;
      f.rms_residual_mm = RigidRms(fm, st.regions.apex_local, st.regions.rotation, j);
    }
  }
  return result;
}

}  // namespace calib::feature::internal
