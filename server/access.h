// What the calib.v1 services ask before they act: who calls (the verdict of the auth
// interceptor, server/auth/auth_interceptor.h) and whether that caller may use the session
// the request names. A `cell` token may use only the sessions it created; every other
// role, and every caller while authentication is off, may use every session (policy.h).
#ifndef CALIB_SERVER_ACCESS_H_
#define CALIB_SERVER_ACCESS_H_

#include <string>

#include "absl/status/statusor.h"
#include "calib/base/grpc_status.h"
#include "server/auth/authorizer.h"
#include "server/service_context.h"

namespace grpc {
class ServerContextBase;
}  // namespace grpc

namespace calib::server {

// The caller of `call`: UNAUTHENTICATED / PERMISSION_DENIED when the call is refused
// (answer with that status and do nothing else). Without an AuthGate (ctx.auth null):
// anonymous, with every right.
absl::StatusOr<auth::Caller> CallerOf(const ServiceContext& ctx,
                                      const grpc::ServerContextBase* call);

// CallerOf, then, when the caller does not see every session and `session_id` is not empty,
// whether it created that session: PERMISSION_DENIED otherwise (NotFound for an unknown
// session). An empty id is left to the request's own validation.
absl::StatusOr<auth::Caller> CallerForSession(const ServiceContext& ctx,
                                              const grpc::ServerContextBase* call,
                                              const std::string& session_id);

// The same for the session of job `job_id` (NotFound for an unknown job).
absl::StatusOr<auth::Caller> CallerForJob(const ServiceContext& ctx,
                                          const grpc::ServerContextBase* call,
                                          const std::string& job_id);

// Whether `caller` may use `session` (the record at hand): PERMISSION_DENIED as above.
absl::Status CheckSessionAccess(const ServiceContext& ctx, const grpc::ServerContextBase* call,
                                const auth::Caller& caller, const storage::SessionRecord& session);

}  // namespace calib::server

// In a handler that returns grpc::Status: returns the absl::Status `expr` (e.g.
// CallerOf(...).status()) as the call's status when it is not OK.
#define CALIB_RETURN_IF_REFUSED(expr)                                       \
  do {                                                                      \
    if (const absl::Status calib_refused_ = (expr); !calib_refused_.ok()) { \
      return ::calib::base::ToGrpcStatus(calib_refused_);                   \
    }                                                                       \
  } while (false)

#endif  // CALIB_SERVER_ACCESS_H_
