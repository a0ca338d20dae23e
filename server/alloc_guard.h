// GuardAllocation: the service boundary for memory exhaustion. A std::bad_alloc thrown
// anywhere below an RPC handler (the scan buffers, the estimator, the store) would
// otherwise reach gRPC, which answers UNKNOWN "Unexpected error in RPC handling"; here it
// becomes RESOURCE_EXHAUSTED with a message saying to retry later. Serve
// (server/handler.h) runs every calib.v1 handler inside it.
#ifndef CALIB_SERVER_ALLOC_GUARD_H_
#define CALIB_SERVER_ALLOC_GUARD_H_

#include <grpcpp/support/status.h>
#include <spdlog/spdlog.h>

#include <new>
#include <string>

namespace calib::server {

// Runs `handler` (returning grpc::Status) and turns a std::bad_alloc into
// RESOURCE_EXHAUSTED. `what` names the call in the message ("GetSession").
template <typename Handler>
grpc::Status GuardAllocation(const char* what, Handler&& handler) {
  try {
    return handler();
  } catch (const std::bad_alloc&) {
    spdlog::warn("{}: out of memory (std::bad_alloc); answered RESOURCE_EXHAUSTED", what);
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        std::string(what) +
                            ": the server ran out of memory for this call; nothing was stored: "
                            "retry later, or with a smaller scan");
  }
}

}  // namespace calib::server

#endif  // CALIB_SERVER_ALLOC_GUARD_H_
