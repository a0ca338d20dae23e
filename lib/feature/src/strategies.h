// The two strategies of EstimateApex (see apex.h), over the shared stages (numbered as in
// docs/feature.md, "Algorithm"):
//
//   stage                     kPaper                        kRefined
//   1. subsample, centre      subsample.h                   subsample.h
//   2. plane samples          PaperSamples                  PatchSamples (plane_sampling.h)
//   3. clustering             PlaneClusterer (plane_clustering.h)
//   4. the jig's corner       FindJigCorner (corner_search.h)
//   5./6. the estimate        Eq. 2 on the group planes     face inliers + rigid fit
//                                                           (face_inliers.h, rigid_fit.h)
//   7. quality gates          quality_gates.h, applied by EstimateApex (apex.cc)
//
// EstimateApex validates, dispatches, and finishes the result (result_figures.h,
// quality_gates.h).
#ifndef CALIB_FEATURE_SRC_STRATEGIES_H_
#define CALIB_FEATURE_SRC_STRATEGIES_H_

#include "absl/status/statusor.h"
#include "calib/cloud/point_cloud.h"
#include "calib/feature/apex.h"

namespace calib::feature::internal {

// Both: `options` are valid and `cloud` has passed CheckCloudSize. They fill apex_mm,
// rotation, faces (in the corner's order), points_used and refine_iterations; the
// caller sets the provenance, the canonical face order, the face angles, and applies the
// quality gates. Errors: NonFiniteError, and those of FindJigCorner.

// kPaper: stages 1-4, then the apex by Eq. 2 on the three group planes, the rotation
// nearest to the three group normals, and per face the group's sample points.
absl::StatusOr<ApexResult> EstimatePaper(const cloud::PointCloud& cloud,
                                         const ApexOptions& options);

// kRefined: stages 1-4, then passes of full-cloud face-inlier selection and rigid-jig fit
// with narrowing bands (a coarse stage on every k-th point first for large clouds).
absl::StatusOr<ApexResult> EstimateRefined(const cloud::PointCloud& cloud,
                                           const ApexOptions& options);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_STRATEGIES_H_
