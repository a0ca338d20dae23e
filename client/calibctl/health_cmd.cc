// calibctl health [--service NAME]: the grpc.health.v1 state of calibd.
#include <iostream>
#include <memory>
#include <string>

#include "service_common.h"

namespace calibctl {
namespace {

struct HealthOptions {
  std::string service;  // "" = the whole server
};

}  // namespace

void AddHealthCommand(CLI::App& app, Context& ctx) {
  auto o = std::make_shared<HealthOptions>();
  CLI::App* cmd = app.add_subcommand("health", "exit 0 when calibd reports SERVING");
  cmd->add_option("--service", o->service,
                  "health service name ('' = whole server, or calib.v1.CalibrationService)");
  BindConnected(cmd, ctx, [o](Client& c) {
    absl::StatusOr<calib::client::HealthState> s = c.CheckHealth(o->service);
    if (!s.ok()) return Fail(s.status());
    std::cout << calib::client::HealthStateName(*s) << "\n";
    return *s == calib::client::HealthState::kServing ? kExitOk : kExitError;
  });
}

}  // namespace calibctl
