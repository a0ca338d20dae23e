// The gRPC glue of token authentication: a server interceptor that asks the Authorizer
// about every call (method + `authorization` metadata) when the call's metadata arrives,
// remembers the verdict for the services, and writes the audit log.
//
// gRPC's synchronous server cannot refuse a call from an interceptor, so:
//   * every calib.v1 handler asks AuthGate::CallerOf first (Serve, server/handler.h, after
//     the request's limits) and answers a refused call with its status before doing
//     anything (tests/client/security_test.cc: every role against every kind of call);
//   * as a backstop for handlers that do not ask (gRPC's own health and reflection
//     services when they are not open), the interceptor empties every message of a refused
//     call and replaces its status with the refusal.
// Audit: one line per call of a mutating method (policy.h) while authentication is on:
//   audit method=calib.v1.SessionService/CreateSession token="cell-07" role=cell status=OK
//         peer="ipv4:10.0.0.7:53422"
// (token=- when no known token was presented; every value escaped with QuoteForMessage).
#ifndef CALIB_SERVER_AUTH_AUTH_INTERCEPTOR_H_
#define CALIB_SERVER_AUTH_AUTH_INTERCEPTOR_H_

#include <grpcpp/server_context.h>
#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <mutex>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "server/auth/authorizer.h"

namespace calib::server::auth {

class AuthGate {
 public:
  // `authorizer` must outlive the gate and every call.
  explicit AuthGate(const Authorizer* authorizer) : authorizer_(authorizer) {}

  // For ServerBuilder::experimental().SetInterceptorCreators (first in the list).
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> NewInterceptorFactory();

  // The caller of the call of `call`, or the UNAUTHENTICATED / PERMISSION_DENIED status to
  // answer it with. Internal when the interceptor did not see the call (a wiring bug:
  // fail closed).
  absl::StatusOr<Caller> CallerOf(const grpc::ServerContextBase* call) const;
  // The full method name of the call ("" when unknown).
  std::string MethodOf(const grpc::ServerContextBase* call) const;

  const Authorizer& authorizer() const { return *authorizer_; }

 private:
  friend class AuthInterceptor;
  struct Verdict {
    const void* interceptor;  // the one that set it (and may erase it)
    absl::StatusOr<Caller> caller;
    std::string method;
  };
  void Remember(const grpc::ServerContextBase* call, Verdict verdict);
  void Forget(const grpc::ServerContextBase* call, const void* interceptor);

  const Authorizer* authorizer_;
  mutable std::mutex mu_;  // std, not absl: TSan sees it (sync.h)
  absl::flat_hash_map<const grpc::ServerContextBase*, Verdict> calls_ ABSL_GUARDED_BY(mu_);
};

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_AUTH_INTERCEPTOR_H_
