// CalibServer: calibd without main(): the store, the job runner, the gRPC services,
// health checking, reflection and the per-RPC log. Used by calibd and by in-process tests.
#ifndef CALIB_SERVER_SERVER_H_
#define CALIB_SERVER_SERVER_H_

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/config.h"
#include "server/ingest/ingest.h"
#include "server/job_runner.h"

namespace calib::server {

// Test seams of CalibServer (all empty in production).
struct ServerHooks {
  // Hooks of the job runner (see job_runner.h).
  RunnerHooks runner;
  // Called with the outcome of every UploadCapture call past the caller check (Serve), on
  // the call's thread, before the status is sent: a test knows the server is done with an
  // upload (e.g. a cancelled one).
  std::function<void(const absl::Status&)> on_upload_finished;
  // Called by Shutdown() once health has shown NOT_SERVING for its window, just before the
  // gRPC server stops accepting calls and starts draining the ones in flight.
  std::function<void()> on_drain_started;
  // Replaces the apex estimator of uploads (e.g. one that throws std::bad_alloc).
  ApexEstimator estimate_apex;
  // Called when an upload's header was accepted (its budget reserved), before its chunks.
  std::function<void()> on_upload_begun;
  // Called by every calib.v1 handler with its method name ("GetSession") after the limits
  // and the caller check, before its work (e.g. one that throws std::bad_alloc).
  std::function<void(const std::string& method)> on_call;
};

class CalibServer {
 public:
  // Creates data_dir, locks it (data_dir/LOCK, see data_dir_lock.h), opens (and
  // migrates) data_dir/calib.db, recovers interrupted jobs, starts the workers and listens
  // on bind:port (port 0: a free port, see port()).
  // Errors: FailedPrecondition when another server holds the data directory
  // (IsDataDirInUse() is true for it), Internal/FailedPrecondition from the store,
  // Unavailable when the port (or the metrics port) cannot be bound.
  // `hooks` are for tests only.
  static absl::StatusOr<std::unique_ptr<CalibServer>> Start(const ServerConfig& config,
                                                            ServerHooks hooks = {});
  ~CalibServer();

  int port() const;
  // The port of the metrics endpoint (config.metrics_port, or the free one picked for 0);
  // -1 when metrics are off.
  int metrics_port() const;
  std::string address() const;  // "host:port" for clients
  // The web view (config.http_port >= 0): its port and base URL ("http://127.0.0.1:8080",
  // https with TLS); -1 and "" when it is off.
  int http_port() const;
  std::string http_url() const;

  // Graceful stop: health NOT_SERVING (overall and calib.v1.CalibrationService), the web
  // view stops (its requests in flight finish first), then in-flight RPCs get until `drain_seconds`
  // after the call to finish (then they are cancelled), running jobs likewise (then they are
  // interrupted and re-queued), then the server stops. Idempotent; also run by the destructor.
  void Shutdown(double drain_seconds);
  // Blocks until Shutdown() completed.
  void Wait();

  // Re-reads the --auth-tokens file (calibd does on SIGHUP): the new tokens apply to calls
  // that start afterwards. On any error (NotFound, InvalidArgument naming the file and
  // entry) the old tokens stay. FailedPrecondition when authentication is off. Returns
  // the number of tokens.
  absl::StatusOr<std::size_t> ReloadTokens();

 private:
  struct Impl;
  explicit CalibServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVER_H_
