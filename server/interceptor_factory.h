// What calibd's server interceptors (auth, RPC log, RPC metrics) share: their base class,
// the factory that gRPC asks for one interceptor per call, and the call's method name.
#ifndef CALIB_SERVER_INTERCEPTOR_FACTORY_H_
#define CALIB_SERVER_INTERCEPTOR_FACTORY_H_

#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <tuple>
#include <type_traits>
#include <utility>

#include "calib/base/sync.h"

namespace calib::server {

// The base of calibd's interceptors. gRPC creates one per call and runs the call's hook
// points one after another, each maybe on another thread, then deletes it: an order kept by
// libgrpc's own locks, which TSan does not see (Debian's gRPC is not built with it), so
// without the marks below every interceptor's members look raced. Intercept() marks each
// hand-off (base::HappensAfter / HappensBefore, calib/base/sync.h) around OnHook(), and
// delete marks the last one. A subclass whose destructor reads its members calls
// base::HappensAfter(this) first.
class CallInterceptor : public grpc::experimental::Interceptor {
 public:
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) final {
    base::HappensAfter(this);
    OnHook(*methods);
    base::HappensBefore(this);
    methods->Proceed();
  }
  static void operator delete(void* p) {
    base::HappensAfter(p);
    ::operator delete(p);
  }

 protected:
  // What Intercept does at each hook point, without Proceed().
  virtual void OnHook(grpc::experimental::InterceptorBatchMethods& methods) = 0;
};

// The call's full method name ("/calib.v1.SessionService/CreateSession"), "" (never null)
// when gRPC does not give one. A C string: it converts to std:: and absl::string_view,
// which differ on Debian.
inline const char* FullMethodName(const grpc::experimental::ServerRpcInfo& info) {
  return info.method() != nullptr ? info.method() : "";
}

// For grpc::ServerBuilder::experimental().SetInterceptorCreators: a factory that makes
// `new Interceptor(info, args...)` (a CallInterceptor) for every call. `args` are copied into the
// factory (pointers to what outlives the server).
template <typename Interceptor, typename... Args>
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MakeInterceptorFactory(
    Args... args) {
  static_assert(std::is_base_of_v<CallInterceptor, Interceptor>);
  class Factory final : public grpc::experimental::ServerInterceptorFactoryInterface {
   public:
    explicit Factory(Args... a) : args_(std::move(a)...) {}
    grpc::experimental::Interceptor* CreateServerInterceptor(
        grpc::experimental::ServerRpcInfo* info) override {
      Interceptor* interceptor =
          std::apply([info](const Args&... a) { return new Interceptor(info, a...); }, args_);
      // To the thread of its first hook point (the address CallInterceptor marks).
      base::HappensBefore(static_cast<CallInterceptor*>(interceptor));
      return interceptor;
    }

   private:
    std::tuple<Args...> args_;
  };
  return std::make_unique<Factory>(std::move(args)...);
}

}  // namespace calib::server

#endif  // CALIB_SERVER_INTERCEPTOR_FACTORY_H_
