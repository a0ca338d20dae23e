// ServiceContext: what the calib.v1 service implementations share (owned by CalibServer),
// and FillPage, the one way they answer a List call.
#ifndef CALIB_SERVER_SERVICE_CONTEXT_H_
#define CALIB_SERVER_SERVICE_CONTEXT_H_

#include <functional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "server/config.h"
#include "server/ingest/idle_watchdog.h"
#include "server/ingest/ingest.h"
#include "server/ingest/upload_budget.h"
#include "server/job_runner.h"
#include "server/metrics.h"
#include "server/robot_registry.h"

namespace calib::server {

namespace auth {
class AuthGate;
}  // namespace auth

struct ServiceContext {
  storage::Store* store = nullptr;
  RobotRegistry* robots = nullptr;
  JobRunner* runner = nullptr;
  ServerConfig config;
  // Who calls (server/access.h); null: authentication off.
  const auth::AuthGate* auth = nullptr;
  // Test hook (empty in production): called with the outcome of every UploadCapture call
  // past the caller check, on the call's thread, before the status is sent to the client.
  std::function<void(const absl::Status&)> on_upload_finished;
  // Memory limits of the uploads (owned by CalibServer; null: none). See
  // ingest/upload_budget.h and ingest/idle_watchdog.h.
  UploadBudget* upload_budget = nullptr;
  IdleWatchdog* upload_watchdog = nullptr;
  // Test hooks (empty in production): the apex estimator of the uploads; called when an
  // upload's header was accepted, before its chunks are read.
  ApexEstimator estimate_apex;
  std::function<void()> on_upload_begun;
  // Test hook (empty in production): called by every calib.v1 handler with its method name
  // ("GetSession") once the request's limits and the caller were checked, before the
  // handler's own work, inside its allocation guard (server/handler.h).
  std::function<void(const std::string& method)> on_call;
  // Where the services record (owned by CalibServer); null: metrics are off.
  Metrics* metrics = nullptr;
};

// A List response from one page of the store: `add(record)` appends one item to `resp`,
// then the page token is set. The page's error, if any, is returned.
template <typename Record, typename Response, typename Add>
absl::Status FillPage(const absl::StatusOr<storage::Page<Record>>& page, Response* resp, Add add) {
  RETURN_IF_ERROR(page);
  for (const Record& r : page->items) add(r);
  resp->set_next_page_token(page->next_page_token);
  return absl::OkStatus();
}

}  // namespace calib::server

#endif  // CALIB_SERVER_SERVICE_CONTEXT_H_
