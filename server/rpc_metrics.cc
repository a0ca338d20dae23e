#include "server/rpc_metrics.h"

#include <google/protobuf/descriptor.h>
#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "server/interceptor_factory.h"

namespace calib::server {
namespace {

// gRPC's health service is not in the protobuf descriptor pool (gRPC serves it itself).
constexpr std::string_view kHealthService = "grpc.health.v1.Health";

bool KnownMethod(std::string_view service, std::string_view method) {
  if (service == kHealthService) return method == "Check" || method == "Watch";
  const google::protobuf::ServiceDescriptor* descriptor =
      google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(std::string(service));
  return descriptor != nullptr && descriptor->FindMethodByName(std::string(method)) != nullptr;
}

class RpcMetricsInterceptor final : public CallInterceptor {
 public:
  RpcMetricsInterceptor(grpc::experimental::ServerRpcInfo* info, Metrics* metrics)
      : info_(info), metrics_(metrics), start_(absl::Now()) {}

  void OnHook(grpc::experimental::InterceptorBatchMethods& methods) override {
    if (methods.QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods.GetSendStatus();
      const auto [service, method] = RpcMethodLabels(FullMethodName(*info_));
      metrics_->RecordRpc(service, method, static_cast<absl::StatusCode>(status.error_code()),
                          absl::Now() - start_);
    }
  }

 private:
  grpc::experimental::ServerRpcInfo* info_;
  Metrics* metrics_;
  absl::Time start_;
};

}  // namespace

std::pair<std::string, std::string> RpcMethodLabels(std::string_view full_method) {
  // "/package.Service/Method"
  if (full_method.size() > 1 && full_method.front() == '/') {
    const std::string_view rest = full_method.substr(1);
    const std::size_t slash = rest.find('/');
    if (slash != std::string_view::npos && slash > 0 && slash + 1 < rest.size()) {
      const std::string_view service = rest.substr(0, slash);
      const std::string_view method = rest.substr(slash + 1);
      if (KnownMethod(service, method)) return {std::string(service), std::string(method)};
    }
  }
  return {"unknown", "unknown"};
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcMetricsInterceptorFactory(Metrics* metrics) {
  return MakeInterceptorFactory<RpcMetricsInterceptor>(metrics);
}

}  // namespace calib::server
