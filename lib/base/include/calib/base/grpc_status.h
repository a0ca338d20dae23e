// The one conversion between absl::Status (what calib's libraries return) and grpc::Status
// (what crosses the wire), used by server/ and client/. absl and gRPC share the
// google.rpc.Code numbering, so the code maps one to one and the message is kept (cut to
// kMaxGrpcMessageBytes on the way out: it travels in the grpc-message trailer, which gRPC
// percent-encodes, up to 3 bytes a byte, and a default client drops a connection whose
// metadata exceeds 8 KiB).
//
// Header-only: link calib::base_grpc (which brings gRPC's headers) to use it.
#ifndef CALIB_BASE_GRPC_STATUS_H_
#define CALIB_BASE_GRPC_STATUS_H_

#include <grpcpp/support/status.h>

#include <cstddef>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "calib/base/text.h"

namespace calib::base {

inline constexpr std::size_t kMaxGrpcMessageBytes = 2048;

inline grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  std::string message(status.message());
  if (message.size() > kMaxGrpcMessageBytes) {
    message = absl::StrCat(CutUtf8(message, kMaxGrpcMessageBytes), "... (message cut, ",
                           message.size(), " bytes)");
  }
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::move(message));
}

inline absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

// "INVALID_ARGUMENT", "NOT_FOUND", ... (absl::StatusCodeToString of the same code).
inline std::string GrpcCodeName(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

}  // namespace calib::base

#endif  // CALIB_BASE_GRPC_STATUS_H_
