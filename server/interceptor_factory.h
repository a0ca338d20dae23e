// What calibd's server interceptors (auth, RPC log, RPC metrics) share: the factory that
// gRPC asks for one interceptor per call, and the call's method name.
#ifndef CALIB_SERVER_INTERCEPTOR_FACTORY_H_
#define CALIB_SERVER_INTERCEPTOR_FACTORY_H_

#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <tuple>
#include <utility>

namespace calib::server {

// The call's full method name ("/calib.v1.SessionService/CreateSession"), "" (never null)
// when gRPC does not give one. A C string: it converts to std:: and absl::string_view,
// which differ on Debian.
inline const char* FullMethodName(const grpc::experimental::ServerRpcInfo& info) {
  return info.method() != nullptr ? info.method() : "";
}

// For grpc::ServerBuilder::experimental().SetInterceptorCreators: a factory that makes
// `new Interceptor(info, args...)` for every call. `args` are copied into the factory
// (pointers to what outlives the server).
template <typename Interceptor, typename... Args>
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MakeInterceptorFactory(
    Args... args) {
  class Factory final : public grpc::experimental::ServerInterceptorFactoryInterface {
   public:
    explicit Factory(Args... a) : args_(std::move(a)...) {}
    grpc::experimental::Interceptor* CreateServerInterceptor(
        grpc::experimental::ServerRpcInfo* info) override {
      return std::apply([info](const Args&... a) { return new Interceptor(info, a...); }, args_);
    }

   private:
    std::tuple<Args...> args_;
  };
  return std::make_unique<Factory>(std::move(args)...);
}

}  // namespace calib::server

#endif  // CALIB_SERVER_INTERCEPTOR_FACTORY_H_
