// The estimator's result as the API's message: calibctl estimate --json prints the same
// calib.v1.FeatureResult (and so the same JSON schema) that calibd stores with a capture.
#ifndef CALIB_CLIENT_CALIBCTL_FEATURE_PROTO_H_
#define CALIB_CLIENT_CALIBCTL_FEATURE_PROTO_H_

#include "calib/feature/apex.h"
#include "calib/v1/capture.pb.h"

namespace calibctl {

// `v` (mm) as the API's Vec3.
calib::v1::Vec3 ToVec3(const Eigen::Vector3d& v);

// `result` as a calib.v1.FeatureResult: apex_mm; axis_x/y/z, the columns of the rotation;
// per face (canonical order) the outward normal and its point count and RMS residual (mm);
// rms_residual_mm, the RMS over all face points (each face's RMS weighted by its point
// count; 0 without points); orthogonality_error_deg, condition_number, points_used,
// points_in; and `estimate_ms`, the wall time of the estimate in milliseconds.
calib::v1::FeatureResult FeatureResultFromApex(const calib::feature::ApexResult& result,
                                               double estimate_ms);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_FEATURE_PROTO_H_
