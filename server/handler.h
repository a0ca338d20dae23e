// Serve: how every calib.v1 handler begins and ends, in one place. In this order:
//   1. the request's length limits (string_limits.h: INVALID_ARGUMENT naming the field),
//      before anything else reads the request;
//   2. the caller (access.h): UNAUTHENTICATED / PERMISSION_DENIED, or NotFound for the
//      unknown session / job the request names;
//   3. the handler's own work, its absl::Status becoming the call's grpc::Status;
// all of it inside GuardAllocation (alloc_guard.h): a std::bad_alloc anywhere in the call
// is RESOURCE_EXHAUSTED, for every handler.
//
// Why not a server interceptor: in gRPC 1.51's synchronous server an interceptor sees the
// received message (POST_RECV_MESSAGE) but cannot stop the call there. A unary handler
// runs whenever the request deserialized (RpcMethodHandler::RunHandler looks only at the
// deserialization status), and a stream's Read cannot be failed (FailHijackedRecvMessage
// is for hijacked client calls). An interceptor could only let the handler act on the bad
// request and replace its status afterwards.
//
// A client stream has no request before its first Read: ServeStream does steps 2 and 3,
// and the handler reads with ReadRequest, which checks every message's limits.
#ifndef CALIB_SERVER_HANDLER_H_
#define CALIB_SERVER_HANDLER_H_

#include <grpcpp/support/status.h>
#include <grpcpp/support/sync_stream.h>

#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "server/access.h"
#include "server/alloc_guard.h"
#include "server/service_context.h"
#include "server/string_limits.h"

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace calib::server {

// Who may make a call: any caller the auth interceptor let in, or one that may use the
// session / the job the request names (access.h).
class Access {
 public:
  static Access Any() { return Access(Kind::kAny, nullptr); }
  // `session_id` / `job_id` (a field of the request) must outlive the Access.
  static Access Session(const std::string& session_id) {
    return Access(Kind::kSession, &session_id);
  }
  static Access Job(const std::string& job_id) { return Access(Kind::kJob, &job_id); }

  // CallerOf, CallerForSession or CallerForJob.
  absl::StatusOr<auth::Caller> CallerOf(const ServiceContext& ctx,
                                        const grpc::ServerContextBase* call) const;

 private:
  enum class Kind { kAny, kSession, kJob };
  Access(Kind kind, const std::string* id) : kind_(kind), id_(id) {}

  Kind kind_;
  const std::string* id_;  // null for kAny
};

// The method a request is for, by the calib.v1 naming rule (every request message is
// <Method>Request): "CreateSession" for a calib.v1.CreateSessionRequest.
std::string MethodOfRequest(const google::protobuf::Message& request);

namespace handler_internal {

// `body(caller)` or `body()`, returning grpc::Status or absl::Status, as a grpc::Status.
template <typename Body>
grpc::Status Run(Body& body, const auth::Caller& caller) {
  if constexpr (std::is_invocable_v<Body&, const auth::Caller&>) {
    using Result = std::invoke_result_t<Body&, const auth::Caller&>;
    if constexpr (std::is_same_v<Result, grpc::Status>) {
      return body(caller);
    } else {
      return base::ToGrpcStatus(body(caller));
    }
  } else {
    using Result = std::invoke_result_t<Body&>;
    if constexpr (std::is_same_v<Result, grpc::Status>) {
      return body();
    } else {
      return base::ToGrpcStatus(body());
    }
  }
}

// Steps 1 (when `request` is not null) to 3 of the file comment.
template <typename Body>
grpc::Status Serve(const ServiceContext& ctx, const grpc::ServerContextBase* call,
                   const std::string& method, const google::protobuf::Message* request,
                   const Access& access, Body& body) {
  return GuardAllocation(method.c_str(), [&]() -> grpc::Status {
    if (request != nullptr) CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*request));
    const absl::StatusOr<auth::Caller> caller = access.CallerOf(ctx, call);
    CALIB_RETURN_IF_REFUSED(caller.status());
    if (ctx.on_call) ctx.on_call(method);
    return Run(body, *caller);
  });
}

}  // namespace handler_internal

// The call with `request`: its limits, the caller `access` asks for, then `body`, which
// takes the caller (const auth::Caller&) or nothing and returns grpc::Status or
// absl::Status.
template <typename Body>
grpc::Status Serve(const ServiceContext& ctx, const grpc::ServerContextBase* call,
                   const google::protobuf::Message& request, const Access& access, Body&& body) {
  return handler_internal::Serve(ctx, call, MethodOfRequest(request), &request, access, body);
}

// A client-streaming call of `method` ("UploadCapture"): the caller `access` asks for,
// then `body`, which reads the stream with ReadRequest.
template <typename Body>
grpc::Status ServeStream(const ServiceContext& ctx, const grpc::ServerContextBase* call,
                         const std::string& method, const Access& access, Body&& body) {
  return handler_internal::Serve(ctx, call, method, nullptr, access, body);
}

// The next message of a client stream, in `msg`: false at the end of the stream, the
// limits' INVALID_ARGUMENT for a message over them (every message: a later one too).
template <typename Request>
absl::StatusOr<bool> ReadRequest(grpc::ServerReaderInterface<Request>& reader, Request& msg) {
  if (!reader.Read(&msg)) return false;
  RETURN_IF_ERROR(CheckRequestLimits(msg));
  return true;
}

}  // namespace calib::server

#endif  // CALIB_SERVER_HANDLER_H_
