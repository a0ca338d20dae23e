// The quality gates of ApexOptions, applied to every result before it is returned.
#ifndef CALIB_FEATURE_SRC_QUALITY_GATES_H_
#define CALIB_FEATURE_SRC_QUALITY_GATES_H_

#include "absl/status/status.h"
#include "calib/feature/apex.h"

namespace calib::feature::internal {

// OK when `result` (faces and face angles filled in) passes every gate, in this order:
// each face has at least min_face_points points ("face j of the jig has N points, at
// least M needed (min_face_points)"); orthogonality_error_deg is at most
// max_orthogonality_error_deg ("faces not orthogonal within tolerance: ..."); each face's
// RMS is at most max_face_rms_mm ("residual too large: face j RMS ..."). A failed gate is
// FailedPrecondition with the numbers.
absl::Status CheckQualityGates(const ApexResult& result, const ApexOptions& options);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_QUALITY_GATES_H_
