// calibd's security set-up from its configuration: the listening port's credentials (TLS,
// optionally mutual, or plaintext), the Authorizer (tokens, or none), and the warnings to
// print about an exposed server.
#ifndef CALIB_SERVER_AUTH_SERVER_SECURITY_H_
#define CALIB_SERVER_AUTH_SERVER_SECURITY_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/auth/authorizer.h"
#include "server/auth/exposure.h"
#include "server/config.h"

namespace calib::server::auth {

struct ServerSecurity {
  std::shared_ptr<grpc::ServerCredentials> credentials;
  std::unique_ptr<Authorizer> authorizer;  // never null; disabled without auth_tokens_file
  // E.g. "calibd listens on 0.0.0.0 without TLS: ...". Empty on loopback.
  std::vector<std::string> warnings;
};

// Reads the TLS files (LoadTlsMaterial) and the token file (LoadTokenFile); their errors
// name the file (NotFound, InvalidArgument).
absl::StatusOr<ServerSecurity> SetUpSecurity(const ServerConfig& config);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_SERVER_SECURITY_H_
