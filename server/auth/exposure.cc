#include "server/auth/exposure.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace calib::server::auth {

bool IsLoopbackBind(const std::string& bind) {
  return absl::StartsWith(bind, "127.") || bind == "::1" || bind == "[::1]" || bind == "localhost";
}

std::vector<std::string> ExposureWarnings(const std::string& bind, bool tls, bool auth) {
  std::vector<std::string> warnings;
  if (IsLoopbackBind(bind)) return warnings;
  if (!tls) {
    warnings.push_back(
        absl::StrCat("calibd listens on ", bind,
                     " without TLS: calls, scans and tokens cross the network in plain text (give "
                     "--tls-cert and --tls-key, or --bind 127.0.0.1)"));
  }
  if (!auth) {
    warnings.push_back(absl::StrCat(
        "calibd listens on ", bind,
        " without authentication: anyone who reaches the port may register robots, delete "
        "sessions and run calibrations (give --auth-tokens FILE)"));
  }
  return warnings;
}

}  // namespace calib::server::auth
