// calib.v1.CalibrationService/Verify without gRPC: a model (a SUCCEEDED job's calibrated
// model, a model file's text or a registered robot model) against a session's accepted
// captures (calib::calibration::Verify; docs/verification.md). gRPC-free
// (calib_server_core); calibration_service.cc answers the RPC with it.
#ifndef CALIB_SERVER_VERIFICATION_H_
#define CALIB_SERVER_VERIFICATION_H_

#include "absl/status/statusor.h"
#include "calib/storage/store.h"
#include "calib/v1/job.pb.h"
#include "server/robot_registry.h"

namespace calib::server {

// Fewest accepted captures a session needs for Verify (FailedPrecondition below).
inline constexpr int kMinCapturesForVerification = 3;

// The errors are listed at the RPC in proto/calib/v1/job.proto.
absl::StatusOr<calib::v1::VerifyResponse> RunVerification(storage::Store& store,
                                                          const RobotRegistry& robots,
                                                          const calib::v1::VerifyRequest& req);

}  // namespace calib::server

#endif  // CALIB_SERVER_VERIFICATION_H_
