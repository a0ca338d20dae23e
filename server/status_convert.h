// The one place where absl::Status becomes grpc::Status (and the API's ErrorStatus).
#ifndef CALIB_SERVER_STATUS_CONVERT_H_
#define CALIB_SERVER_STATUS_CONVERT_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "calib/v1/common.pb.h"

namespace calib::server {

// Same code (absl and gRPC share the google.rpc.Code numbering), same message.
grpc::Status ToGrpcStatus(const absl::Status& status);
absl::Status FromGrpcStatus(const grpc::Status& status);
// For a job's error field.
void ToErrorStatus(const absl::Status& status, calib::v1::ErrorStatus* out);
// "INVALID_ARGUMENT" etc.
const char* GrpcCodeName(grpc::StatusCode code);

}  // namespace calib::server

#endif  // CALIB_SERVER_STATUS_CONVERT_H_
