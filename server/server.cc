#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/support/server_interceptor.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "calib/storage/store.h"
#include "server/job_runner.h"
#include "server/robot_registry.h"
#include "server/services.h"
#include "server/status_convert.h"

namespace calib::server {
namespace {

constexpr char kCalibrationServiceName[] = "calib.v1.CalibrationService";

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
                    info_->server_context()->peer(), GrpcCodeName(status.error_code()), ms,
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

struct CalibServer::Impl {
  ServerConfig config;
  std::unique_ptr<storage::Store> store;
  std::unique_ptr<RobotRegistry> robots;
  std::unique_ptr<JobRunner> runner;
  ServiceContext context;
  std::unique_ptr<RobotServiceImpl> robot_service;
  std::unique_ptr<SessionServiceImpl> session_service;
  std::unique_ptr<CaptureServiceImpl> capture_service;
  std::unique_ptr<CalibrationServiceImpl> calibration_service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  absl::Mutex mu;
  bool shut_down = false;
  absl::Notification done;
};

CalibServer::CalibServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

CalibServer::~CalibServer() { Shutdown(0); }

int CalibServer::port() const { return impl_->port; }

std::string CalibServer::address() const {
  const std::string host = impl_->config.bind == "0.0.0.0" ? "127.0.0.1" : impl_->config.bind;
  return absl::StrCat(host, ":", impl_->port);
}

absl::StatusOr<std::unique_ptr<CalibServer>> CalibServer::Start(const ServerConfig& config,
                                                                RunnerHooks hooks) {
  if (absl::Status s = config.Validate(); !s.ok()) return s;
  auto impl = std::make_unique<Impl>();
  impl->config = config;

  std::error_code ec;
  std::filesystem::create_directories(config.data_dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot create data directory '", config.data_dir, "': ", ec.message()));
  }
  const std::string db_path = (std::filesystem::path(config.data_dir) / "calib.db").string();
  absl::StatusOr<std::unique_ptr<storage::Store>> store = storage::Store::Open(db_path);
  if (!store.ok()) return store.status();
  impl->store = *std::move(store);
  impl->robots = std::make_unique<RobotRegistry>(impl->store.get());
  impl->runner =
      std::make_unique<JobRunner>(impl->store.get(), impl->robots.get(), config, std::move(hooks));
  absl::StatusOr<int> recovered = impl->runner->Recover();
  if (!recovered.ok()) return recovered.status();

  impl->context.store = impl->store.get();
  impl->context.robots = impl->robots.get();
  impl->context.runner = impl->runner.get();
  impl->context.config = config;
  impl->robot_service = std::make_unique<RobotServiceImpl>(&impl->context);
  impl->session_service = std::make_unique<SessionServiceImpl>(&impl->context);
  impl->capture_service = std::make_unique<CaptureServiceImpl>(&impl->context);
  impl->calibration_service = std::make_unique<CalibrationServiceImpl>(&impl->context);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  const std::string listen =
      absl::StrCat(config.bind.find(':') != std::string::npos ? absl::StrCat("[", config.bind, "]")
                                                              : config.bind,
                   ":", config.port);
  builder.AddListeningPort(listen, grpc::InsecureServerCredentials(), &impl->port);
  // Chunks above max_chunk_bytes get our RESOURCE_EXHAUSTED with a message; gRPC's own
  // limit stays at 4 MiB.
  builder.SetMaxReceiveMessageSize(4 << 20);
  // gRPC sets SO_REUSEPORT by default: a second calibd on the same port would silently
  // share it (and the requests). Refuse instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.RegisterService(impl->robot_service.get());
  builder.RegisterService(impl->session_service.get());
  builder.RegisterService(impl->capture_service.get());
  builder.RegisterService(impl->calibration_service.get());
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> creators;
  creators.push_back(std::make_unique<RpcLogInterceptorFactory>());
  builder.experimental().SetInterceptorCreators(std::move(creators));
  impl->server = builder.BuildAndStart();
  if (impl->server == nullptr || impl->port == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", listen,
                                               ": the port is in use or the address is not local "
                                               "(choose another --port / --bind)"));
  }
  grpc::HealthCheckServiceInterface* health = impl->server->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(true);
    health->SetServingStatus(kCalibrationServiceName, true);
  }
  impl->runner->Start();
  spdlog::info("calibd listening on {}:{} (data {}, schema v{}, {} workers, {} job(s) recovered)",
               config.bind, impl->port, db_path, storage::kLatestSchemaVersion, config.workers,
               *recovered);
  return std::unique_ptr<CalibServer>(new CalibServer(std::move(impl)));
}

void CalibServer::Shutdown(double drain_seconds) {
  {
    absl::MutexLock lock(&impl_->mu);
    if (impl_->shut_down) return;
    impl_->shut_down = true;
  }
  const absl::Time t0 = absl::Now();
  const absl::Time deadline = t0 + absl::Seconds(drain_seconds);
  spdlog::info("calibd shutting down: NOT_SERVING, draining for up to {:.1f} s", drain_seconds);
  grpc::HealthCheckServiceInterface* health = impl_->server->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(false);
    health->SetServingStatus(kCalibrationServiceName, false);
  }
  // Let health probes see NOT_SERVING before the listener closes.
  const absl::Duration not_serving_window =
      std::min(absl::Seconds(drain_seconds) / 2, absl::Milliseconds(500));
  absl::SleepFor(not_serving_window);
  // Ends watch streams, stops new jobs, waits for running ones until the deadline.
  std::thread jobs([&] { impl_->runner->Shutdown(deadline - absl::Now()); });
  impl_->server->Shutdown(absl::ToChronoTime(deadline));
  jobs.join();
  if (health != nullptr) health->Shutdown();
  impl_->server->Wait();
  spdlog::info("calibd stopped after {:.2f} s", absl::ToDoubleSeconds(absl::Now() - t0));
  impl_->done.Notify();
}

void CalibServer::Wait() { impl_->done.WaitForNotification(); }

}  // namespace calib::server
