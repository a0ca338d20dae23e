// CalibServer: calibd without main(): the store, the job runner, the gRPC services,
// health checking, reflection and the per-RPC log. Used by calibd and by in-process tests.
#ifndef CALIB_SERVER_SERVER_H_
#define CALIB_SERVER_SERVER_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/config.h"
#include "server/job_runner.h"

namespace calib::server {

// Test seams of CalibServer (all empty in production).
struct ServerHooks {
  // Hooks of the job runner (see job_runner.h).
  RunnerHooks runner;
  // Called with the outcome of every UploadCapture call, on the call's thread, before the
  // status is sent: a test knows the server is done with an upload (e.g. a cancelled one).
  std::function<void(const absl::Status&)> on_upload_finished;
  // Called by Shutdown() once health has shown NOT_SERVING for its window, just before the
  // gRPC server stops accepting calls and starts draining the ones in flight.
  std::function<void()> on_drain_started;
};

class CalibServer {
 public:
  // Creates data_dir, opens (and migrates) data_dir/calib.db, recovers interrupted jobs,
  // starts the workers and listens on bind:port (port 0: a free port, see port()).
  // Errors: Internal/FailedPrecondition from the store, Unavailable when the port cannot
  // be bound.
  // `hooks` are for tests only.
  static absl::StatusOr<std::unique_ptr<CalibServer>> Start(const ServerConfig& config,
                                                            ServerHooks hooks = {});
  ~CalibServer();

  int port() const;
  std::string address() const;  // "host:port" for clients

  // Graceful stop: health NOT_SERVING (overall and calib.v1.CalibrationService), then
  // in-flight RPCs get until `drain_seconds` after the call to finish (then they are
  // cancelled), running jobs likewise (then they are interrupted and re-queued), then the
  // server stops. Idempotent; also run by the destructor.
  void Shutdown(double drain_seconds);
  // Blocks until Shutdown() completed.
  void Wait();

 private:
  struct Impl;
  explicit CalibServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVER_H_
