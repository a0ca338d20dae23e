#include "server/auth/server_security.h"

#include <grpcpp/security/server_credentials.h>

#include <utility>

#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "server/auth/tls_files.h"
#include "server/auth/token_file.h"

namespace calib::server::auth {

absl::StatusOr<ServerSecurity> SetUpSecurity(const ServerConfig& config) {
  ServerSecurity out;
  const bool tls = !config.tls_cert_file.empty();
  if (tls) {
    ASSIGN_OR_RETURN(
        const TlsMaterial pem,
        LoadTlsMaterial(config.tls_cert_file, config.tls_key_file, config.tls_client_ca_file));
    grpc::SslServerCredentialsOptions options(
        pem.client_ca_pem.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                  : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
    options.pem_root_certs = pem.client_ca_pem;
    options.pem_key_cert_pairs.push_back({pem.private_key_pem, pem.cert_chain_pem});
    out.credentials = grpc::SslServerCredentials(options);
  } else {
    out.credentials = grpc::InsecureServerCredentials();
  }
  if (config.auth_tokens_file.empty()) {
    out.authorizer = std::make_unique<Authorizer>();
  } else {
    ASSIGN_OR_RETURN(TokenSet tokens, LoadTokenFile(config.auth_tokens_file));
    out.authorizer = std::make_unique<Authorizer>(std::move(tokens), config.auth_open_methods);
  }
  out.warnings = ExposureWarnings(config.bind, tls, out.authorizer->enabled());
  return out;
}

}  // namespace calib::server::auth
