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

  calibctl::AddEstimateCommand(app, ctx);
  calibctl::AddHealthCommand(app, ctx);
  calibctl::AddRobotsCommands(app, ctx);
  calibctl::AddSessionsCommands(app, ctx);
  calibctl::AddCapturesCommands(app, ctx);
  calibctl::AddUploadCommand(app, ctx);
  calibctl::AddJobCommands(app, ctx);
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
