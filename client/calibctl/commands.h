// calibctl's command groups. Each Add*Command(s) registers its subcommands (with their own
// options struct) on the app; a subcommand's callback stores the action to run in
// `ctx.action`, which main() runs after parsing, so a usage error never half-runs a
// command. One file per group: <group>_cmd(s).cc.
#ifndef CALIB_CLIENT_CALIBCTL_COMMANDS_H_
#define CALIB_CLIENT_CALIBCTL_COMMANDS_H_

#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"

namespace calibctl {

// Exit codes (documented in docs/cli.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;            // the server, a job or the input failed
inline constexpr int kExitUsage = 2;            // bad command line
inline constexpr int kExitThresholdFailed = 3;  // verify: a threshold failed

struct Context {
  std::string server = "127.0.0.1:50051";  // --server / CALIB_SERVER
  double timeout_s = 30.0;                 // per-call deadline of unary calls
  std::string tls_ca;                      // --tls-ca / CALIB_TLS_CA: TLS, this CA
  std::string tls_cert;                    // --tls-cert / CALIB_TLS_CERT (mutual TLS)
  std::string tls_key;                     // --tls-key / CALIB_TLS_KEY
  std::string tls_server_name;             // --tls-server-name
  std::string token;                       // --token / CALIB_TOKEN
  bool quiet = false;                      // no progress output on stderr
  std::function<int()> action;             // set by the chosen subcommand
};

// Prints "calibctl: CODE: message" on stderr and returns kExitError (or kExitUsage for
// problems with the command line that only show after parsing).
int Fail(const absl::Status& status);
int UsageError(const std::string& message);

// Makes `body` (int()) the action of `cmd`: main() runs it when `cmd` was chosen.
template <typename Body>
void BindAction(CLI::App* cmd, Context& ctx, Body body) {
  cmd->callback([&ctx, body] { ctx.action = body; });
}

// A subcommand and its options struct (shared with the subcommand's action).
template <typename Args>
struct Subcommand {
  CLI::App* cmd;
  std::shared_ptr<Args> args;
};

// Adds subcommand `name` (`description` in --help) with a fresh, default `Args` and the
// required positional argument `positional` (`positional_help`) stored in `args->*field`.
template <typename Args, typename T>
Subcommand<Args> AddSubcommand(CLI::App& app, const std::string& name,
                               const std::string& description, const std::string& positional,
                               T Args::*field, const std::string& positional_help) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->add_option(positional, (*args).*field, positional_help)->required();
  return {cmd, std::move(args)};
}

// Offline.
void AddEstimateCommand(CLI::App& app, Context& ctx);  // estimate FILE
// Against calibd.
void AddHealthCommand(CLI::App& app, Context& ctx);     // health
void AddRobotsCommands(CLI::App& app, Context& ctx);    // robots [get | register]
void AddSessionsCommands(CLI::App& app, Context& ctx);  // sessions create|list|get|delete
void AddCapturesCommands(CLI::App& app, Context& ctx);  // captures upload|add-point|list|...
void AddUploadCommand(CLI::App& app, Context& ctx);     // upload DIR
void AddJobCommands(CLI::App& app, Context& ctx);       // calibrate, jobs ..., result
void AddPlanCommand(CLI::App& app, Context& ctx);       // plan
// compensate (compensate_cmd.cc)
void AddCompensateCommand(CLI::App& app, Context& ctx);
// verify (verify_cmd.cc)
void AddVerifyCommand(CLI::App& app, Context& ctx);
// Simulation (demo also talks to calibd).
void AddSimulateCommands(CLI::App& app, Context& ctx);  // simulate, demo

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_COMMANDS_H_
