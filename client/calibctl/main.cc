// calibctl: the command-line client of calibd (and a few offline tools: estimate,
// simulate). See docs/cli.md.
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "commands.h"

namespace calibctl {

int Fail(const absl::Status& status) {
  std::cerr << "calibctl: " << absl::StatusCodeToString(status.code()) << ": " << status.message()
            << "\n";
  return kExitError;
}

int UsageError(const std::string& message) {
  std::cerr << "calibctl: usage: " << message << "\n";
  return kExitUsage;
}

}  // namespace calibctl

int main(int argc, char** argv) {
  calibctl::Context ctx;
  CLI::App app{"calibctl: calibrate 6-axis robot arms with calibd, the calibration service"};
  app.require_subcommand(1);
  // Global options may come before or after the subcommand.
  app.fallthrough();
  app.add_option("--server", ctx.server, "calibd address HOST:PORT")
      ->envname("CALIB_SERVER")
      ->capture_default_str();
  app.add_option("--timeout", ctx.timeout_s, "deadline of each unary call, seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("-q,--quiet", ctx.quiet, "no progress output on stderr");
  app.add_option("--tls-ca", ctx.tls_ca,
                 "PEM file of the CA that signed calibd's certificate: connect with TLS")
      ->envname("CALIB_TLS_CA");
  app.add_option("--tls-cert", ctx.tls_cert,
                 "PEM certificate of this client, for a calibd that requires one (mutual TLS)")
      ->envname("CALIB_TLS_CERT");
  app.add_option("--tls-key", ctx.tls_key, "PEM private key of --tls-cert")
      ->envname("CALIB_TLS_KEY");
  app.add_option("--tls-server-name", ctx.tls_server_name,
                 "name to check in calibd's certificate (default: the host of --server)")
      ->envname("CALIB_TLS_SERVER_NAME");
  app.add_option("--token", ctx.token,
                 "token for calibd's --auth-tokens (sent as 'authorization: Bearer TOKEN'); "
                 "prefer the environment variable: a flag shows in `ps`")
      ->envname("CALIB_TOKEN");

  calibctl::AddEstimateCommand(app, ctx);
  calibctl::AddHealthCommand(app, ctx);
  calibctl::AddRobotsCommands(app, ctx);
  calibctl::AddSessionsCommands(app, ctx);
  calibctl::AddCapturesCommands(app, ctx);
  calibctl::AddUploadCommand(app, ctx);
  calibctl::AddJobCommands(app, ctx);
  calibctl::AddPlanCommand(app, ctx);
  calibctl::AddCompensateCommand(app, ctx);
  calibctl::AddVerifyCommand(app, ctx);
  calibctl::AddSimulateCommands(app, ctx);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? calibctl::kExitOk : calibctl::kExitUsage;
  }
  if (!ctx.action) return calibctl::UsageError("no command given; see calibctl --help");
  return ctx.action();
}
