#include "server/rpc_log.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/base/grpc_status.h"

namespace calib::server {
namespace {

// One log line per RPC: method, peer, status, duration.
class RpcLogInterceptor : public grpc::experimental::Interceptor {
 public:
  explicit RpcLogInterceptor(grpc::experimental::ServerRpcInfo* info)
      : info_(info), start_(absl::Now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods->GetSendStatus();
      const std::string method = info_->method() != nullptr ? info_->method() : "?";
      const double ms = absl::ToDoubleMilliseconds(absl::Now() - start_);
      const bool noisy = method.rfind("/grpc.", 0) == 0;  // health, reflection
      const spdlog::level::level_enum level =
          noisy ? spdlog::level::debug : (status.ok() ? spdlog::level::info : spdlog::level::warn);
      if (status.ok()) {
        spdlog::log(level, "rpc {} peer={} status=OK duration_ms={:.2f}", method,
                    info_->server_context()->peer(), ms);
      } else {
        spdlog::log(level, "rpc {} peer={} status={} duration_ms={:.2f} message=\"{}\"", method,
                    info_->server_context()->peer(), base::GrpcCodeName(status.error_code()), ms,
                    status.error_message());
      }
    }
    methods->Proceed();
  }

 private:
  grpc::experimental::ServerRpcInfo* info_;
  absl::Time start_;
};

class RpcLogInterceptorFactory : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new RpcLogInterceptor(info);
  }
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcLogInterceptorFactory() {
  return std::make_unique<RpcLogInterceptorFactory>();
}

}  // namespace calib::server
