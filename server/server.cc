#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "calib/base/status_macros.h"
#include "calib/base/sync.h"
#include "calib/storage/postgres_store.h"
#include "calib/storage/store.h"
#include "server/auth/auth_interceptor.h"
#include "server/auth/server_security.h"
#include "server/data_dir_lock.h"
#include "server/ingest/idle_watchdog.h"
#include "server/ingest/upload_budget.h"
#include "server/job_runner.h"
#include "server/metered_store.h"
#include "server/metrics.h"
#include "server/metrics_endpoint.h"
#include "server/robot_registry.h"
#include "server/rpc_log.h"
#include "server/rpc_metrics.h"
#include "server/services.h"
#include "server/web/http_server.h"
#include "server/web/web_view.h"

namespace calib::server {
namespace {

constexpr char kCalibrationServiceName[] = "calib.v1.CalibrationService";

}  // namespace

struct CalibServer::Impl {
  // First member: released last, after the store is closed.
  std::unique_ptr<DataDirLock> lock;
  ServerConfig config;
  // Null when metrics are off (metrics_port -1). Before the store: the metered store
  // records into it.
  std::shared_ptr<Metrics> metrics;
  std::unique_ptr<storage::Store> store;
  std::unique_ptr<RobotRegistry> robots;
  std::unique_ptr<JobRunner> runner;
  auth::ServerSecurity security;
  std::unique_ptr<auth::AuthGate> auth_gate;
  std::unique_ptr<UploadBudget> upload_budget;
  std::unique_ptr<IdleWatchdog> upload_watchdog;
  ServiceContext context;
  std::vector<std::unique_ptr<grpc::Service>> services;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::mutex mu;  // std, not absl: seen by TSan (calib/base/sync.h)
  bool shut_down = false;
  base::Notification done;
  std::function<void()> on_drain_started;
  // Last members: stopped and destroyed first, while the store is still open.
  std::unique_ptr<web::WebView> web_view;
  std::unique_ptr<web::HttpServer> http;
  // Last member: destroyed first, so that no scrape reads the store after it is closed.
  std::unique_ptr<MetricsEndpoint> metrics_endpoint;
};

CalibServer::CalibServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

CalibServer::~CalibServer() { Shutdown(0); }

int CalibServer::http_port() const { return impl_->http ? impl_->http->port() : -1; }

std::string CalibServer::http_url() const { return impl_->http ? impl_->http->url() : ""; }

int CalibServer::port() const { return impl_->port; }

int CalibServer::metrics_port() const {
  return impl_->metrics_endpoint != nullptr ? impl_->metrics_endpoint->port() : -1;
}

std::string CalibServer::address() const {
  const std::string host = impl_->config.bind == "0.0.0.0" ? "127.0.0.1" : impl_->config.bind;
  return absl::StrCat(host, ":", impl_->port);
}

absl::StatusOr<std::unique_ptr<CalibServer>> CalibServer::Start(const ServerConfig& config,
                                                                ServerHooks hooks) {
  RETURN_IF_ERROR(config.Validate());
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  ASSIGN_OR_RETURN(impl->security, auth::SetUpSecurity(config));
  impl->auth_gate = std::make_unique<auth::AuthGate>(impl->security.authorizer.get());

  std::error_code ec;
  std::filesystem::create_directories(config.data_dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot create data directory '", config.data_dir, "': ", ec.message()));
  }
  ASSIGN_OR_RETURN(impl->lock, DataDirLock::Acquire(config.data_dir));
  const std::string db_path = (std::filesystem::path(config.data_dir) / "calib.db").string();
  const std::string database =
      config.database_url.empty() ? db_path : "PostgreSQL (--database-url)";
  if (config.database_url.empty()) {
    ASSIGN_OR_RETURN(impl->store, storage::Store::Open(db_path));
  } else {
    ASSIGN_OR_RETURN(impl->store, storage::OpenPostgresStore(config.database_url));
  }
  if (config.metrics_port >= 0) {
    impl->metrics = std::make_shared<Metrics>();
    impl->store = std::make_unique<MeteredStore>(std::move(impl->store), impl->metrics.get());
  }
  ASSIGN_OR_RETURN(const int schema_version, impl->store->SchemaVersion());
  impl->robots = std::make_unique<RobotRegistry>(impl->store.get());
  // On PostgreSQL several replicas may share the database: jobs are claimed under leases.
  impl->runner = std::make_unique<JobRunner>(
      impl->store.get(), impl->robots.get(), config, std::move(hooks.runner),
      config.database_url.empty() ? JobSharing::kExclusive : JobSharing::kLeased);
  ASSIGN_OR_RETURN(const int recovered, impl->runner->Recover());
  impl->on_drain_started = std::move(hooks.on_drain_started);

  impl->context.store = impl->store.get();
  impl->context.robots = impl->robots.get();
  impl->context.runner = impl->runner.get();
  impl->context.config = config;
  impl->context.auth = impl->auth_gate.get();
  impl->context.on_upload_finished = std::move(hooks.on_upload_finished);
  impl->context.estimate_apex = std::move(hooks.estimate_apex);
  impl->context.on_upload_begun = std::move(hooks.on_upload_begun);
  impl->context.on_call = std::move(hooks.on_call);
  impl->context.metrics = impl->metrics.get();
  impl->upload_budget = std::make_unique<UploadBudget>(config.max_upload_bytes_in_flight);
  impl->upload_watchdog =
      std::make_unique<IdleWatchdog>(absl::Seconds(config.upload_idle_timeout_seconds));
  impl->context.upload_budget = impl->upload_budget.get();
  impl->context.upload_watchdog = impl->upload_watchdog.get();
  impl->services.push_back(NewRobotService(&impl->context));
  impl->services.push_back(NewSessionService(&impl->context));
  impl->services.push_back(NewCaptureService(&impl->context));
  impl->services.push_back(NewCalibrationService(&impl->context));
  impl->services.push_back(NewPlanningService(&impl->context));
  impl->services.push_back(NewCompensationService(&impl->context));

  // The metrics endpoint first: a port it cannot have stops the start before gRPC listens.
  if (impl->metrics != nullptr) {
    storage::Store* store = impl->store.get();
    impl->metrics->SetJobCountSource([store]() -> absl::StatusOr<JobCounts> {
      ASSIGN_OR_RETURN(
          const std::vector<storage::JobRecord> jobs,
          store->ListJobsInState({storage::JobState::kQueued, storage::JobState::kRunning}));
      JobCounts counts;
      for (const storage::JobRecord& job : jobs) {
        ++(job.state == storage::JobState::kQueued ? counts.queued : counts.running);
      }
      return counts;
    });
    ASSIGN_OR_RETURN(
        impl->metrics_endpoint,
        MetricsEndpoint::Start(config.metrics_address, config.metrics_port, impl->metrics));
    spdlog::info("calibd metrics on http://{}/metrics", impl->metrics_endpoint->address());
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  const std::string listen =
      absl::StrCat(config.bind.find(':') != std::string::npos ? absl::StrCat("[", config.bind, "]")
                                                              : config.bind,
                   ":", config.port);
  builder.AddListeningPort(listen, impl->security.credentials, &impl->port);
  // Chunks above max_chunk_bytes get our RESOURCE_EXHAUSTED with a message; gRPC's own
  // limit stays at 4 MiB.
  builder.SetMaxReceiveMessageSize(4 << 20);
  // gRPC's own limits: transport memory and the threads that serve calls (a call beyond
  // the threads gets RESOURCE_EXHAUSTED from gRPC). docs/server.md "Limits".
  grpc::ResourceQuota quota("calibd");
  quota.Resize(static_cast<size_t>(config.grpc_memory_bytes));
  quota.SetMaxThreads(config.grpc_max_threads);
  builder.SetResourceQuota(quota);
  // gRPC sets SO_REUSEPORT by default: a second calibd on the same port would silently
  // share it (and the requests). Refuse instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Keepalive: ping an idle client every 60 s and drop it when 20 s pass without an
  // answer (a half-open connection does not hold a call forever); accept the clients'
  // own pings (calib::client pings every 30 s, also without calls) down to every 10 s.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 60'000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  for (const std::unique_ptr<grpc::Service>& service : impl->services) {
    builder.RegisterService(service.get());
  }
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> creators;
  creators.push_back(impl->auth_gate->NewInterceptorFactory());
  creators.push_back(NewRpcLogInterceptorFactory());
  if (impl->metrics != nullptr) {
    creators.push_back(NewRpcMetricsInterceptorFactory(impl->metrics.get()));
  }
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
  if (config.http_port >= 0) {
    impl->web_view = std::make_unique<web::WebView>(impl->store.get(), impl->robots.get(),
                                                    impl->security.authorizer.get());
    web::HttpServerOptions http;
    http.address = config.http_address.empty() ? config.bind : config.http_address;
    http.port = config.http_port;
    http.cert_file = config.tls_cert_file;
    http.key_file = config.tls_key_file;
    http.client_ca_file = config.tls_client_ca_file;
    absl::StatusOr<std::unique_ptr<web::HttpServer>> started =
        web::HttpServer::Start(http, impl->web_view.get());
    if (!started.ok()) {
      impl->server->Shutdown();
      impl->server->Wait();
      return started.status();
    }
    impl->http = std::move(*started);
  }
  impl->runner->Start();
  for (const std::string& warning : impl->security.warnings) spdlog::warn("{}", warning);
  if (impl->security.authorizer->enabled()) {
    spdlog::info("token authentication on: {} token(s) from {}",
                 impl->security.authorizer->token_count(), config.auth_tokens_file);
  }
  spdlog::info("calibd listening on {}:{} (data {}, schema v{}, {} workers, {} job(s) recovered)",
               config.bind, impl->port, database, schema_version, config.workers, recovered);
  if (impl->http) spdlog::info("web view on {} (read-only)", impl->http->url());
  return std::unique_ptr<CalibServer>(new CalibServer(std::move(impl)));
}

void CalibServer::Shutdown(double drain_seconds) {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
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
  if (impl_->on_drain_started) impl_->on_drain_started();
  if (impl_->http) impl_->http->Stop();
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

absl::StatusOr<std::size_t> CalibServer::ReloadTokens() {
  if (!impl_->security.authorizer->enabled()) {
    return absl::FailedPreconditionError("token authentication is off (no --auth-tokens)");
  }
  return impl_->security.authorizer->ReloadTokens(impl_->config.auth_tokens_file);
}

}  // namespace calib::server
