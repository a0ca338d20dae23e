#include "server/auth/auth_interceptor.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "calib/base/grpc_status.h"
#include "calib/base/text.h"
#include "server/interceptor_factory.h"

namespace calib::server::auth {

using grpc::experimental::InterceptionHookPoints;

class AuthInterceptor final : public CallInterceptor {
 public:
  AuthInterceptor(grpc::experimental::ServerRpcInfo* info, AuthGate* gate)
      : gate_(gate), info_(info), method_(FullMethodName(*info)), rule_(RuleFor(method_)) {}
  ~AuthInterceptor() override {
    base::HappensAfter(this);  // deleted on a thread of gRPC's (see CallInterceptor)
    gate_->Forget(info_->server_context(), this);
  }

  void OnHook(grpc::experimental::InterceptorBatchMethods& methods) override {
    if (methods.QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      Decide(*methods.GetRecvInitialMetadata());
    }
    if (!refusal_.ok() &&
        methods.QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_MESSAGE)) {
      // Backstop: a refused call returns no data, even from a handler that did not ask.
      grpc::ByteBuffer* message = methods.GetSerializedSendMessage();
      if (message != nullptr) message->Clear();
    }
    if (methods.QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      grpc::Status status = methods.GetSendStatus();
      if (!refusal_.ok() && status.error_code() != refusal_.error_code()) {
        status = refusal_;
        methods.ModifySendStatus(status);
      }
      if (gate_->authorizer().enabled() && rule_.mutating) Audit(status);
    }
  }

 private:
  void Decide(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) {
    std::optional<absl::string_view> authorization;
    const auto it = metadata.find("authorization");
    if (it != metadata.end()) authorization.emplace(it->second.data(), it->second.size());
    const Authorizer& authorizer = gate_->authorizer();
    absl::StatusOr<Caller> caller = authorizer.Authorize(method_, authorization);
    if (caller.ok()) {
      audit_name_ = caller->name;
      audit_role_ = caller->authenticated ? std::string(RoleName(caller->role)) : "-";
    } else {
      refusal_ = base::ToGrpcStatus(caller.status());
      if (std::optional<Caller> known = authorizer.Identify(authorization)) {
        audit_name_ = known->name;
        audit_role_ = std::string(RoleName(known->role));
      }
    }
    gate_->Remember(info_->server_context(), {this, std::move(caller), method_});
  }

  void Audit(const grpc::Status& status) const {
    absl::string_view method = method_;
    absl::ConsumePrefix(&method, "/");
    spdlog::info(
        "audit method={} token={} role={} status={} peer=\"{}\"",
        base::QuoteForMessage(method, 128),
        audit_name_.empty() ? "-" : absl::StrCat("\"", base::QuoteForMessage(audit_name_), "\""),
        audit_role_, base::GrpcCodeName(status.error_code()),
        base::QuoteForMessage(info_->server_context()->peer(), 128));
  }

  AuthGate* gate_;
  grpc::experimental::ServerRpcInfo* info_;
  std::string method_;
  MethodRule rule_;
  grpc::Status refusal_;  // OK unless the call is refused
  std::string audit_name_;
  std::string audit_role_ = "-";
};

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
AuthGate::NewInterceptorFactory() {
  return MakeInterceptorFactory<AuthInterceptor>(this);
}

absl::StatusOr<Caller> AuthGate::CallerOf(const grpc::ServerContextBase* call) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = calls_.find(call);
  if (it == calls_.end()) {
    return absl::InternalError("calibd: the call has no authentication verdict (a bug)");
  }
  return it->second.caller;
}

std::string AuthGate::MethodOf(const grpc::ServerContextBase* call) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = calls_.find(call);
  return it == calls_.end() ? "" : it->second.method;
}

void AuthGate::Remember(const grpc::ServerContextBase* call, Verdict verdict) {
  std::lock_guard<std::mutex> lock(mu_);
  calls_.insert_or_assign(call, std::move(verdict));
}

void AuthGate::Forget(const grpc::ServerContextBase* call, const void* interceptor) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = calls_.find(call);
  if (it != calls_.end() && it->second.interceptor == interceptor) calls_.erase(it);
}

}  // namespace calib::server::auth
