// EstimateApex: see apex.h for the contract, docs/feature.md for the design, and
// strategies.h for the map of the stages and the files that hold them.
#include "calib/feature/apex.h"

#include "calib/base/status_macros.h"
#include "quality_gates.h"
#include "result_figures.h"
#include "strategies.h"
#include "subsample.h"

namespace calib::feature {

absl::StatusOr<ApexResult> EstimateApex(const cloud::PointCloud& cloud,
                                        const ApexOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  RETURN_IF_ERROR(internal::CheckCloudSize(cloud, options));
  absl::StatusOr<ApexResult> result = options.strategy == ApexStrategy::kPaper
                                          ? internal::EstimatePaper(cloud, options)
                                          : internal::EstimateRefined(cloud, options);
  if (!result.ok()) return result;
  result->seed = options.seed;
  result->strategy = options.strategy;
  result->points_in = cloud.size();
  internal::CanonicalizeFaces(&*result);
  internal::FillFaceAngles(&*result);
  RETURN_IF_ERROR(internal::CheckQualityGates(*result, options));
  return result;
}

}  // namespace calib::feature
