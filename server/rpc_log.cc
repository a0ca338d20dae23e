#include "server/rpc_log.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <cstddef>
#include <memory>
#include <string>

#include "absl/strings/string_view.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/base/grpc_status.h"
#include "calib/base/text.h"
#include "server/interceptor_factory.h"

namespace calib::server {
namespace {

// Longest part of a status message the log line quotes (escaped: a message that quotes a
// client's string cannot break or forge a line).
constexpr std::size_t kLoggedMessageBytes = 512;

// One log line per RPC: method, peer, status, duration; every value from the call escaped.
class RpcLogInterceptor final : public CallInterceptor {
 public:
  explicit RpcLogInterceptor(grpc::experimental::ServerRpcInfo* info)
      : info_(info), start_(absl::Now()) {}

  void OnHook(grpc::experimental::InterceptorBatchMethods& methods) override {
    if (methods.QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods.GetSendStatus();
      const absl::string_view full_method = FullMethodName(*info_);
      const std::string method =
          base::QuoteForMessage(full_method.empty() ? "?" : full_method, 128);
      const std::string peer = base::QuoteForMessage(info_->server_context()->peer(), 128);
      const double ms = absl::ToDoubleMilliseconds(absl::Now() - start_);
      const bool noisy = method.rfind("/grpc.", 0) == 0;  // health, reflection
      const spdlog::level::level_enum level =
          noisy ? spdlog::level::debug : (status.ok() ? spdlog::level::info : spdlog::level::warn);
      if (status.ok()) {
        spdlog::log(level, "rpc {} peer={} status=OK duration_ms={:.2f}", method, peer, ms);
      } else {
        spdlog::log(level, "rpc {} peer={} status={} duration_ms={:.2f} message=\"{}\"", method,
                    peer, base::GrpcCodeName(status.error_code()), ms,
                    base::QuoteForMessage(status.error_message(), kLoggedMessageBytes));
      }
    }
  }

 private:
  grpc::experimental::ServerRpcInfo* info_;
  absl::Time start_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcLogInterceptorFactory() {
  return MakeInterceptorFactory<RpcLogInterceptor>();
}

}  // namespace calib::server
