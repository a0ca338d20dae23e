// ServiceContext: what the calib.v1 service implementations share (owned by CalibServer).
#ifndef CALIB_SERVER_SERVICE_CONTEXT_H_
#define CALIB_SERVER_SERVICE_CONTEXT_H_

#include <functional>

#include "absl/status/status.h"
#include "calib/storage/store.h"
#include "server/config.h"
#include "server/job_runner.h"
#include "server/robot_registry.h"

namespace calib::server {

struct ServiceContext {
  storage::Store* store = nullptr;
  RobotRegistry* robots = nullptr;
  JobRunner* runner = nullptr;
  ServerConfig config;
  // Test hook (empty in production): called with the outcome of every UploadCapture call,
  // on the call's thread, before the status is sent to the client.
  std::function<void(const absl::Status&)> on_upload_finished;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVICE_CONTEXT_H_
