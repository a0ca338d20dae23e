// The per-RPC log of calibd: one line per call, from a server interceptor
// (docs/server.md "Logs"): method, peer, status code name, duration, and the message of
// an error. Info for OK, warn for errors, debug for health and reflection calls.
#ifndef CALIB_SERVER_RPC_LOG_H_
#define CALIB_SERVER_RPC_LOG_H_

#include <grpcpp/support/server_interceptor.h>

#include <memory>

namespace calib::server {

// For grpc::ServerBuilder::experimental().SetInterceptorCreators.
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
NewRpcLogInterceptorFactory();

}  // namespace calib::server

#endif  // CALIB_SERVER_RPC_LOG_H_
